"""Run-up benchmark: a 30 s run-up from 100 to 2300 r/min for de3 (the command of the
README), integration (the better of two) and analysis timed separately, against a steady run
of the same simulated length measured in this process.

    python benchmarks/bench_runup.py [--quick]

``--quick`` runs a 3 s run-up over the same speeds instead. The load average at the start is
printed because other work on the machine slows every figure.
"""

from __future__ import annotations

import argparse
import os
import time


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a 3 s run-up instead of 30 s")
    args = parser.parse_args(argv)

    from millvib.integrate import kernels
    from millvib.parameters import CompoundFault, Parameters, SolverSettings
    from millvib.runup import SpeedProfile
    from millvib.simulate import simulate

    ramp_s = 3.0 if args.quick else 30.0
    params = Parameters(fault=CompoundFault.preset("de3"))
    profile = SpeedProfile.ramp(100.0, 2300.0, ramp_s)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"millvib run-up benchmark{' (--quick)' if args.quick else ''}: de3, 100 -> 2300 "
          f"r/min in {ramp_s:g} s; {kernels.default_threads()} cores usable, load average "
          f"{load:.2f} at start")
    simulate(params, speed=SpeedProfile.ramp(100.0, 2300.0, 0.01))  # compile or load the kernels

    t_int = float("inf")
    for _ in range(2):  # the better of two: the machine is shared
        start = time.perf_counter()
        result = simulate(params, speed=profile)
        t_int = min(t_int, time.perf_counter() - start)
    start = time.perf_counter()
    ds = result.to_xarray()
    t_ana = time.perf_counter() - start
    n = result.plan.n_steps
    evals = n * 4 * params.bearing.rollers
    print(f"  integration: {n} RK4 steps of {result.plan.dt_s:.3g} s ({result.plan.rule} at "
          f"2300 r/min) in {t_int:.2f} s = {t_int / evals * 1e9:.2f} ns per roller evaluation")
    print(f"  analysis (a2, spectrogram {ds['spectrogram'].shape}, order spectra, tracks): "
          f"{t_ana:.2f} s")
    print(f"  total: {t_int + t_ana:.2f} s on one core for the integration")

    steady_settings = SolverSettings(dt_s=result.plan.dt_s, duration_s=ramp_s, settle_s=0.3)
    t_steady = float("inf")
    for _ in range(2):
        start = time.perf_counter()
        simulate(params.with_speed(2300.0), steady_settings)
        t_steady = min(t_steady, time.perf_counter() - start)
    print(f"  steady run at 2300 r/min, same dt and length: {t_steady:.2f} s; run-up "
          f"integration / steady run = {t_int / t_steady:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
