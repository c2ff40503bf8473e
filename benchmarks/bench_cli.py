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

Every figure is the median of ``--repeat`` runs with their range, as wall time and as CPU
time (user + system; under load it moves less than the wall time, and the fixed cost is one
core's work); the runs are alternated
(every measurement of one round before the next round), so that all see the same machine
load. ``--compare SRC`` measures a second source tree (another checkout's ``src`` folder, run
with this interpreter and ``PYTHONPATH=SRC``) in the same rounds, alternated with this one,
for before/after figures on the same machine state.

    python benchmarks/bench_cli.py [--repeat 5] [--compare OTHER/src] [--speeds 100:2300:10]
                                   [--reproduce-quick] [--reproduce]

Nothing here is asserted: these machines are shared, and the load is printed beside the
figures.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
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

start, stop, step = (float(v) for v in sys.argv[1].split(":"))
speeds = tuple(start + step * k for k in range(int(round((stop - start) / step)) + 1))
spec = make_spec(Parameters().with_fault(CompoundFault.preset("de3")), SolverSettings(),
                 [Axis("speed_rpm", speeds)], 1000.0, kind="waterfall")
out = {}

def now():
    return time.perf_counter(), time.process_time()

def once(warm):
    for name in ("lib.nc", "run.nc"):
        Path(name).unlink(missing_ok=True)
    t = [now()]
    simulate(Parameters(), SolverSettings()).summary()
    t.append(now())
    write_dataset(simulate(Parameters(), SolverSettings()).to_xarray(), "run.nc")
    t.append(now())
    if not warm:
        return
    run_many(spec.points(), spec.settings, 1000.0)
    t.append(now())
    run_to_file(spec, "lib.nc")
    t.append(now())
    for k, key in enumerate(("simulate", "simulate_out", "run_many", "run_to_file")):
        out[key] = t[k + 1][0] - t[k][0]
        out[key + " cpu"] = t[k + 1][1] - t[k][1]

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


#: CPU time (user + system) of the last subprocess [s]: under load it moves less than the
#: wall time, and the fixed cost is one core's work.
_last_cpu = [0.0]


def _wall(argv: list[str], cwd: Path, src: str | None) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(argv, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, env=_env(src))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    _last_cpu[0] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall


def _python(code: str, cwd: Path, src: str | None) -> float:
    return _wall([sys.executable, "-c", code], cwd, src)


def _clean(work: Path) -> None:
    for p in work.iterdir():
        if p.is_dir():
            shutil.rmtree(p)
        else:
            p.unlink()


def _round(work: Path, src: str | None, times: dict[str, list[float]], speeds: str) -> None:
    """One round of every measurement for one source tree, appended to ``times``."""
    _clean(work)
    proc = subprocess.run([sys.executable, "-c", _WARM, speeds], cwd=work, check=True,
                          capture_output=True, text=True, env=_env(src))
    for key, value in json.loads(proc.stdout.strip().splitlines()[-1]).items():
        times[f"warm {key}"].append(value)
    _clean(work)
    times["pass"].append(_python("pass", work, src))
    times["pass cpu"].append(_last_cpu[0])
    for key, cmd in (("--help", ["--help"]), ("frequencies", ["frequencies", "--speed", "1225"]),
                     ("simulate", ["simulate", "-q"]),
                     ("simulate --out", ["simulate", "-q", "--out", "run.nc"])):
        times[key].append(_wall([*CLI, *cmd], work, src))
        times[key + " cpu"].append(_last_cpu[0])
    waterfall = [*WATERFALL, "--speeds", speeds]
    times["waterfall"].append(_wall([*CLI, *waterfall], work, src))
    times["waterfall cpu"].append(_last_cpu[0])
    (work / "cli.nc").unlink()
    # The same command ended by os._exit once its work is done and its output flushed: the
    # difference is the interpreter's teardown of the process.
    times["waterfall os._exit"].append(_python(
        "import os, sys; from millvib.cli import main; "
        f"code = main({waterfall!r}); sys.stdout.flush(); sys.stderr.flush(); os._exit(code)",
        work, src))
    times["waterfall os._exit cpu"].append(_last_cpu[0])
    for label, before, after in _PARTS:
        base = times["pass"][-1] if before == "pass" else _python(before, work, src)
        base_cpu = times["pass cpu"][-1] if before == "pass" else _last_cpu[0]
        times[label].append(_python(after, work, src) - base)
        times[label + " cpu"].append(_last_cpu[0] - base_cpu)
        (work / "part.nc").unlink(missing_ok=True)


def _fmt(values: list[float]) -> str:
    return (f"{statistics.median(values):6.2f} s [{min(values):.2f}-{max(values):.2f}]"
            if values else "     -")


def _diff(a: list[float], b: list[float]) -> list[float]:
    """Round by round differences (the two were measured in the same round)."""
    return [x - y for x, y in zip(a, b, strict=True)]


def _report(name: str, t: dict[str, list[float]], speeds: str) -> None:
    def both(key: str) -> tuple[list[float], list[float]]:
        return t[key], t[key + " cpu"]

    def minus(a: str, b: str) -> tuple[list[float], list[float]]:
        return _diff(t[a], t[b]), _diff(t[a + " cpu"], t[b + " cpu"])

    print(f"{name}:                                        wall [range]          "
          "CPU (user + system) [range]")
    rows = [
        ("python -c pass (interpreter start)", both("pass")),
        ("millvib --help", both("--help")),
        ("millvib frequencies --speed 1225", both("frequencies")),
        ("millvib simulate (default run)", both("simulate")),
        ("  in a warm process: simulate().summary()", both("warm simulate")),
        ("  command - warm process", minus("simulate", "warm simulate")),
        ("millvib simulate --out F", both("simulate --out")),
        ("  in a warm process: simulate() + write_dataset", both("warm simulate_out")),
        ("  command - warm process", minus("simulate --out", "warm simulate_out")),
        (f"de3 waterfall --speeds {speeds}, warm process, run_many", both("warm run_many")),
        ("  warm process, run_to_file (parts and file)", both("warm run_to_file")),
        ("  millvib waterfall --severity de3 --out F", both("waterfall")),
        ("  command - run_to_file", minus("waterfall", "warm run_to_file")),
        ("  command - run_many", minus("waterfall", "warm run_many")),
        ("  the command ended by os._exit after its work", both("waterfall os._exit")),
        ("  interpreter teardown (command - os._exit)", minus("waterfall", "waterfall os._exit")),
        ("  part store and file (run_to_file - run_many)", minus("warm run_to_file",
                                                                "warm run_many")),
    ]
    rows += [(f"  {label}", both(label)) for label, _before, _after in _PARTS]
    for label, (wall, cpu) in rows:
        print(f"  {label:<70s} {_fmt(wall)}  {_fmt(cpu)}")


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="rounds (default 3)")
    parser.add_argument("--speeds", default="100:2300:10",
                        help="the waterfall's speeds START:STOP:STEP (default: 221 speeds)")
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
                _round(work, src, times[name], args.speeds)
            print(f"  round {k + 1} of {args.repeat} done, load average {_load()}",
                  flush=True)
        for name in trees:
            _report(name, times[name], args.speeds)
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
