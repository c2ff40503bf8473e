"""The simulated accelerometer against the former output: band agreement, refinement, cost.

    python benchmarks/accelerometer.py [--duration S] [--cases de3:1000,de6:2300]
        [--sample-rate HZ --bandwidth HZ] [--fine-dt S]

For each case (severity:speed): the a2 amplitude spectrum, summed (RMS) per 2 kHz band, of
the default run against a finely integrated run (a fixed step of about 1 us, through the same
accelerometer), for the former output (the integrator's own grid, 2*steps_per_period samples
per highest natural period, a2 sampled on it; the fine run then band-limited by the same
anti-alias filter and read on the bands up to that grid's Nyquist) and for the accelerometer
output (bands up to 0.8*bandwidth_hz); the relative change of x2 p2p and the a2 indicators
when steps_per_period and steps_per_event are doubled; the wall time of one run, new/old,
in this process.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import time
import warnings

import numpy as np


def _band_rms(a: np.ndarray, dt: float, top: float, width: float = 2000.0) -> np.ndarray:
    from millvib.analysis import amplitude_spectrum

    f, amp = amplitude_spectrum(a, dt, None)
    edges = np.arange(0.0, top + 1e-9, width)
    return np.array([np.sqrt(np.sum(amp[(f >= lo) & (f < hi)] ** 2))
                     for lo, hi in itertools.pairwise(edges)])


def _quantities(x2: np.ndarray, a2: np.ndarray) -> dict[str, float]:
    from millvib.analysis import indicators

    ind = indicators(a2)
    return {"x2 p2p": float(np.ptp(x2)), "a2 peak": ind.peak, "a2 rms": ind.rms,
            "crest": ind.crest, "kurtosis": ind.kurtosis}


def _old_plan(p, s):
    import math

    from millvib.integrate import plan as pl
    from millvib.operating import settling_time

    ev = pl.event_times(p)
    period = ev["highest natural period"]
    per_period = pl.FIXED_FACTOR * s.steps_per_period
    settle = settling_time(p) if s.settle_s is None else s.settle_s
    window = s.duration_s - settle
    n_window = per_period * math.ceil(window / period * (1 - 1e-12))
    dt = window / n_window
    n_settle = round(settle / dt)
    fine = {k: T / s.steps_per_event for k, T in ev.items() if k != "highest natural period"}
    fine["coarse"] = 1.5 * dt
    from millvib.integrate.events import event_boundaries

    g = event_boundaries(p, dt, n_settle + n_window, fine, 1, s.max_steps, 3)
    return pl.RunPlan(dt_s=dt, n_steps=n_settle + n_window, n_settle=n_settle,
                      n_window=n_window, dt_rule_s=dt, rule="old", **g._asdict())


def _window(c, plan):
    from millvib.integrate import kernels

    [(x2, a2)] = kernels.run_batch([c], [plan], threads=1)
    return x2, a2


def main() -> None:
    from millvib import CompoundFault, Parameters, SolverSettings
    from millvib.mill import model
    from millvib.simulate import plan_run

    ap = argparse.ArgumentParser()
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--cases", default="de3:1000,de6:2300")
    ap.add_argument("--fine-dt", type=float, default=1e-6)
    ap.add_argument("--sample-rate", type=float, default=51200.0)
    ap.add_argument("--bandwidth", type=float, default=20000.0)
    args = ap.parse_args()
    for case in args.cases.split(","):
        sev, rpm = case.split(":")
        p = Parameters(fault=CompoundFault.preset(sev))
        p = dataclasses.replace(p, operation=dataclasses.replace(p.operation,
                                                                 speed_rpm=float(rpm)))
        c = model.prepare(p)
        s = SolverSettings(duration_s=args.duration, sample_rate_hz=args.sample_rate,
                           bandwidth_hz=args.bandwidth)
        s2 = dataclasses.replace(s, steps_per_period=2 * s.steps_per_period,
                                 steps_per_event=2 * s.steps_per_event)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fine_plan = plan_run(p, dataclasses.replace(s, dt_s=args.fine_dt))
        plan, plan2 = plan_run(p, s), plan_run(p, s2)
        old, old2 = _old_plan(p, s), _old_plan(p, s2)
        _window(c, plan)
        _window(c, old)  # warm up
        t0 = time.perf_counter()
        new_w = _window(c, plan)
        t1 = time.perf_counter()
        old_w = _window(c, old)
        t2 = time.perf_counter()
        fine_w = _window(c, fine_plan)
        new2_w, old2_w = _window(c, plan2), _window(c, old2)
        bw, dt_out = plan.sensor.bandwidth_hz, plan.dt_s
        ref = _band_rms(fine_w[1], dt_out, 0.8 * bw)
        new = _band_rms(new_w[1], dt_out, 0.8 * bw)
        top_old = 2000.0 * np.floor(0.5 / old.dt_s / 2000.0)
        ref_old = _band_rms(fine_w[1], dt_out, min(top_old, 0.8 * bw))
        oldb = _band_rms(old_w[1], old.dt_s, min(top_old, 0.8 * bw))
        print(f"\n{sev} at {rpm} r/min, {args.duration} s (window {plan.window_s:.3g} s); fine "
              f"run: fixed step {fine_plan.integration.dt_s:.3g} s through the accelerometer "
              f"({plan.sensor.sample_rate_hz:g} Hz, band {bw:g} Hz)")
        print("a2 per-2 kHz-band RMS, |run/fine - 1|:")
        print("  band [kHz]   former output   accelerometer")
        for i, r in enumerate(ref):
            o = f"{abs(oldb[i] / ref_old[i] - 1):13.2%}" if i < oldb.size else " " * 13
            print(f"  {2 * i:2d}-{2 * i + 2:2d}       {o}   {abs(new[i] / r - 1):13.3%}")
        q_new, q_new2 = _quantities(*new_w), _quantities(*new2_w)
        q_old, q_old2 = _quantities(*old_w), _quantities(*old2_w)
        q_fine = _quantities(*fine_w)
        print("doubling steps_per_period and steps_per_event, |change|; and vs the fine run:")
        print("  quantity     former    accelerometer   accel. vs fine")
        for k in q_new:
            print(f"  {k:10s} {abs(q_old2[k] / q_old[k] - 1):9.2e}   "
                  f"{abs(q_new2[k] / q_new[k] - 1):9.2e}      "
                  f"{abs(q_new[k] / q_fine[k] - 1):9.2e}")
        print(f"wall time of one run (window only, 1 thread): former {t2 - t1:.3f} s, "
              f"accelerometer {t1 - t0:.3f} s, ratio {(t1 - t0) / (t2 - t1):.2f}; "
              f"RK4 steps {old.integration_steps} -> {plan.integration_steps}; force "
              f"evaluations {old.force_evaluations(True)} -> {plan.force_evaluations()}")


if __name__ == "__main__":
    main()
