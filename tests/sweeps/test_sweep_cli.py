"""The sweep commands: everything is validated before computing (one line, status 2), and
tiny end-to-end runs of waterfall, indicators and design write their file, figure and
summary."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from millvib.cli import main
from millvib.io import read_dataset

TINY_RUN = ["--duration", "0.2", "--settle", "0.1", "--max-frequency", "300", "--workers", "1"]

def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    try:
        code = main(args)
    except SystemExit as exc:  # pragma: no cover - what the console script would do
        code = int(exc.code or 0)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.mark.parametrize(
    ("args", "start"),
    [
        pytest.param(["waterfall", "--speeds", "2300:100:10"],
                     "error: --speeds = '2300:100:10': stop 100 is below start 2300; allowed: "),
        pytest.param(["waterfall", "--speeds", "100:x:10"],
                     "error: --speeds = '100:x:10': 'x' is not"),
        (["waterfall", "--speeds", "2300:1000:10"],
         "error: --speeds = '2300:1000:10': stop 1000 is below start 2300; allowed: "),
        (["waterfall", "--speeds", "100:y:10"], "error: --speeds = '100:y:10': 'y' is not"),
        (["waterfall", "--speeds", "100:200:0"], "error: --speeds = '100:200:0': step 0"),
        (["waterfall", "--speeds", ""], "error: --speeds = '': empty"),
        (["waterfall", "--speeds", "0:100:50"], "error: --speeds value 0: speed_rpm = 0"),
        (["waterfall", "--severity", "de9"], "error: --severity = 'de9': unknown severity"),
        (["waterfall", "--severity", "de1,de2"], "error: --severity = 'de1,de2': give one"),
        (["waterfall", "--backend", "gpu"], "error: --backend = 'gpu'"),
        (["waterfall", "--duration", "0.2", "--settle", "0.3"],
         "error: --settle = 0.3 must be shorter than --duration = 0.2"),
        (["waterfall", "--workers", "0"], "error: --workers = 0: must be an integer >= 1"),
        (["waterfall", "--max-frequency", "0"], "error: --max-frequency = 0: must be"),
        (["waterfall", "--max-frequency", "0.5"], "error: --max-frequency = 0.5: below"),
        (["waterfall", "--plot", "PLOT.gif"], "error: --plot = "),
        (["waterfall", "--scheduler", "tcp://127.0.0.1:9", "--scheduler-file", "s.json"],
         "error: give either --scheduler or --scheduler-file, not both"),
        (["indicators", "--severities", "de1:in3"],
         "error: --severities = 'de1:in3': 'de1:in3' mixes the de and in series"),
        (["indicators", "--speed", "-5"], "error: --speed = -5: must be a positive"),
        (["design", "--rollers", "2:4"], "error: --rollers value 2: rollers = 2"),
        (["design", "--rollers", "34:36:0.5"], "error: --rollers = '34:36:0.5': 34.5 is not"),
        (["design", "--angles", "40:50:5"], "error: --angles value 45: contact_angle_deg"),
    ],
)
def test_refused_before_computing(args: list[str], start: str, tmp_path: Path,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "r.nc"
    full = [*args, "--out", str(out)]
    full = [a.replace("PLOT", str(tmp_path / "p")) for a in full]
    code, _, err = run(full, capsys)
    assert code == 2, err
    assert err.startswith(start), err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists() and not (tmp_path / "r.nc.parts").exists()


@pytest.mark.parametrize(
    ("out", "start"),
    [("r.txt", "error: --out = "), ("missing/r.nc", "error: --out = ")],
)
def test_bad_out_is_refused(out: str, start: str, tmp_path: Path,
                            capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(["indicators", "--out", str(tmp_path / out)], capsys)
    assert code == 2 and err.startswith(start) and len(err.strip().splitlines()) == 1


def test_parts_path_taken_by_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "r.nc.parts").write_text("not a folder")
    code, _, err = run(["indicators", "--out", str(tmp_path / "r.nc")], capsys)
    assert code == 2 and "exists and is not a folder" in err


def test_waterfall_end_to_end(tmp_path: Path, tiny_config: Path,
                              capsys: pytest.CaptureFixture[str]) -> None:
    out, plot = tmp_path / "w.nc", tmp_path / "w.png"
    code, stdout, err = run(["waterfall", "--severity", "in3", "--speeds", "100:200:100",
                             "--out", str(out), "--plot", str(plot), "--config",
                             str(tiny_config), *TINY_RUN], capsys)
    assert code == 0, err
    ds = read_dataset(out)
    assert ds["amplitude"].dims == ("speed_rpm", "frequency")
    assert ds.attrs["fault.label"] == "in3" and ds.attrs["sweep_kind"] == "waterfall"
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {out}: 2 runs, reference backend" in stdout
    assert "f1 = 122.7 Hz" in stdout and "f2 = 388.2 Hz" in stdout
    assert "beyond --max-frequency" in stdout  # f2 lies above 300 Hz


def test_indicators_end_to_end(tmp_path: Path, tiny_config: Path,
                               capsys: pytest.CaptureFixture[str]) -> None:
    out, plot = tmp_path / "i.nc", tmp_path / "i.png"
    code, stdout, err = run(["indicators", "--speed", "100", "--severities", "de1,de4",
                             "--out", str(out), "--plot", str(plot), "--config",
                             str(tiny_config), *TINY_RUN], capsys)
    assert code == 0, err
    ds = read_dataset(out)
    assert [str(v) for v in ds["severity"].values] == ["de1", "de4"]
    assert float(ds["speed_rpm"]) == 100.0
    assert plot.read_bytes()[:4] == b"\x89PNG"
    assert "peak [m/s^2]" in stdout and "de4" in stdout


def test_design_end_to_end(tmp_path: Path, tiny_config: Path,
                           capsys: pytest.CaptureFixture[str]) -> None:
    out, plot = tmp_path / "d.nc", tmp_path / "d.pdf"
    code, stdout, err = run(["design", "--rollers", "34,46", "--angles", "10:14:4",
                             "--speed", "100", "--severity", "de1", "--out", str(out),
                             "--plot", str(plot), "--config", str(tiny_config), *TINY_RUN],
                            capsys)
    assert code == 0, err
    ds = read_dataset(out)
    assert ds["x2_p2p"].dims == ("rollers", "contact_angle_deg")
    assert list(ds["rollers"].values) == [34, 46]
    assert list(ds["contact_angle_deg"].values) == [10.0, 14.0]
    assert plot.read_bytes()[:4] == b"%PDF"
    assert "x2 peak-to-peak: min " in stdout and "Z = " in stdout and "alpha = " in stdout


NO_PYPLOT = """
import sys
import numpy as np
import xarray as xr
from millvib.plotting.design import plot_design
from millvib.plotting.indicators import plot_indicators
from millvib.plotting.waterfall import plot_waterfall

f = np.arange(0.0, 501.0, 10.0)
n = np.array([300.0, 100.0, 250.0])  # unsorted, non-uniform: the plot sorts
w = xr.Dataset({"amplitude": (("speed_rpm", "frequency"), np.random.rand(3, f.size))},
               coords={"speed_rpm": n, "frequency": f})
plot_waterfall(w, {"f_axis": 1 / 60, "BPFO": 0.33, "BPFI": 0.37}, [122.7, 388.2, 687.8])
sev = np.array(["de1", "de2"], dtype=object)
ind = ("a2_peak", "a2_rms", "a2_crest", "a2_kurtosis")
i = xr.Dataset({k: ("severity", [1.0, 2.0]) for k in ind},
               coords={"severity": sev, "speed_rpm": 100.0})
plot_indicators(i)
d = xr.Dataset({"x2_p2p": (("rollers", "contact_angle_deg"), np.random.rand(2, 3))},
               coords={"rollers": [34, 46], "contact_angle_deg": [10.0, 12.0, 14.0]})
plot_design(d)
assert "matplotlib.pyplot" not in sys.modules, "a plotting module imported pyplot"
"""


def test_plotting_builds_figures_without_pyplot() -> None:
    proc = subprocess.run([sys.executable, "-c", NO_PYPLOT], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
