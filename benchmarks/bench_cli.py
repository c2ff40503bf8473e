"""Wall time of the command line against the same work in a warm process.

For ``millvib simulate`` (the default run, with and without ``--out``) and the 221-speed de3
waterfall (``millvib waterfall --severity de3 --out F``) it times the command as a
subprocess (the way a user types it) and the same work in a warm process (a subprocess that
has already run it once, then times :func:`millvib.simulate` with ``summary()``, the same with
:func:`millvib.io.write_dataset`, :func:`millvib.simulate.run_many` and
:func:`millvib.sweep.run_to_file`); the difference is the command's fixed cost. The same
waterfall ended by ``os._exit`` after its work gives the interpreter's teardown, and pairs of
subprocesses give the fixed cost part by part: the interpreter, the command-line modules,
numba with the first compiled run, the first NetCDF write (millvib's writer, and xarray's
``to_netcdf`` for comparison). Optionally ``millvib reproduce --quick`` and the full
``millvib reproduce``.

Every figure is the median of ``--repeat`` runs with their range; the runs are alternated
(every measurement of one round before the next round), so that all see the same machine
load. ``--compare SRC`` measures a second source tree (another checkout's ``src`` folder, run
with this interpreter and ``PYTHONPATH=SRC``) in the same rounds, alternated with this one,
for before/after figures on the same machine state.

    python benchmarks/bench_cli.py [--repeat 5] [--compare OTHER/src] [--reproduce-quick]
                                   [--reproduce]

Nothing here is asserted: these machines are shared, and the load is printed beside the
figures.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

HERE = Path(sys.executable).parent
MILLVIB = str(HERE / "millvib") if (HERE / "millvib").exists() else "millvib"
#: The command line without the console script (so that PYTHONPATH picks the tree).
CLI = [sys.executable, "-c", "import sys; from millvib.cli import main; sys.exit(main())"]
WATERFALL = ["waterfall", "--severity", "de3", "-q", "--out", "cli.nc"]

#: The warm process: runs everything once, then times each piece of work once more and
#: prints the times as JSON.
_WARM = """
import json, sys, time, warnings
from pathlib import Path
from millvib.io import write_dataset
from millvib.parameters import CompoundFault, Parameters, SolverSettings
from millvib.simulate import run_many, simulate
from millvib.sweep import Axis, make_spec, run_to_file

speeds = tuple(100.0 + 10.0 * k for k in range(221))
spec = make_spec(Parameters().with_fault(CompoundFault.preset("de3")), SolverSettings(),
                 [Axis("speed_rpm", speeds)], 1000.0, kind="waterfall")
out = {}

def once(warm):
    for name in ("lib.nc", "run.nc"):
        Path(name).unlink(missing_ok=True)
    t0 = time.perf_counter()
    simulate(Parameters(), SolverSettings()).summary()
    t1 = time.perf_counter()
    write_dataset(simulate(Parameters(), SolverSettings()).to_xarray(), "run.nc")
    t2 = time.perf_counter()
    if not warm:
        return
    run_many(spec.points(), spec.settings, 1000.0)
    t3 = time.perf_counter()
    run_to_file(spec, "lib.nc")
    t4 = time.perf_counter()
    out.update(simulate=t1 - t0, simulate_out=t2 - t1, run_many=t3 - t2, run_to_file=t4 - t3)

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    small = make_spec(spec.base, SolverSettings(), [Axis("speed_rpm", (300.0, 400.0))],
                      1000.0, kind="waterfall")
    run_to_file(small, "small.nc")
    Path("small.nc").unlink()
    once(False)
    once(True)
print(json.dumps(out))
"""

#: Python run as subprocesses, in pairs: what the second imports or does beyond the first is
#: one part of the fixed cost a fresh command pays ("pass": the interpreter's start).
_PARTS = (
    ("typer, rich, pydantic, numpy, millvib's command-line modules and sweep", "pass",
     "from millvib.cli import _load_app; _load_app(); import millvib.sweep"),
    ("numba, and loading the cached engine for the first run",
     "from millvib.simulate import run_many",
     "from millvib.simulate import run_many; from millvib.parameters import *; "
     "run_many([Parameters()], SolverSettings(duration_s=0.02, settle_s=0.01))"),
    ("the first NetCDF write, millvib's writer (xarray, pandas, h5netcdf)",
     "import numpy as np; import millvib.io as io",
     "import numpy as np; import millvib.io as io, xarray as xr; "
     "write = getattr(io, 'write_netcdf', None); "
     "ds = xr.Dataset({'a': ('x', np.zeros(3))}); "
     "write(ds, 'part.nc') if write else ds.to_netcdf('part.nc', engine='h5netcdf')"),
    ("the first NetCDF write, xarray's to_netcdf (xarray, pandas, dask, distributed)",
     "import numpy as np",
     "import numpy as np, xarray as xr; "
     "xr.Dataset({'a': ('x', np.zeros(3))}).to_netcdf('part.nc', engine='h5netcdf')"),
)


def _env(src: str | None) -> dict[str, str]:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH")
                                   else "")
    return env


def _wall(argv: list[str], cwd: Path, src: str | None) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, env=_env(src))
    return time.perf_counter() - t0


def _python(code: str, cwd: Path, src: str | None) -> float:
    return _wall([sys.executable, "-c", code], cwd, src)


def _clean(work: Path) -> None:
    for p in work.iterdir():
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink()


def _round(work: Path, src: str | None, times: dict[str, list[float]]) -> None:
    """One round of every measurement for one source tree, appended to ``times``."""
    _clean(work)
    proc = subprocess.run([sys.executable, "-c", _WARM], cwd=work, check=True,
                          capture_output=True, text=True, env=_env(src))
    for key, value in json.loads(proc.stdout.strip().splitlines()[-1]).items():
        times[f"warm {key}"].append(value)
    _clean(work)
    times["pass"].append(_python("pass", work, src))
    for key, cmd in (("--help", ["--help"]), ("frequencies", ["frequencies", "--speed", "1225"]),
                     ("simulate", ["simulate", "-q"]),
                     ("simulate --out", ["simulate", "-q", "--out", "run.nc"])):
        times[key].append(_wall([*CLI, *cmd], work, src))
    times["waterfall"].append(_wall([*CLI, *WATERFALL], work, src))
    (work / "cli.nc").unlink()
    # The same command ended by os._exit once its work is done and its output flushed: the
    # difference is the interpreter's teardown of the process.
    times["waterfall os._exit"].append(_python(
        "import os, sys; from millvib.cli import main; "
        f"code = main({WATERFALL!r}); sys.stdout.flush(); sys.stderr.flush(); os._exit(code)",
        work, src))
    for label, before, after in _PARTS:
        base = times["pass"][-1] if before == "pass" else _python(before, work, src)
        times[label].append(_python(after, work, src) - base)
        (work / "part.nc").unlink(missing_ok=True)


def _fmt(values: list[float]) -> str:
    return (f"{statistics.median(values):6.2f} s [{min(values):.2f}-{max(values):.2f}]"
            if values else "     -")


def _diff(a: list[float], b: list[float]) -> list[float]:
    """Round by round differences (the two were measured in the same round)."""
    return [x - y for x, y in zip(a, b, strict=True)]


def _report(name: str, t: dict[str, list[float]]) -> None:
    print(f"{name}:")
    rows = [
        ("python -c pass (interpreter start)", t["pass"]),
        ("millvib --help", t["--help"]),
        ("millvib frequencies --speed 1225", t["frequencies"]),
        ("millvib simulate (default run)", t["simulate"]),
        ("  in a warm process: simulate().summary()", t["warm simulate"]),
        ("  command - warm process", _diff(t["simulate"], t["warm simulate"])),
        ("millvib simulate --out F", t["simulate --out"]),
        ("  in a warm process: simulate() + write_dataset", t["warm simulate_out"]),
        ("  command - warm process", _diff(t["simulate --out"], t["warm simulate_out"])),
        ("221-speed de3 waterfall, warm process, run_many", t["warm run_many"]),
        ("  warm process, run_to_file (parts and file)", t["warm run_to_file"]),
        ("  millvib waterfall --severity de3 --out F", t["waterfall"]),
        ("  command - run_to_file", _diff(t["waterfall"], t["warm run_to_file"])),
        ("  command - run_many", _diff(t["waterfall"], t["warm run_many"])),
        ("  the command ended by os._exit after its work", t["waterfall os._exit"]),
        ("  interpreter teardown (command - os._exit)",
         _diff(t["waterfall"], t["waterfall os._exit"])),
        ("  part store and file (run_to_file - run_many)",
         _diff(t["warm run_to_file"], t["warm run_many"])),
    ]
    for label, values in rows:
        print(f"  {label:<58s} {_fmt(values)}")
    print("  fixed cost of a fresh process, part by part (differences of subprocesses):")
    for label, _before, _after in _PARTS:
        print(f"    {label:<76s} {_fmt(t[label])}")


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="rounds (default 3)")
    parser.add_argument("--compare", metavar="SRC",
                        help="also measure this source tree (a checkout's src folder)")
    parser.add_argument("--reproduce-quick", action="store_true",
                        help="also time `millvib reproduce --quick`")
    parser.add_argument("--reproduce", action="store_true",
                        help="also time the full `millvib reproduce` (minutes)")
    args = parser.parse_args(argv)
    trees: dict[str, str | None] = {"this tree": None}
    if args.compare:
        trees[f"--compare {args.compare}"] = str(Path(args.compare).resolve())
    work = Path(tempfile.mkdtemp(prefix="millvib-bench-cli-"))
    times: dict[str, dict[str, list[float]]] = {name: defaultdict(list) for name in trees}
    try:
        print(f"machine: {os.cpu_count()} cores, load average {_load()}")
        for src in trees.values():  # compile or load each tree's engine cache once
            _wall([*CLI, "simulate", "-q"], work, src)
        for k in range(args.repeat):
            for name, src in trees.items():
                _round(work, src, times[name])
            print(f"  round {k + 1} of {args.repeat} done, load average {_load()}",
                  flush=True)
        for name in trees:
            _report(name, times[name])
        if args.reproduce_quick:
            t = _wall([MILLVIB, "reproduce", "--out", "rq", "--quick"], work, None)
            print(f"  millvib reproduce --quick: {t:6.1f} s")
        if args.reproduce:
            t = _wall([MILLVIB, "reproduce", "--out", "rf"], work, None)
            print(f"  millvib reproduce (full):  {t:6.1f} s")
        print(f"load average at the end: {_load()}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
