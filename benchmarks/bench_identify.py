"""Identification benchmark: wall time of a default ``millvib.identify`` (budget 300, outer
width and inner area free) on a 3 s recording at 25.6 kHz and 300 r/min, beside two
baselines measured in this process: one simulation of one fit window and one analysis of
one fit window (what each candidate costs, before batching).

    python benchmarks/bench_identify.py [--budget N]

Target: a default identification under 60 s on 2 cores. The load average at the start is
printed because other work on the machine slows every figure.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "identify"))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=int, default=300)
    args = ap.parse_args()
    from identify_recordings import DAQ_HZ, recording

    import millvib
    from millvib.parameters import CompoundFault, Parameters, SolverSettings

    print(f"cores {os.cpu_count()}, load average at start {os.getloadavg()[0]:.2f}")
    x = recording(3.0, 300.0, 300.0, duration_s=3.0)
    window = 1.2
    p = Parameters(fault=CompoundFault.from_area(3.0, 300.0)).with_speed(300.0)
    s = SolverSettings(min_window_s=window, min_window_revolutions=0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        millvib.simulate(p, s)  # compile
        t0 = time.perf_counter()
        for _ in range(5):
            millvib.simulate(p, s)
        sim = (time.perf_counter() - t0) / 5
    n = round(window * DAQ_HZ)
    comps = ["outer race", "inner race"]
    millvib.analyze(x[:n], DAQ_HZ, 300.0, components=comps)
    t0 = time.perf_counter()
    for _ in range(5):
        millvib.analyze(x[:n], DAQ_HZ, 300.0, components=comps)
    ana = (time.perf_counter() - t0) / 5
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # counted in res.warnings
        res = millvib.identify(x, DAQ_HZ, 300.0, budget=args.budget)
    fit = time.perf_counter() - t0
    print(f"one simulation of a {window:g} s window: {sim * 1e3:.1f} ms")
    print(f"one analysis of a {window:g} s window:   {ana * 1e3:.1f} ms")
    print(f"identify, budget {args.budget}: {fit:.1f} s for {res.evaluations} simulations "
          f"= {fit / sim:.0f} x one simulation, {fit / (res.evaluations * (sim + ana)):.2f} x "
          f"their serial cost (simulation + analysis each)")
    e = res.estimate
    print("estimate: " + ", ".join(f"{k} {v['value']:.4g} [{v['low']:.4g}, {v['high']:.4g}]"
                                   for k, v in e.items()) + " (truth 3 mm, 300 mm^2)")
    print(f"misfit {res.misfit:.3g} (poor-fit limit {res.misfit_limit:.3g}), "
          f"{len(res.warnings)} warning(s)")
    print(f"target < 60 s: {'met' if fit < 60 else 'NOT met'}")


if __name__ == "__main__":
    main()
