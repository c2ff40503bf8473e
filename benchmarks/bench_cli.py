"""Wall time of the command line against the library, measured in one process.

Prints, for each command, the best of ``--repeat`` runs as a subprocess (the way a user
types it), and for the 221-speed de3 waterfall the ratio of ``millvib waterfall`` to the same
sweep run in this process through :func:`millvib.sweep.run_to_file` (alternated, so both see
the same machine load). Optionally times ``millvib reproduce --quick`` and the full
``millvib reproduce``.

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
        batch, lib, cmd = [], [], []
        for _ in range(2):  # alternated: all three see the same load
            for name in ("lib.nc", "cli.nc"):
                (work / name).unlink(missing_ok=True)
            t0 = time.perf_counter()
            run_many(spec.points(), spec.settings, 1000.0)
            batch.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            run_to_file(spec, work / "lib.nc")
            lib.append(time.perf_counter() - t0)
            cmd.append(_wall(cli, work))
        print("  221-speed de3 waterfall (best of 2, alternated):")
        print(f"    in process, one batch (run_many):           {min(batch):6.2f} s")
        print(f"    in process, with parts and file (run_to_file): {min(lib):6.2f} s")
        print(f"    millvib waterfall --severity de3 --out F:   {min(cmd):6.2f} s")
        print(f"    command / run_many: {min(cmd) / min(batch):.2f}x, command / run_to_file: "
              f"{min(cmd) / min(lib):.2f}x")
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
