"""Wall time of the command line against the library, measured in one process.

Prints, for each command, the best of ``--repeat`` runs as a subprocess (the way a user
types it), and for the 221-speed de3 waterfall the ratio of ``millvib waterfall`` to the same
sweep run in this process through :func:`millvib.sweep.run_to_file` (alternated, so both see
the same machine load), the same command ended by ``os._exit`` after its work (the
interpreter's teardown), and the fixed cost of a fresh process part by part (each the
difference of two subprocesses): the interpreter, the command-line modules, numba with the
first compiled run, and xarray's first NetCDF write. Optionally times ``millvib reproduce
--quick`` and the full ``millvib reproduce``.

    python benchmarks/bench_cli.py [--repeat 3] [--reproduce-quick] [--reproduce]

Nothing here is asserted: these machines are shared, and the load is printed beside the
figures.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(sys.executable).parent
MILLVIB = str(HERE / "millvib") if (HERE / "millvib").exists() else "millvib"


def _wall(argv: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _best(argv: list[str], cwd: Path, repeat: int) -> float:
    return min(_wall(argv, cwd) for _ in range(repeat))


#: Python run as subprocesses, in pairs: what the second imports or does beyond the first is
#: one part of the fixed cost a fresh ``millvib waterfall`` process pays before and after
#: the work it shares with the in-process sweep ("pass": the interpreter's start, measured
#: once).
_PARTS = (
    ("typer, rich, pydantic, numpy, millvib's CLI and sweep modules", "pass",
     "import millvib.cli.sweeps, millvib.cli.sweep_steps, millvib.sweep"),
    ("numba, and loading the cached engine for the first run",
     "from millvib.simulate import run_many",
     "from millvib.simulate import run_many; from millvib.parameters import *; "
     "run_many([Parameters()], SolverSettings(duration_s=0.02, settle_s=0.01))"),
    ("xarray, pandas, dask and distributed, for the first NetCDF write",
     "import numpy as np",
     "import numpy as np, xarray as xr; "
     "xr.Dataset({'a': ('x', np.zeros(3))}).to_netcdf('part.nc', engine='h5netcdf')"),
)


def _parts(work: Path, repeat: int, interpreter: float) -> list[tuple[str, float]]:
    """Each part of :data:`_PARTS` [s], after the interpreter's start ``interpreter`` [s]."""
    out = [("interpreter start", interpreter)]
    for label, before, after in _PARTS:
        base = (interpreter if before == "pass"
                else _best([sys.executable, "-c", before], work, repeat))
        out.append((label, _best([sys.executable, "-c", after], work, repeat) - base))
        (work / "part.nc").unlink(missing_ok=True)
    return out


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--reproduce-quick", action="store_true",
                        help="also time `millvib reproduce --quick`")
    parser.add_argument("--reproduce", action="store_true",
                        help="also time the full `millvib reproduce` (minutes)")
    args = parser.parse_args(argv)
    from millvib.parameters import CompoundFault, Parameters, SolverSettings
    from millvib.simulate import run_many
    from millvib.sweep import Axis, make_spec, run_to_file

    work = Path(tempfile.mkdtemp(prefix="millvib-bench-cli-"))
    try:
        print(f"machine: {os.cpu_count()} cores, load average {_load()}")
        _wall([MILLVIB, "simulate", "-q"], work)  # compile/load the cache once
        python = _best([sys.executable, "-c", "pass"], work, args.repeat)
        print(f"  python -c pass (interpreter start):        {python:6.2f} s")
        for label, cmd in (("millvib --help", ["--help"]),
                           ("millvib frequencies --speed 1225", ["frequencies", "--speed",
                                                                 "1225"]),
                           ("millvib simulate (default run)", ["simulate", "-q"])):
            t = _best([MILLVIB, *cmd], work, args.repeat)
            print(f"  {label:<40s} {t:6.2f} s")

        speeds = tuple(float(s) for s in np.arange(100.0, 2301.0, 10.0))
        base = Parameters().with_fault(CompoundFault.preset("de3"))
        spec = make_spec(base, SolverSettings(), [Axis("speed_rpm", speeds)], 1000.0,
                         kind="waterfall")
        cli = [MILLVIB, "waterfall", "--severity", "de3", "-q", "--out", "cli.nc"]
        # The same command ended by os._exit once its work is done and its output flushed:
        # the difference is the interpreter's teardown of the process.
        quick_exit = [sys.executable, "-c", "import os, sys; from millvib.cli import main; "
                      f"code = main({cli[1:]!r}); sys.stdout.flush(); sys.stderr.flush(); "
                      "os._exit(code)"]
        batch, lib, cmd, bare = [], [], [], []
        for _ in range(2):  # alternated: all four see the same load
            for name in ("lib.nc", "cli.nc"):
                (work / name).unlink(missing_ok=True)
            t0 = time.perf_counter()
            run_many(spec.points(), spec.settings, 1000.0)
            batch.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            run_to_file(spec, work / "lib.nc")
            lib.append(time.perf_counter() - t0)
            cmd.append(_wall(cli, work))
            (work / "cli.nc").unlink(missing_ok=True)
            bare.append(_wall(quick_exit, work))
        print("  221-speed de3 waterfall (best of 2, alternated):")
        print(f"    in process, one batch (run_many):           {min(batch):6.2f} s")
        print(f"    in process, with parts and file (run_to_file): {min(lib):6.2f} s")
        print(f"    millvib waterfall --severity de3 --out F:   {min(cmd):6.2f} s")
        print(f"    command / run_many: {min(cmd) / min(batch):.2f}x, command / run_to_file: "
              f"{min(cmd) / min(lib):.2f}x")
        print(f"    command - run_many: {min(cmd) - min(batch):5.2f} s; 20 % of run_many: "
              f"{0.2 * min(batch):5.2f} s")
        print(f"    the command ended by os._exit after its work: {min(bare):6.2f} s "
              f"(interpreter teardown {min(cmd) - min(bare):.2f} s)")
        print(f"    part store and assembly (run_to_file - run_many): "
              f"{min(lib) - min(batch):5.2f} s")
        print("  fixed cost of a fresh process (best of each, differences of subprocesses):")
        parts = _parts(work, args.repeat, python)
        for label, t in parts:
            print(f"    {label:<66s} {t:5.2f} s")
        print(f"    {'sum':<66s} {sum(t for _, t in parts):5.2f} s")
        if args.reproduce_quick:
            t = _wall([MILLVIB, "reproduce", "--out", "rq", "--quick"], work)
            print(f"  millvib reproduce --quick: {t:6.1f} s")
        if args.reproduce:
            t = _wall([MILLVIB, "reproduce", "--out", "rf"], work)
            print(f"  millvib reproduce (full):  {t:6.1f} s")
        print(f"load average at the end: {_load()}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
