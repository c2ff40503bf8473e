"""Engine benchmark: reference RK4, scipy solve_ivp, the compiled fast path (one run and a
batch over all cores) on one fixed case, and the wall time of one 221-speed waterfall.

    python benchmarks/bench_engine.py [--quick]

Fixed case: severity de3, 1000 r/min, dt = 5e-6 s, 1 s simulated (200 000 RK4 steps). A
roller evaluation is one roller's contribution to one bearing-force evaluation: an RK4 run
makes steps * 4 stages * Z of them; solve_ivp makes nfev * Z. Slow engines run a shorter
interval and are scaled to 1 s (printed as such). All ratios are against the reference
measured in this process. Timings are wall clock of this process; the load average at the
start is printed because other work on the machine slows every figure.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

CASE_SEVERITY = "de3"
CASE_SPEED_RPM = 1000.0
CASE_DT_S = 5e-6
CASE_DURATION_S = 1.0
STAGES = 4


def _timed(fn: Callable[[], Any], repeat: int = 1) -> tuple[float, Any]:
    """Best wall time of ``repeat`` calls [s] and the last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - start)
    return best, out


def _timed_cpu(fn: Callable[[], Any], repeat: int = 1) -> tuple[float, float, Any]:
    """Wall time [s] and CPU time of this process, all threads [s], of the call with the best
    wall time, and the last result."""
    best, cpu, out = float("inf"), float("nan"), None
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        out = fn()
        wall, used = time.perf_counter() - start, time.process_time() - start_cpu
        if wall < best:
            best, cpu = wall, used
    return best, cpu, out


def _row(name: str, ns_per_roller: float, steps_per_s_core: float, note: str,
         baseline_ns: float) -> None:
    ratio = baseline_ns / ns_per_roller
    print(f"  {name:<28} {ns_per_roller:12.2f} {steps_per_s_core:16.4g} {ratio:12.1f}x   {note}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="shorter runs and a 23-speed subset of the waterfall (scaled)")
    args = parser.parse_args(argv)

    import numba
    import scipy
    from scipy.integrate import solve_ivp

    from millvib.integrate import kernels
    from millvib.mill import model
    from millvib.parameters import CompoundFault, Parameters, SolverSettings
    from millvib.simulate import (
        RunPlan,
        integrate_reference,
        plan_run,
        run_many,
        summarise_window,
    )

    cores = kernels.default_threads()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"millvib engine benchmark{' (--quick)' if args.quick else ''}")
    print(f"  cpu: {platform.processor() or platform.machine()}, {cores} cores usable, "
          f"load average {load:.2f} at start; numpy {np.__version__}, scipy "
          f"{scipy.__version__}, numba {numba.__version__}")

    params = Parameters(fault=CompoundFault.preset(CASE_SEVERITY)).with_speed(CASE_SPEED_RPM)
    c = model.prepare(params)
    z = c.rollers

    def plan_for(duration_s: float) -> RunPlan:
        settle = min(0.3, duration_s / 2)
        return plan_run(params, SolverSettings(dt_s=CASE_DT_S, duration_s=duration_s,
                                               settle_s=settle))

    full = plan_for(CASE_DURATION_S)
    steps_full = full.n_steps
    print(f"  case: {CASE_SEVERITY}, {CASE_SPEED_RPM:g} r/min, Z = {z}, dt = {CASE_DT_S:g} s, "
          f"{CASE_DURATION_S:g} s simulated = {steps_full} RK4 steps = "
          f"{steps_full * STAGES * z:.3e} roller evaluations")

    # ---- reference: readable RK4 on the numpy right-hand side (short run, scaled)
    ref_steps = 300 if args.quick else 2000
    ref_plan = RunPlan(dt_s=CASE_DT_S, n_steps=ref_steps, n_settle=0, n_window=ref_steps,
                       dt_rule_s=full.dt_rule_s, rule=full.rule)
    t_ref, _ = _timed(lambda: integrate_reference(c, ref_plan))
    ref_ns = t_ref / (ref_steps * STAGES * z) * 1e9
    ref_steps_s = ref_steps / t_ref

    # ---- scipy solve_ivp on model.rhs (adaptive RK45, short run, scaled). Its step is capped
    # at the resolution rule's step: an adaptive step would otherwise stride over the pit
    # passages, which the quiet start from rest gives it no reason to resolve.
    ivp_span = 0.002 if args.quick else 0.01
    t_ivp, sol = _timed(lambda: solve_ivp(model.rhs, (0.0, ivp_span), np.zeros(6),
                                          method="RK45", args=(c,), rtol=1e-8, atol=1e-16,
                                          max_step=full.dt_rule_s))
    ivp_ns = t_ivp / (sol.nfev * z) * 1e9
    ivp_steps_s = sol.nfev / STAGES / t_ivp  # RHS evaluations / 4: RK4-step equivalents

    # ---- fast path: one run on one thread (compile and cache load excluded)
    fast_duration = 0.2 if args.quick else CASE_DURATION_S
    fast_plan = plan_for(fast_duration)
    kernels.integrate_one(c, plan_for(0.002))  # compile or load the cached kernel
    t_fast, _ = _timed(lambda: kernels.integrate_one(c, fast_plan), repeat=3)
    fast_ns = t_fast / (fast_plan.n_steps * STAGES * z) * 1e9
    fast_steps_s = fast_plan.n_steps / t_fast

    # ---- fast path: a batch of 8 runs over all cores (windows only)
    batch = 8
    t_batch, cpu_batch, _ = _timed_cpu(
        lambda: kernels.run_batch([c] * batch, [fast_plan] * batch), repeat=2)
    batch_evals = batch * fast_plan.n_steps * STAGES * z
    batch_ns_core = t_batch * cores / batch_evals * 1e9
    batch_steps_s_core = batch * fast_plan.n_steps / t_batch / cores

    print()
    print(f"  {'engine':<28} {'ns/roller eval':>12} {'RK4 steps/s/core':>16} "
          f"{'vs reference':>13}   note")
    _row("reference (numpy RK4)", ref_ns, ref_steps_s, f"{ref_steps} steps timed "
         f"({t_ref:.2f} s), scaled: {t_ref * steps_full / ref_steps:.0f} s per simulated s",
         ref_ns)
    _row("scipy solve_ivp RK45", ivp_ns, ivp_steps_s,
         f"{ivp_span:g} s simulated ({sol.nfev} RHS evals, max_step {full.dt_rule_s:.3g} s, "
         f"{t_ivp:.2f} s), scaled: {t_ivp / ivp_span:.0f} s per simulated s; "
         "steps = RHS evals / 4", ref_ns)
    _row("fast, one run, 1 thread", fast_ns, fast_steps_s,
         f"{fast_duration:g} s simulated in {t_fast:.3f} s", ref_ns)
    _row(f"fast, batch of {batch}, {cores} cores", batch_ns_core, batch_steps_s_core,
         f"{batch} x {fast_duration:g} s in {t_batch:.3f} s wall; per-core figure = wall x "
         f"cores; by CPU time of this process: {cpu_batch / batch_evals * 1e9:.2f} ns", ref_ns)
    print()
    print(f"  fast one run vs reference:        {ref_ns / fast_ns:8.1f}x per core")
    print(f"  fast one run vs solve_ivp RK45:   {ivp_ns / fast_ns:8.1f}x per roller evaluation, "
          f"{(t_ivp / ivp_span) / (t_fast / fast_duration):.1f}x per simulated second")
    print(f"  batch per core vs one run:        {fast_ns / batch_ns_core:8.2f}x "
          f"(parallel efficiency on {cores} cores; wall speed-up "
          f"{batch * t_fast / t_batch:.2f}x; this process got {cpu_batch / t_batch:.2f} of "
          f"{cores} cores)")
    print(f"  solve_ivp RK45 vs reference:      {ref_ns / ivp_ns:8.2f}x per roller evaluation")

    # ---- one waterfall: 221 speeds, de3, default resolution rule, 1 Hz bins
    speeds = np.arange(100.0, 2301.0, 10.0)
    if args.quick:
        speeds = speeds[::10]
    points = [params.with_speed(float(n)) for n in speeds]
    settings = SolverSettings(duration_s=1.3, settle_s=0.3, backend="fast")
    plans = [plan_run(p, settings) for p in points]
    evals = sum(pl.n_steps * STAGES * z for pl in plans)
    t_wf, cpu_wf, results = _timed_cpu(
        lambda: run_many(points, settings, max_frequency_hz=1000.0))
    assert len(results) == len(points)
    print()
    print(f"  waterfall: {len(points)} speeds {speeds[0]:g}-{speeds[-1]:g} r/min, de3, "
          f"default resolution rule, 1.3 s per run (0.3 s settle, 1 Hz bins), "
          f"run_many(backend='fast', max_frequency_hz=1000)")
    print(f"    {sum(pl.n_steps for pl in plans):.4g} RK4 steps, {evals:.3e} roller evaluations, "
          f"{t_wf:.1f} s wall on {cores} cores = {t_wf * cores / evals * 1e9:.2f} ns per roller "
          f"evaluation per core (CPU time of this process {cpu_wf:.1f} s: "
          f"{cpu_wf / evals * 1e9:.2f} ns)")
    t_map, _ = _timed(lambda: kernels.map_batch(
        [model.prepare(p) for p in points], [plan_run(p, settings) for p in points],
        lambda i, x2, a2: summarise_window(x2, a2, plans[i], 1000.0)))
    print(f"    the same through kernels.map_batch, spectra taken in the worker threads: "
          f"{t_map:.1f} s wall")
    if args.quick:
        all_speeds = np.arange(100.0, 2301.0, 10.0)
        all_evals = sum(plan_run(params.with_speed(float(n)), settings).n_steps * STAGES * z
                        for n in all_speeds)
        print(f"    scaled to all {all_speeds.size} speeds: about {t_wf * all_evals / evals:.0f} s"
              " wall")
    print(f"    reference backend, estimated from its ns/roller eval: "
          f"{ref_ns * evals / 1e9 / 3600:.1f} h on one core")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
