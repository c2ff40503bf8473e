"""``millvib identify`` on the command line: JSON output and one-line errors."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from identify_recordings import DAQ_HZ, recording

from console_script import MILLVIB

pytestmark = pytest.mark.skipif(MILLVIB is None, reason="the millvib script is not on PATH")


def run(*args: str) -> subprocess.CompletedProcess[str]:
    assert MILLVIB is not None
    return subprocess.run([MILLVIB, "identify", *args], capture_output=True, text=True,
                          timeout=300, check=False)


@pytest.fixture(scope="module")
def rec_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("identify") / "rec.npy"
    np.save(path, recording(3.0, 300.0, 300.0, duration_s=2.4))
    return path


def test_json(rec_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "cands.nc"
    p = run(str(rec_file), "--fs", str(DAQ_HZ), "--speed", "300", "--budget", "12", "--json",
            "--out", str(out))
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert set(d["estimate"]) == {"outer_width_mm", "inner_area_mm2"}
    assert set(d["identifiable"]) == set(d["estimate"])
    assert d["evaluations"] <= 12 and d["misfit"] >= 0
    # off a terminal: the work estimate first, then plain progress lines up to 100 %
    lines = p.stderr.splitlines()
    assert lines[0].startswith("fit: up to 12 simulations of "), lines
    assert "RK4 steps each, about" in lines[0] and "of one core (estimated)" in lines[0]
    assert [ln for ln in lines if ln.startswith("simulations: ")][-1].startswith(
        "simulations: 100% ("), lines
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert ds.sizes["candidate"] == d["evaluations"]
    _drawn_and_read(out, tmp_path)


def _drawn_and_read(out: Path, tmp_path: Path) -> None:
    """The file names its kind, 'millvib plot' draws it, and a file as written before the
    kind attribute (neither millvib_kind nor millvib_schema_version) is read as one."""
    import shutil

    import h5netcdf

    from millvib.io import read_dataset

    assert read_dataset(out).attrs["millvib_kind"] == "identification"
    fig = tmp_path / "cands.png"
    p = subprocess.run([MILLVIB, "plot", str(out), "--plot", str(fig), "--json"],
                       capture_output=True, text=True, timeout=300, check=False)
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["kind"] == "identification"
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    old = tmp_path / "old.nc"
    shutil.copy(out, old)
    with h5netcdf.File(old, "r+") as fh:
        del fh.attrs["millvib_kind"]
        del fh.attrs["millvib_schema_version"]
    assert read_dataset(old).attrs["millvib_kind"] == "identification"


@pytest.mark.parametrize(("args", "text"), [
    (["--bounds", "outer_width_mm=0:60"], "--bounds outer_width_mm=0:60: allowed"),
    (["--budget", "5000"], "--budget = 5000: more simulations than --max-budget = 2000 allows "
                           "(up to 5000 simulations of "),
    (["--bounds", "outer_width_mm"], "--bounds 'outer_width_mm': give KEY=LO:HI"),
    (["--free", "outer,inner"], "--free = 'outer,inner': allowed"),
    (["--budget", "2"], "--budget = 2: allowed an integer 8..100000"),
])
def test_errors(rec_file: Path, args: list[str], text: str, tmp_path: Path) -> None:
    plot = tmp_path / "fig.png"
    p = run(str(rec_file), "--fs", str(DAQ_HZ), "--speed", "300", "--plot", str(plot), *args)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and text in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and not plot.exists()
