"""Engine benchmark: reference RK4, scipy solve_ivp, the compiled fast path (one run and a
batch over all cores) on one fixed case; one 221-speed waterfall with the former fixed-step
rule and with event-aligned steps; the accuracy of each rule against one 4x-refined run on
the same output grid, side by side with the roller evaluations; the step-halving change of
every reported quantity; what the hand-made LLVM intrinsics buy.

    python benchmarks/bench_engine.py [--quick]

Fixed case: severity de3, 1000 r/min, dt = 5e-6 s, 1 s simulated (200 000 RK4 steps). A
roller evaluation is one roller's contribution to one bearing-force evaluation: a fixed-step
RK4 run makes steps * 4 stages * Z of them; an event-aligned run also Z at each recorded sample
that is no step's first stage (inside a step, or on an event); solve_ivp makes nfev * Z. Batch
runs (the waterfall, the accuracy table) record the steady window only and evaluate no other
sample (RunPlan.force_evaluations(window_only=True)). Slow engines run a shorter
interval and are scaled to 1 s (printed as such). All ratios are against a baseline measured
in this process. Timings are wall clock of this process; the load average at the start is
printed because other work on the machine slows every figure."""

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


#: The resolution rule before event-aligned stepping: a fixed step of min(passage/20,
#: highest natural period/40) everywhere (the fixed step plan_run still takes by default).
OLD_RULE = "fixed step min(passage/20, period/40)"
QUANTITIES = ("x2 p2p", "a2 peak", "a2 rms", "crest", "kurtosis", "10 lines")


def _quantities(c: Any, plan: Any) -> tuple[dict[str, float], Any]:
    """The reported quantities of one run (x2 p2p, a2 indicators) and its x2 spectrum."""
    from millvib.analysis import amplitude_spectrum, indicators
    from millvib.integrate import kernels

    [(x2, a2)] = kernels.run_batch([c], [plan], threads=1)
    ind = indicators(a2)
    _, amp = amplitude_spectrum(x2, plan.dt_s, 5000.0)
    return ({"x2 p2p": float(np.ptp(x2)), "a2 peak": ind.peak, "a2 rms": ind.rms,
             "crest": ind.crest, "kurtosis": ind.kurtosis}, amp)


def _change(a: tuple[dict[str, float], Any], b: tuple[dict[str, float], Any]
            ) -> dict[str, float]:
    """Relative change of every quantity from run a to the refined run b (lines: at the ten
    largest bins of b)."""
    out = {k: abs(a[0][k] / b[0][k] - 1.0) for k in a[0]}
    top = np.argsort(b[1])[-10:]
    out["10 lines"] = float(np.max(np.abs(a[1][top] / b[1][top] - 1.0)))
    return out


def _on_grid(p: Any, like: Any, steps: dict[str, float]) -> Any:
    """A plan on the output grid of ``like`` whose steps follow ``steps`` (limits [s] off the
    pits, "coarse", and over them; without pit limits: equal steps, no events), every sample
    a step boundary."""
    import dataclasses

    from millvib.integrate.events import event_boundaries

    g = event_boundaries(p, like.dt_s, like.n_steps, steps)
    assert not isinstance(g, int)
    return dataclasses.replace(like, **g._asdict())


def _accuracy(quick: bool, old_evals: float, new_evals: float) -> None:
    """Accuracy of each rule against one 4x-refined run, all on the same output grid (the
    default plan's: 40 samples a highest natural period, so the a2 peak and the lines are read
    at the same instants): the former rule as equal steps of at most its fixed step between the
    samples; the event-aligned default; the event-aligned steps with one step per sample (the
    coarse step not decoupled from the output interval). The reference steps on every event
    with steps of at most 1/4 of the former rule's step everywhere. On a subset of the
    waterfall's speeds; then the step-halving change of the issue's three cases."""
    from millvib.integrate.plan import event_times
    from millvib.mill import model
    from millvib.parameters import CompoundFault, Parameters, SolverSettings
    from millvib.simulate import plan_run

    speeds = [100.0, 1000.0, 2300.0] if quick else [100.0, 300.0, 500.0, 800.0, 1000.0,
                                                    1300.0, 1600.0, 2000.0, 2300.0]
    settings = SolverSettings(duration_s=1.3, settle_s=0.3)
    names = ("former rule", "event-aligned", "1 step/sample")
    worst = {name: {k: 0.0 for k in QUANTITIES} for name in names}
    evals = {name: 0 for name in names}
    params = Parameters(fault=CompoundFault.preset(CASE_SEVERITY))
    for n in speeds:
        p = params.with_speed(n)
        c = model.prepare(p)
        new = plan_run(p, settings)
        rule = new.dt_rule_s  # the former rule's fixed step (as plan_run(fixed_step=True))
        pits = {k: v for k, v in event_times(p).items() if k != "highest natural period"}
        ref = _on_grid(p, new, {**{k: rule / 4 for k in pits}, "coarse": rule / 4})
        plans = {"former rule": _on_grid(p, new, {"coarse": rule}),
                 "event-aligned": new,
                 "1 step/sample": _on_grid(p, new, {**{k: v / settings.steps_per_event
                                                       for k, v in pits.items()},
                                                    "coarse": new.dt_s})}
        r = _quantities(c, ref)
        for name, plan in plans.items():
            evals[name] += plan.force_evaluations(window_only=True) * c.rollers
            for k, v in _change(_quantities(c, plan), r).items():
                worst[name][k] = max(worst[name][k], v)
    print()
    print(f"  accuracy against one 4x-refined run (de3, 1.3 s runs, the same output grid, worst "
          f"over {len(speeds)} speeds {speeds[0]:g}-{speeds[-1]:g} r/min, relative change):")
    print("    " + f"{'rule':>15} {'roller evals':>12} " + " ".join(f"{k:>9}" for k in QUANTITIES))
    for name in names:
        print("    " + f"{name:>15} {evals[name]:12.3e} "
              + " ".join(f"{worst[name][k]:9.1e}" for k in QUANTITIES))
    better = [k for k in QUANTITIES if worst["event-aligned"][k] <= worst["former rule"][k]]
    print(f"    waterfall roller evaluations: former rule {old_evals:.3e}, event-aligned "
          f"{new_evals:.3e}: {old_evals / new_evals:.2f}x fewer; equal or better on "
          f"{len(better)} of {len(QUANTITIES)} quantities"
          + ("" if len(better) == len(QUANTITIES) else
             " (worse: " + ", ".join(k for k in QUANTITIES if k not in better) + ")"))
    print("  halving every step (refine=2), default record, relative change:")
    for severity, n in (("de1", 100.0), ("de3", 1000.0), ("de6", 2300.0)):
        p = Parameters(fault=CompoundFault.preset(severity)).with_speed(n)
        c = model.prepare(p)
        ch = _change(_quantities(c, plan_run(p, SolverSettings())),
                     _quantities(c, plan_run(p, SolverSettings(), refine=2)))
        print(f"    {severity} at {n:4g} r/min: "
              + ", ".join(f"{k} {v:.1e}" for k, v in ch.items()))


def _intrinsics(quick: bool) -> None:
    """What the hand-made LLVM intrinsics buy: the roller-term loop of the kernel (eqs. 20,
    21, 22) compiled three ways in this process: as shipped (plain a*b + c, the ninth-root
    contact law on the float64 bit pattern), with an llvm.fma intrinsic for every
    multiply-add (as the engine had it before; defined here), and with the library power
    x**(10/9)."""
    import math

    import numba
    from llvmlite import ir
    from numba.core import cgutils
    from numba.extending import intrinsic

    from millvib._compiled.packing import LANES
    from millvib._compiled.scalars import _contact_law

    def _fma_impl(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
        f64 = numba.types.float64

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            dbl = ir.DoubleType()
            fn = cgutils.get_or_insert_function(builder.module,
                                                ir.FunctionType(dbl, [dbl] * 3), "llvm.fma.f64")
            return builder.call(fn, list(args))

        return f64(f64, f64, f64), codegen

    fused = intrinsic(_fma_impl)

    @numba.njit(inline="always")
    def plain(a: float, b: float, c: float) -> float:
        return a * b + c

    @numba.njit(inline="always")
    def law_lib(d: float) -> float:
        return d ** (10.0 / 9.0) if d > 0.0 else 0.0

    def make(fma: Any, law: Any) -> Any:
        @numba.njit(nogil=True)
        def run(so: Any, co: Any, kj: Any, qj: Any, rj: Any, reps: int, p_s: float,
                p_c: float, p_0: float) -> float:
            terms = np.empty(so.size)
            part = np.zeros(LANES)
            total = 0.0
            for r in range(reps):
                ct, st = math.cos(1e-3 * r), math.sin(1e-3 * r)
                for j in range(so.size):
                    c = fma(co[j], ct, -(so[j] * st))
                    s = fma(so[j], ct, co[j] * st)
                    d = fma(p_s, s, fma(p_c - qj[j], c, p_0 - rj[j]))
                    terms[j] = law(d) * (kj[j] * s)
                for lane in range(LANES):
                    part[lane] = terms[lane]
                for b in range(LANES, so.size, LANES):
                    for lane in range(LANES):
                        part[lane] += terms[b + lane]
                total += part.sum()
            return total
        return run

    z = 48  # 42 rollers padded to whole lanes, as in the kernel's workspace
    off = 2 * np.pi * np.arange(z) / 42
    so, co = np.sin(off), np.cos(off)
    kj, qj, rj = np.full(z, 8e4), np.zeros(z), np.zeros(z)
    reps = 100_000 if quick else 500_000
    variants = {"plain a*b + c, ninth root (shipped)": make(plain, _contact_law),
                "llvm.fma, ninth root": make(fused, _contact_law),
                "plain, library x**(10/9)": make(plain, law_lib)}
    times = {}
    for name, fn in variants.items():
        fn(so, co, kj, qj, rj, 10, 0.0, 0.03, 0.01)  # compile
        times[name], _ = _timed(lambda fn=fn: fn(so, co, kj, qj, rj, reps, 0.0, 0.03, 0.01),
                                repeat=3)
    base = times["plain a*b + c, ninth root (shipped)"]
    print()
    print(f"  hand-made LLVM intrinsics, roller-term loop ({reps} x {z} roller terms, "
          "one thread, same process):")
    for name, t in times.items():
        print(f"    {name:<36} {t / (reps * z) * 1e9:6.2f} ns per roller term "
              f"({t / base:.2f}x the shipped time)")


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

    # ---- one waterfall: 221 speeds, de3, default resolution rule, 1 Hz bins; the former rule
    # (fixed step) on the same speeds as the baseline. A roller evaluation here counts every
    # bearing-force evaluation of the batch path, which records the steady window only
    # (RunPlan.force_evaluations(window_only=True): four a step, one at each window sample
    # inside a step or on an event), times Z.
    speeds = np.arange(100.0, 2301.0, 10.0)
    if args.quick:
        speeds = speeds[::10]
    points = [params.with_speed(float(n)) for n in speeds]
    settings = SolverSettings(duration_s=1.3, settle_s=0.3, backend="fast")
    plans = [plan_run(p, settings) for p in points]
    old_plans = [plan_run(p, settings, fixed_step=True) for p in points]
    evals = sum(pl.force_evaluations(window_only=True) * z for pl in plans)
    old_evals = sum(pl.force_evaluations(window_only=True) * z for pl in old_plans)
    constants = [model.prepare(p) for p in points]
    t_old, _ = _timed(lambda: kernels.map_batch(
        constants, old_plans, lambda i, x2, a2: summarise_window(x2, a2, old_plans[i], 1000.0)))
    t_wf, cpu_wf, results = _timed_cpu(
        lambda: run_many(points, settings, max_frequency_hz=1000.0))
    assert len(results) == len(points)
    print()
    print(f"  waterfall: {len(points)} speeds {speeds[0]:g}-{speeds[-1]:g} r/min, de3, "
          "1.3 s per run (0.3 s settle, 1 Hz bins), spectra to 1000 Hz")
    print(f"    former rule, {OLD_RULE}: {old_evals:.3e} roller evaluations, "
          f"{t_old:.1f} s wall (kernels.map_batch)")
    print(f"    event-aligned steps (default keys): {evals:.3e} roller evaluations, "
          f"{t_wf:.1f} s wall on {cores} cores (run_many), {t_wf * cores / evals * 1e9:.2f} ns "
          f"per roller evaluation per core (CPU time {cpu_wf:.1f} s)")
    print(f"    former / event-aligned: {old_evals / evals:.2f}x fewer roller evaluations, "
          f"{t_old / t_wf:.2f}x less wall time")
    if args.quick:
        all_speeds = np.arange(100.0, 2301.0, 10.0)
        all_evals = sum(plan_run(params.with_speed(float(n)), settings)
                        .force_evaluations(window_only=True) * z for n in all_speeds)
        print(f"    scaled to all {all_speeds.size} speeds: about {t_wf * all_evals / evals:.1f} s"
              " wall")
    print(f"    reference backend, estimated from its ns/roller eval: "
          f"{ref_ns * evals / 1e9 / 3600:.1f} h on one core")
    _accuracy(args.quick, old_evals, evals)
    _intrinsics(args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
