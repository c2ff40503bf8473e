"""Result files: atomic writes, schema versions, and figures from saved files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from millvib import Parameters, SolverSettings, simulate
from millvib.cli import main
from millvib.errors import MillvibError
from millvib.io import SCHEMA_VERSION, read_dataset, write_dataset
from progress_lines import error_lines

SHORT = SolverSettings(duration_s=0.05, settle_s=0.02, backend="fast")


@pytest.fixture(scope="module")
def run_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("files") / "run.nc"
    write_dataset(simulate(Parameters().with_speed(1000.0), SHORT).to_xarray(), path)
    return path


def test_run_file_holds_the_per_run_scalars_as_0d_variables(run_file: Path) -> None:
    """x2_p2p, x2_mean and the a2 indicators are 0-d variables with units and long_name,
    their values those of the steady window of the stored x2 and a2 (computed here)."""
    ds = read_dataset(run_file)
    dt = float(ds.attrs["dt_s"])
    first = round(float(ds.attrs["settle_s"]) / dt)
    steady = slice(first, first + round(float(ds.attrs["window_s"]) / dt))
    x2 = ds["x2"].values[steady]
    a2 = ds["a2"].values[steady] - ds["a2"].values[steady].mean()
    rms = float(np.sqrt(np.mean(a2**2)))
    want = {"x2_p2p": (x2.max() - x2.min(), "m"), "x2_mean": (x2.mean(), "m"),
            "a2_peak": (np.abs(a2).max(), "m/s^2"), "a2_rms": (rms, "m/s^2"),
            "a2_crest": (np.abs(a2).max() / rms, "1")}
    for name, (value, units) in want.items():
        assert ds[name].dims == (), name
        assert ds[name].attrs["units"] == units and ds[name].attrs["long_name"], name
        assert float(ds[name]) == pytest.approx(value, rel=1e-9), name
    assert ds["a2_kurtosis"].dims == () and ds["a2_kurtosis"].attrs["units"] == "1"
    for old in ("x2_p2p_m", "x2_mean_m", "a2_peak", "a2_rms", "a2_crest", "a2_kurtosis"):
        assert old not in ds.attrs, old  # one place for each quantity
    assert ds["amplitude"].dims == ("frequency",)  # the same dim name as in sweep files


def test_other_schema_version_is_refused(run_file: Path, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    ds = read_dataset(run_file).load()
    ds.attrs["millvib_schema_version"] = SCHEMA_VERSION + 1
    old = tmp_path / "future.nc"
    ds.to_netcdf(old, engine="h5netcdf")
    figure = tmp_path / "f.png"
    assert main(["plot", str(old), "--out", str(figure)]) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and "schema version" in err[0] and "not supported" in err[0]
    assert not figure.exists()


def test_foreign_file_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    foreign = tmp_path / "other.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(foreign, engine="h5netcdf")
    assert main(["plot", str(foreign), "--out", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert "not a result file millvib wrote" in err and "a (x)" in err
    assert "schema version None" not in err


def test_plot_of_a_saved_run(run_file: Path, tmp_path: Path) -> None:
    figure = tmp_path / "run.png"
    assert main(["plot", str(run_file), "--out", str(figure)]) == 0
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_failed_write_leaves_no_file(run_file: Path, tmp_path: Path,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    ds = read_dataset(run_file).load()
    target = tmp_path / "broken.nc"

    def fail(ds: xr.Dataset, path: object, **kwargs: object) -> None:
        Path(str(path)).write_bytes(b"half")  # something written, then the failure
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("millvib.io.netcdf.write_netcdf", fail)
    with pytest.raises(MillvibError, match=r"^cannot write '.*broken\.nc': No space left"):
        write_dataset(ds, target)
    assert list(tmp_path.iterdir()) == []


def test_missing_result_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plot", str(tmp_path / "none.nc"), "--out", str(tmp_path / "f.png")]) == 2
    assert "does not exist" in capsys.readouterr().err


@pytest.mark.parametrize(("args", "flag"), [
    (["simulate", "--plot", "{dir}/fig.txt"], "--plot"),
    (["simulate", "--out", "{dir}/run.csv"], "--out"),
    (["plot", "{run}", "--out", "{dir}/fig.nc"], "--out"),
])
def test_wrong_output_format_is_refused_before_computing(
        args: list[str], flag: str, run_file: Path, tmp_path: Path,
        capsys: pytest.CaptureFixture[str]) -> None:
    argv = [a.replace("{dir}", str(tmp_path)).replace("{run}", str(run_file)) for a in args]
    assert main(argv) == 2
    err = error_lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith(f"error: {flag} = ") and "unknown format" in err[0]
    assert list(tmp_path.iterdir()) == []
