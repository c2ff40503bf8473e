"""One result protocol and one table of file kinds: every kind of file millvib writes names
its kind in ``millvib_kind``, ``read_dataset`` returns it with that kind (also for files
written before the attribute existed), ``millvib plot FILE`` draws it, and every result
object has ``kind``, ``to_xarray()``, ``to_dict()`` (JSON, the command's ``--json``) and
``plot()``. A file of no kind or of an unknown one is one line, exit status 2."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path
from typing import Any

import h5netcdf
import numpy as np
import pytest
import xarray as xr
from matplotlib.figure import Figure

from millvib.cli import main
from millvib.io import KIND_ATTR, KINDS, SCHEMA_VERSION, read_dataset, write_dataset
from millvib.plotting.dataset import FIGURES, dataset_kind
from progress_lines import error_lines

TINY_TOML = """\
[run]
backend = "reference"
steps_per_period = 8
steps_per_event = 4
"""
#: One short run of each sweep (a single point), on the reference backend.
SHORT = ["--duration", "0.05", "--settle", "0.02", "--workers", "1"]
FS = 20_000.0
PNG = b"\x89PNG\r\n\x1a\n"


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _noise(seconds: float, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(0.0, 1.0, int(seconds * FS))


@pytest.fixture(scope="module")
def made(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """One file of every kind, each made as its command makes it, with the result objects
    and the --json outputs where they are cheap."""
    from millvib import analyze
    from millvib.diagnosis.runup import analyze_runup

    tmp = tmp_path_factory.mktemp("kinds")
    cfg = tmp / "tiny.toml"
    cfg.write_text(TINY_TOML, encoding="utf-8")
    files: dict[str, Path] = {}
    outputs: dict[str, str] = {}
    commands = {
        "run": ["simulate", "--speed", "1000", "--config", str(cfg), "--duration", "0.05",
                "--settle", "0.02"],
        "waterfall": ["waterfall", "--speeds", "1000", "--config", str(cfg), *SHORT],
        "indicators": ["indicators", "--speed", "1000", "--severities", "de2", "--config",
                       str(cfg), *SHORT],
        "design": ["design", "--rollers", "40", "--angles", "12", "--speed", "1000",
                   "--severity", "de1", "--config", str(cfg), *SHORT],
        "runup": ["runup", "--severity", "de2", "--from-rpm", "1000", "--to-rpm", "1100",
                  "--ramp-s", "0.1", "--hold-before", "0.02", "--config", str(cfg)],
    }
    import contextlib
    import io as text_io

    for kind, argv in commands.items():
        files[kind] = tmp / f"{kind}.nc"
        buf = text_io.StringIO()
        with contextlib.redirect_stdout(buf), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # short windows: not what is tested here
            code = main([*argv, "--out", str(files[kind]), "--json"])
        assert code == 0, (kind, buf.getvalue()[-500:])
        outputs[kind] = buf.getvalue()
    results: dict[str, Any] = {}
    rec = tmp / "rec.npy"
    np.save(rec, _noise(1.5, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        results["analysis"] = analyze(str(rec), FS, 1500.0)
        t = np.arange(int(2.0 * FS)) / FS
        results["runup_analysis"] = analyze_runup(_noise(2.0, 2), FS, 600.0 + 150.0 * t)
    for kind in ("analysis", "runup_analysis"):
        files[kind] = tmp / f"{kind}.nc"
        write_dataset(results[kind].to_xarray(), files[kind])
    results["calibration"] = _calibration()
    files["calibration"] = tmp / "calibration.nc"
    write_dataset(results["calibration"].to_xarray(), files["calibration"])
    return {"tmp": tmp, "files": files, "outputs": outputs, "results": results, "rec": rec}


def _calibration() -> Any:
    """A calibration result of a few hand-made candidates (the figure and the file, not the
    search, are under test)."""
    from millvib.parameters import Parameters
    from millvib.reproduce.calib_space import QUICK_CALIBRATION, default_unknowns
    from millvib.reproduce.calibrate import CalibrationResult

    unknowns = default_unknowns(Parameters())
    n = 5
    values = np.linspace(0.1, 0.9, n * len(unknowns)).reshape(n, len(unknowns))
    return CalibrationResult(
        profile=QUICK_CALIBRATION, unknowns=unknowns, defaults=tuple(values[0]),
        keys=("fig5_p2p", "fig20_peak"), targets=((1e-6,), (2.0,)), values=values,
        model=np.full((n, 2), 1e-6), misfit=np.array([0.5, 0.3, np.nan, 0.2, 0.4]),
        natural_hz=np.tile([120.0, 390.0], (n, 1)), stages=["default"] + ["sobol"] * 4,
        wall_s=0.5, reused=0)


def test_every_kind_has_a_figure() -> None:
    assert set(FIGURES) == set(KINDS)


def test_every_kind_of_file_is_read_with_its_kind_and_drawn(
        made: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    assert set(made["files"]) == set(KINDS) - {"identification"}  # tests/identify has it
    for kind, path in made["files"].items():
        assert read_dataset(path).attrs[KIND_ATTR] == kind, kind
        fig = made["tmp"] / f"{kind}.png"
        code, out, err = _cli(["plot", str(path), "--plot", str(fig), "--json"], capsys)
        assert code == 0, (kind, err)
        assert json.loads(out)["kind"] == kind
        assert fig.read_bytes()[:8] == PNG


def test_files_without_the_kind_attribute_are_read_with_their_kind(
        made: dict[str, Any]) -> None:
    """Files as millvib wrote them before ``millvib_kind``: the kind from the older markers
    (``sweep_kind``, ``kind``, the run's time axis); a run-up analysis then carried only
    ``schema_version``."""
    for kind, path in made["files"].items():
        if kind in ("runup", "calibration"):
            continue  # these carried millvib_kind already
        old = made["tmp"] / f"old-{kind}.nc"
        shutil.copy(path, old)
        with h5netcdf.File(old, "r+") as fh:
            if kind == "runup_analysis":  # it had its kind, but not millvib_schema_version
                del fh.attrs["millvib_schema_version"]
            else:
                del fh.attrs[KIND_ATTR]
        with h5netcdf.File(old, "r") as fh:
            assert (KIND_ATTR in fh.attrs) == (kind == "runup_analysis")
        ds = read_dataset(old)
        assert ds.attrs[KIND_ATTR] == kind, kind
        assert dataset_kind(ds) == kind  # so 'millvib plot' draws it as the file above


@pytest.mark.parametrize("attrs", [{KIND_ATTR: "hologram"}, {}])
def test_a_file_of_unknown_or_no_kind_is_one_line(
        attrs: dict[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ds = xr.Dataset({"amplitude": (("frequency",), np.ones(8))},
                    coords={"frequency": np.arange(8.0)},
                    attrs={"millvib_schema_version": SCHEMA_VERSION, **attrs})
    path = write_dataset(ds, tmp_path / "odd.nc")
    fig = tmp_path / "odd.png"
    code, _, err = _cli(["plot", str(path), "--plot", str(fig)], capsys)
    assert code == 2
    lines = error_lines(err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert str(path) in lines[0]
    if attrs:
        assert "millvib_kind = 'hologram'" in lines[0] and "allowed: run, " in lines[0]
    else:
        assert "names no kind" in lines[0]
    assert not fig.exists()


def test_results_share_the_protocol(made: dict[str, Any]) -> None:
    from millvib.sweep import SweepResult

    objects = dict(made["results"])
    for kind in ("waterfall", "indicators", "design"):
        objects[kind] = SweepResult(read_dataset(made["files"][kind]))
    for kind, res in objects.items():
        assert res.kind == kind
        assert res.to_xarray().attrs[KIND_ATTR] == kind
        json.dumps(res.to_dict())  # JSON-ready
        assert isinstance(res.plot(), Figure)


def test_to_dict_is_the_commands_json(made: dict[str, Any],
                                      capsys: pytest.CaptureFixture[str]) -> None:
    from millvib.sweep import SweepResult

    for kind in ("waterfall", "indicators", "design"):
        printed = json.loads(made["outputs"][kind])
        for key in ("path", "format", "wall_s", "plot"):
            printed.pop(key)
        assert SweepResult(read_dataset(made["files"][kind])).to_dict() == printed
    code, out, err = _cli(["analyze", str(made["rec"]), "--fs", str(FS), "--speed", "1500",
                           "--json"], capsys)
    assert code == 0, err
    assert json.loads(out) == _as_printed(made["results"]["analysis"].to_dict())


def test_simulation_result_to_dict_is_simulate_json(made: dict[str, Any]) -> None:
    from millvib import simulate
    from millvib.parameters import SolverSettings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate(_at_speed(1000.0),
                       SolverSettings(backend="reference", steps_per_period=8,
                                      steps_per_event=4, duration_s=0.05, settle_s=0.02))
    assert res.kind == "run" and res.to_xarray().attrs[KIND_ATTR] == "run"
    printed = json.loads(made["outputs"]["run"])
    mine = _as_printed(res.to_dict())
    for d in (printed, mine):
        d.pop("elapsed_s")
    assert mine == printed


def _at_speed(rpm: float) -> Any:
    import dataclasses

    from millvib.parameters import Parameters

    p = Parameters()
    return dataclasses.replace(p, operation=dataclasses.replace(p.operation, speed_rpm=rpm))


def _as_printed(data: Any) -> Any:
    """``data`` as ``--json`` prints it: through JSON, NaN and infinities as null (the
    printing's one rule, in millvib.cli.app.emit_json)."""
    def finite(v: Any) -> Any:
        if isinstance(v, float):
            return v if np.isfinite(v) else None
        if isinstance(v, dict):
            return {k: finite(x) for k, x in v.items()}
        if isinstance(v, list):
            return [finite(x) for x in v]
        return v

    return finite(json.loads(json.dumps(data, default=float)))
