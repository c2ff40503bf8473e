"""Sweeps as a hostile user meets them: damaged part files, a diverging point, dask
addresses and scheduler files that cannot work, work bounds, and the commands' --help and
--json."""

from __future__ import annotations

import dataclasses
import importlib
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from millvib.cli import main
from millvib.errors import IntegrationError, MillvibError
from millvib.parameters import Parameters, SolverSettings
from millvib.sweep import (
    SweepDivergedError,
    make_spec,
    plan_sweep,
    run_sweep,
)
from millvib.sweep import executors as sweep_executors
from progress_lines import error_lines

#: Coarse and quick (see tests/sweeps/conftest.py); the tests compare sweeps with sweeps.
TINY = SolverSettings(backend="reference", steps_per_period=8, steps_per_event=4)
TINY_TOML = '[run]\nbackend = "reference"\nsteps_per_period = 8\nsteps_per_event = 4\n'
SPEEDS = [100.0, 150.0, 200.0]


def _spec():  # type: ignore[no-untyped-def]
    return make_spec(Parameters(), TINY, {"speed_rpm": SPEEDS}, 300.0, duration_s=0.2,
                     settle_s=0.1)


def _one_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.fixture(scope="module")
def whole() -> xr.Dataset:
    return run_sweep(_spec(), workers=1)


# --------------------------------------------------------------------------- 6. damaged parts


def _flip_inside_amplitude(path: Path) -> None:
    """Flip one bit of a stored amplitude value (found by its bytes in the file)."""
    with np.load(path) as data:
        amp = np.array(data["amplitude"])
    raw = bytearray(path.read_bytes())
    at = bytes(raw).find(amp[1:3].tobytes())
    assert at > 0
    raw[at + 2] ^= 0x01
    path.write_bytes(bytes(raw))


def _rewrite_with_other_amplitude(path: Path) -> None:
    """A well-formed zip whose amplitude changed but whose checksum did not (so only the
    checksum can tell)."""
    with np.load(path) as data:
        arrays = {k: np.array(data[k]) for k in data.files}
    arrays["amplitude"] = arrays["amplitude"] * (1 + 1e-12)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


@pytest.mark.parametrize("damage", ["flipped byte", "truncated", "changed data",
                                    "empty"])
def test_damaged_part_is_discarded_and_recomputed(damage: str, tmp_path: Path,
                                                  whole: xr.Dataset) -> None:
    parts = tmp_path / "d.nc.parts"
    run_sweep(_spec(), parts=parts, workers=1)
    victim = sorted(parts.glob("*.npz"))[1]
    if damage == "flipped byte":
        _flip_inside_amplitude(victim)
    elif damage == "truncated":
        victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    elif damage == "changed data":
        _rewrite_with_other_amplitude(victim)
        assert zipfile.is_zipfile(victim)
    else:
        victim.write_bytes(b"")
    notes: list[str] = []
    again = run_sweep(_spec(), parts=parts, workers=1, notify=notes.append)
    removed = [n for n in notes if "removed 1 unreadable part file" in n]
    assert len(removed) == 1 and victim.name in removed[0] and "\n" not in removed[0]
    assert any(n.startswith("resuming: 2 of 3 runs") for n in notes)
    for name in ("amplitude", "x2_p2p", "x2_mean", "a2_peak", "a2_rms", "a2_crest", "a2_kurtosis"):
        np.testing.assert_array_equal(again[name].values, whole[name].values, err_msg=name)


# --------------------------------------------------------------------------- 8. divergence


def _diverge_at(speed: float):  # type: ignore[no-untyped-def]
    real = sweep_executors.run_many

    def run_many(points, settings, max_hz, threads=None):  # type: ignore[no-untyped-def]
        for k, p in enumerate(points):  # as run_many reports it: the run's place in the batch
            if p.operation.speed_rpm == speed:
                exc = IntegrationError("integration diverged at t = 0.01 s (state [nan]); "
                                       "try a smaller dt_s")
                exc.run_index = k
                raise exc
        return real(points, settings, max_hz, threads=threads)

    return run_many


def test_divergence_names_the_point_in_the_api(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sweep_executors, "run_many", _diverge_at(150.0))
    with pytest.raises(SweepDivergedError) as info:
        run_sweep(_spec(), workers=1)
    assert info.value.index == 1
    assert "sweep point 1 (speed_rpm = 150)" in str(info.value)
    assert "try a smaller dt_s" not in str(info.value)


def test_divergence_in_the_streamed_fast_batch_names_the_point(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The fast backend runs a local sweep as one batch; the run that diverges is reported by
    its place in the batch, which must map back to its sweep point (here: resumed runs
    shift the batch, so batch place != sweep index)."""
    fast = dataclasses.replace(TINY, backend="fast")
    spec = make_spec(Parameters(), fast, {"speed_rpm": [100.0, 125.0, 150.0, 175.0]}, 300.0,
                     duration_s=0.2, settle_s=0.1)

    def run_many(points, settings, max_hz, threads=None, *, plans=None, on_result=None,
                 cancel=None):  # type: ignore[no-untyped-def]
        for k, p in enumerate(points):
            if p.operation.speed_rpm == 150.0:
                exc = IntegrationError("integration diverged at t = 0.01 s (state [nan]); "
                                       "try a smaller dt_s")
                exc.run_index = k
                raise exc
        raise AssertionError("the 150 r/min point was not handed to the batch")

    monkeypatch.setattr(sweep_executors, "run_many", run_many)
    plan = plan_sweep(spec)
    todo = [3, 2, 1]  # point 0 already finished; longest first
    with pytest.raises(SweepDivergedError) as info:
        list(sweep_executors.stream_local(todo, plan.points, plan.plans, fast, 300.0))
    assert info.value.index == 2


def test_sweep_errors_survive_the_trip_from_a_worker_process() -> None:
    import pickle

    from millvib.sweep import SweepValueError

    for error in (SweepDivergedError(4, "integration diverged at t = 0.1 s", "speed_rpm = 9"),
                  SweepValueError("speed_rpm", " value 9: too slow")):
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is type(error) and str(back) == str(error)


def test_divergence_in_a_batch_finds_the_point(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(sweep_executors, "run_many", _diverge_at(200.0))
    points = [Parameters().with_speed(s) for s in SPEEDS]
    with pytest.raises(SweepDivergedError) as info:
        sweep_executors._run_chunk(points, TINY, 300.0, None, [7, 8, 9])
    assert info.value.index == 9


def test_divergence_advice_fits_the_sweep_command(tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text(TINY_TOML)
    real = sweep_executors.run_many
    calls: list[float] = []

    def third_call_diverges(points, settings, max_hz, threads=None):  # type: ignore[no-untyped-def]
        # The point run third diverges, whatever the executor's order (observed, not assumed).
        if len(points) == 1:
            calls.append(points[0].operation.speed_rpm)
            if len(calls) == 3:
                exc = IntegrationError("integration diverged at t = 0.01 s (state [nan]); "
                                       "try a smaller dt_s")
                exc.run_index = 0
                raise exc
        return real(points, settings, max_hz, threads=threads)

    monkeypatch.setattr(sweep_executors, "run_many", third_call_diverges)
    assert main(["waterfall", "--speeds", "100:200:50", "--config", str(config),
                 "--duration", "0.2", "--settle", "0.1", "--max-frequency", "300",
                 "--workers", "1", "--chunk-size", "1", "--out", str(tmp_path / "w.nc")]) == 2
    line = _one_line(capsys)
    speed = calls[2]
    index = [100.0, 150.0, 200.0].index(speed)
    assert f"sweep point {index} (speed_rpm = {speed:g}) diverged" in line
    assert "dt_s" not in line and "--dt" not in line  # the command has no --dt
    assert "steps_per_period" in line and "--config" in line
    assert len(list((tmp_path / "w.nc.parts").glob("*.npz"))) == 2  # finished runs kept


# --------------------------------------------------------------------------- 9. dask addresses


@pytest.mark.parametrize(("args", "start"), [
    (["--scheduler", "tcp://127.0.0.1:99999"], "error: --scheduler = 'tcp://127.0.0.1:99999'"),
    (["--scheduler", "tcp://127.0.0.1"], "error: --scheduler = 'tcp://127.0.0.1': no port"),
    (["--scheduler-file", "{garbage}"], "error: --scheduler-file = "),
    (["--scheduler-file", "{no_address}"], "error: --scheduler-file = "),
])
def test_dask_address_that_cannot_work_is_one_line(args: list[str], start: str,
                                                   tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    garbage = tmp_path / "garbage.json"
    garbage.write_bytes(b"\x00\xffnot json at all")
    no_address = tmp_path / "other.json"
    no_address.write_text('{"id": 3}')
    argv = [a.format(garbage=garbage, no_address=no_address) for a in args]
    assert main(["waterfall", "--speeds", "100", "--duration", "0.2", "--settle", "0.1",
                 "--out", str(tmp_path / "x.nc"), *argv]) == 2
    line = _one_line(capsys)
    assert line.startswith(start)
    if "file" in args[0]:
        assert "not a dask scheduler file" in line
    assert not (tmp_path / "x.nc.parts").exists()


# --------------------------------------------------------------------------- 10. work bounds


def test_forty_five_million_points_are_refused_at_once(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch,
                                                       capsys: pytest.CaptureFixture[str]
                                                       ) -> None:
    def no_points(self: object) -> None:
        raise AssertionError("points were built before the size was checked")

    monkeypatch.setattr("millvib.sweep.spec.SweepSpec.points", no_points)
    assert main(["design", "--rollers", "3:1000", "--angles", "0:44.9:0.001",
                 "--out", str(tmp_path / "d.nc")]) == 2
    line = _one_line(capsys)
    assert line.startswith("error: --max-points = 100,000: this sweep has 44,811,198 points")
    assert "998 x 44901" in line and "raise --max-points" in line


def test_huge_speed_is_refused_with_an_estimate(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["waterfall", "--speeds", "1e9:1e9:1", "--out", str(tmp_path / "w.nc")]) == 2
    line = _one_line(capsys)
    assert line.startswith("error: ")  # a bound on the speed or on the work, with the numbers
    assert list(tmp_path.iterdir()) == []


def test_limits_are_documented_overridable_and_estimated() -> None:
    spec = _spec()
    plan = plan_sweep(spec)
    assert plan.estimate is not None
    # Independent count: the sum of every point's steps from its own plan.
    assert plan.estimate.total_steps == sum(p.n_steps for p in plan.plans)
    assert plan.estimate.points == 3
    with pytest.raises(MillvibError, match=r"^max_points = 2: this sweep has 3 points"):
        plan_sweep(spec, max_points=2)
    limit = plan.estimate.total_steps - 1
    with pytest.raises(MillvibError, match=r"^max_steps = .*raise max_steps"):
        plan_sweep(spec, max_steps=limit)
    with pytest.raises(MillvibError, match=r"^max_memory_bytes = .*of memory"):
        plan_sweep(spec, max_memory_bytes=1000)
    assert plan_sweep(spec, max_points=3, max_steps=plan.estimate.total_steps).n_bins > 0


@pytest.mark.parametrize(("flag", "value"), [("--max-points", "2"), ("--max-steps", "10"),
                                             ("--max-memory", "1e-9")])
def test_cli_limits_name_their_flag(flag: str, value: str, tmp_path: Path,
                                    capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["waterfall", "--speeds", "100:200:50", "--duration", "0.2", "--settle", "0.1",
                 flag, value, "--out", str(tmp_path / "w.nc")]) == 2
    line = _one_line(capsys)
    assert line.startswith(f"error: {flag} = ") and f"raise {flag}" in line
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------- 12. help and json


@pytest.mark.parametrize("command", ["waterfall", "indicators", "design"])
def test_help_says_the_default_backend_is_fast(command: str,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert SolverSettings().backend == "fast"
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "else fast" in text and "else reference" not in text
    assert "--json" in text and "--max-points" in text and "--dask-timeout" in text


def test_json_summary_of_a_sweep(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    config = tmp_path / "tiny.toml"
    config.write_text(TINY_TOML)
    out = tmp_path / "i.nc"
    assert main(["indicators", "--severities", "de1,de3", "--config", str(config),
                 "--duration", "0.2", "--settle", "0.1", "--max-frequency", "300",
                 "--workers", "1", "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["path"] == str(out) and summary["format"] == "netcdf"
    assert summary["dims"] == ["severity"] and summary["sizes"]["severity"] == 2
    assert summary["sizes"]["frequency"] == 31  # 0..300 Hz in 10 Hz bins (0.1 s window)
    assert summary["coords"]["severity"] == ["de1", "de3"]
    with xr.open_dataset(out, engine="h5netcdf") as ds:  # the file, read without millvib
        assert [p["x2_p2p_m"] for p in summary["points"]] == ds["x2_p2p"].values.tolist()
        assert [p["a2_kurtosis"] for p in summary["points"]] == ds["a2_kurtosis"].values.tolist()
    assert [p["severity"] for p in summary["points"]] == ["de1", "de3"]


def test_the_reference_batch_names_the_run_that_diverged(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """run_many on the reference backend reports a divergence with the run's place in the
    batch, as the fast batch does, so a sweep can name the point without running it again."""
    simulate_module = importlib.import_module("millvib.simulate")  # the module, not the function
    engines_module = importlib.import_module("millvib.integrate.engines")
    real = engines_module.integrate_reference
    seen: list[float] = []

    def third_diverges(c, plan, progress=None, schedule=None):  # type: ignore[no-untyped-def]
        if plan.integration is None:  # the integration itself (a recorded run calls it once)
            seen.append(c.omega_c_rad_s)
            if len(seen) == 3:
                raise IntegrationError("integration diverged at t = 0.01 s (state [nan])")
        return real(c, plan, progress, schedule)

    monkeypatch.setattr(engines_module, "integrate_reference", third_diverges)
    points = [Parameters().with_speed(s) for s in SPEEDS]
    with pytest.raises(IntegrationError) as info:
        simulate_module.run_many(points, TINY, 300.0)
    assert info.value.run_index == 2
    # and a chunk maps it to its sweep point without a second run of any point
    seen.clear()
    with pytest.raises(SweepDivergedError) as named:
        sweep_executors._run_chunk(points, TINY, 300.0, None, [7, 8, 9])
    assert named.value.index == 9 and len(seen) == 3
