"""Start-up stays light: the heavy libraries load only in the commands that use them.
Checked in a fresh interpreter through ``sys.modules`` (no timing)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("numba", "dask", "distributed", "xarray", "matplotlib")

_PROBE = """
import io, json, sys, contextlib
from millvib.cli import main
args = json.loads(sys.argv[1])
with contextlib.redirect_stdout(io.StringIO()):
    code = main(args) if args is not None else 0
print(json.dumps({"code": code, "loaded": sorted(
    m for m in json.loads(sys.argv[2]) if m in sys.modules)}))
"""


def _loaded(args: list[str] | None, modules: tuple[str, ...]) -> dict[str, object]:
    proc = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(args), json.dumps(modules)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("args", [None, ["--help"], ["--version"], ["simulate", "--help"]],
                         ids=["import", "--help", "--version", "simulate --help"])
def test_help_loads_no_numerics(args):
    # (pydantic is not in the list: this typer release validates option values with it.)
    result = _loaded(args, (*HEAVY, "numpy", "scipy"))
    assert result == {"code": 0, "loaded": []}


def test_frequencies_loads_no_heavy_library():
    result = _loaded(["frequencies", "--speed", "1225", "--json"], HEAVY)
    assert result == {"code": 0, "loaded": []}


def test_import_millvib_is_light_and_names_still_resolve():
    code = ("import sys, millvib; light = 'pydantic' not in sys.modules; "
            "import millvib.simulate; "
            "print(light, callable(millvib.simulate), millvib.Parameters.__name__, "
            "millvib.__version__ != '')")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True", "True", "Parameters", "True"]


@pytest.mark.parametrize("command", [
    ["simulate", "--duration", "0.05", "--settle", "0.02"],
    ["waterfall", "--severity", "de3", "--speeds", "100:110:10", "--duration", "0.05",
     "--settle", "0.02", "--max-frequency", "500"],
], ids=["simulate", "waterfall"])
def test_writing_a_result_file_loads_neither_dask_nor_plotting(command, tmp_path):
    """dask and dask.distributed are for --scheduler only, matplotlib for --plot: a command
    that writes a NetCDF file loads neither (xarray's to_netcdf would load both dask parts)."""
    out = tmp_path / "out.nc"
    result = _loaded([*command, "-q", "--out", str(out)],
                     ("dask", "distributed", "matplotlib", "scipy.signal"))
    assert result == {"code": 0, "loaded": []}
    assert out.is_file()
