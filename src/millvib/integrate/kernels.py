"""Compiled (numba) twins of the model right-hand side and the classical RK4.

The readable reference is :func:`millvib.mill.model.rhs` on
:func:`millvib.integrate.rk4.integrate`; this module computes the same equations of motion
(eq. 25) with the same bearing force (eqs. 4, 6-8, 12, 13-20, 21) and the same Butcher
tableau (:data:`millvib.integrate.rk4.RK4`), allocation-free inside the time loop:

* :func:`integrate_one` returns the whole run (states and bearing force at every sample);
  plans with event-aligned step boundaries (:mod:`.plan`, :mod:`.events`) run on
  :func:`.stepping.grid_loop`, fixed-step plans and run-ups on :func:`.loops.integrate_loop`;
* :func:`run_batch` integrates many runs in parallel (a thread pool over kernels that release
  the GIL, longest runs first) and keeps only the steady window of x2 and of the work-roll
  acceleration a2; :func:`map_batch` also reduces each window in the worker that made it;
* :func:`bearing_force` evaluates F_b at given (t, u), the twin of
  :func:`millvib.mill.model.bearing_force_at`.

Where the fast path computes differently from the reference (all of it is tested in
``tests/backends``):

* Roller angles (eq. 22). The smooth parts of the force use sin/cos(phi_j) by angle addition:
  per step one sin/cos pair of the cage angle omega_c*t_k, rotated by the fixed stage
  increments omega_c*c_i*dt, then combined with the sin/cos of the roller offsets
  2*pi*(j-1)/Z. Every step starts again from omega_c*t_k, so nothing accumulates. The error
  in sin/cos(phi_j) is below :data:`ANGLE_ERROR_BOUND` * (1 + omega_c*t), the size of the
  rounding the reference makes when it forms phi_j = offset + omega_c*t.
* Fault branches (eqs. 4, 6-8, 13-19). Only rollers that can be over a pit are examined (a
  candidate range of roller indices with a margin), and for those the pit tests, the release
  gamma and the contact length repeat the reference's floating-point operations (phi_j =
  offset + omega_c*t, mod 2*pi, the same comparisons), so a roller is over a pit in the fast
  path exactly when it is in the reference.
* The contact law max(delta, 0)^(10/9) (eq. 21) is :func:`pow_10_9`: a vectorisable inverse
  ninth root (bit-pattern first guess, two fourth-order corrections), relative error below
  :data:`POW_REL_ERROR_BOUND` for delta >= :data:`DELTA_FLOOR_MM`. (It aims at the exact
  exponent 10/9; the reference's float exponent differs from it by 1.2e-17, a relative
  difference below 1e-16 for any deformation of the model.)
* The sum over rollers (eq. 21) runs in :data:`LANES` partial sums (a fixed order), so it
  rounds differently from numpy's pairwise sum.

* Variable speed (run-ups): the angles come from a speed schedule
  (:class:`millvib.mill.model.SpeedSchedule`), evaluated per stage time in closed form with
  the reference's operations; sin/cos(phi_j) then start from sin/cos of that cage angle.

No fast-math flags are used: every operation rounds as written (no fused multiply-adds:
``benchmarks/bench_engine.py`` measured an llvm.fma intrinsic to buy about 1 %, so it was
removed; the ninth-root contact law buys about 3-4x over the library power and stays). The
model constants enter the kernel as one float64 vector built by :func:`pack`; its layout is
the ``P_*`` index constants of :mod:`.packing`.

The engine is split by job: :mod:`.plan` (the run plan), :mod:`.events` (closed-form event
times and step boundaries), :mod:`.packing` (the constant vector and shared numbers),
:mod:`.scalars` (scalar twins of the reference functions), :mod:`.loops` (workspace, pit
marks, roller sum, the fixed-step time loop and the force loop), :mod:`.stepping` (the time
loop on step boundaries) and this module (the Python entry points).
"""

from __future__ import annotations

import math
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

import numpy as np

from millvib._compiled.packing import *  # noqa: F403  (the P_* layout, re-exported)
from millvib._compiled.packing import (
    ANGLE_ERROR_BOUND,
    DELTA_FLOOR_MM,
    LANES,
    N_PACKED,
    P_OMEGA_C,
    P_Z,
    POW_REL_ERROR_BOUND,
    S_AC,
    S_AS,
    S_WC,
    S_WS,
    Array,
    pack,
    schedule_table,
)
from millvib._compiled.scalars import _rotate, jit, pow_10_9
from millvib.errors import IntegrationError, MillvibError
from millvib.integrate.accelerometer import A2_STATES, record_run
from millvib.integrate.loops import forces_loop, integrate_loop
from millvib.integrate.plan import RunPlan
from millvib.integrate.rk4 import RK4, ButcherTableau
from millvib.integrate.stepping import grid_loop
from millvib.mill.model import ModelConstants, SpeedSchedule, accelerations

_T = TypeVar("_T")


# --------------------------------------------------------------------------------------------
# Python entry points.
# --------------------------------------------------------------------------------------------
def tableau_arrays(tableau: ButcherTableau) -> tuple[Array, Array, Array]:
    """(c, A, b) of an explicit tableau as contiguous float64 arrays for the kernel."""
    a = np.ascontiguousarray(tableau.A, dtype=np.float64)
    if np.any(np.triu(a) != 0.0):
        raise MillvibError("kernels: the Butcher tableau must be explicit (A strictly lower)")
    return (np.ascontiguousarray(tableau.c, dtype=np.float64), a,
            np.ascontiguousarray(tableau.b, dtype=np.float64))


_TABLEAU = tableau_arrays(RK4)
_DENSE = np.ascontiguousarray(RK4.dense, dtype=np.float64)
_NO_STATES = np.empty((0, 6))
_NONE = np.empty(0)


def _diverged(status: int, dt: float, last: Array) -> IntegrationError:
    return IntegrationError(
        f"integration diverged at t = {status * dt:.6g} s (state {last.tolist()}); "
        "try a smaller dt_s"
    )


def integrate_one(c: ModelConstants, plan: RunPlan, schedule: SpeedSchedule | None = None,
                  progress: Callable[[int], None] | None = None, chunk_steps: int = 200_000
                  ) -> tuple[Array, Array]:
    """Fast twin of :func:`millvib.simulate.integrate_reference`: the states (n_steps + 1, 6)
    [m, m/s] at t_k = k*dt from rest, and F_b [N] (eq. 21) at each sample, at constant speed
    or along ``schedule``. With ``progress``, the run goes in chunks of ``chunk_steps`` steps
    and ``progress(k)`` is called after each (the result does not depend on the chunks).

    A recorded plan (``plan.integration``) integrates its integration and returns what
    its accelerometer records, at the plan's own samples."""
    if plan.integration is not None:
        m = plan.integration.n_steps / max(plan.n_steps, 1)
        inner_cb = None if progress is None else (lambda k: progress(min(plan.n_steps,
                                                                         int(k / m))))
        states_i, force_i = integrate_one(c, plan.integration, schedule, inner_cb, chunk_steps)
        return record_run(plan, states_i, c, force_i)
    states = np.empty((plan.n_steps + 1, 6))
    force = np.empty(plan.n_steps + 1)
    y = np.zeros(6)
    p, table = pack(c), schedule_table(c, schedule)
    if plan.boundaries is not None:
        _on_grid(p, table, plan, y, states, force, 0, _NONE, _NONE)
        if progress is not None:
            progress(plan.n_steps)
        return states, force
    step = plan.n_steps if progress is None else max(1, chunk_steps)
    k = 0
    while True:
        end = min(k + step, plan.n_steps)
        status = integrate_loop(p, table, *_TABLEAU, plan.dt_s, k, end, y, states, force, 0,
                                _NONE, _NONE)
        if status >= 0:
            raise _diverged(status, plan.dt_s, y)
        if progress is not None:
            progress(end)
        if end == plan.n_steps:
            return states, force
        k = end


def _on_grid(p: Array, table: Array, plan: RunPlan, y: Array, states: Array, force: Array,
             first: int, x2w: Array, a2w: Array) -> None:
    """Integrate on the plan's step boundaries (constant speed only)."""
    if table.shape[0] != 1 or table[0, S_AS] != 0.0 or table[0, S_AC] != 0.0:
        raise MillvibError("a plan with event-aligned steps needs a constant speed; plan a "
                           "run-up with fixed_step=True")
    tb, kinds, nudge, dense_steps, dense_samples = plan.grid_arrays()
    status = grid_loop(p, table[0, S_WC], table[0, S_WS], *_TABLEAU, _DENSE, tb, kinds, nudge,
                       dense_steps, dense_samples, plan.dt_s, y, states, force, first, x2w,
                       a2w)
    if status >= 0:
        raise IntegrationError(
            f"integration diverged at t = {tb[status]:.6g} s (state "
            f"{y.tolist()}); try a smaller dt_s")


def _recorded_window(p: Array, table: Array, c: ModelConstants, plan: RunPlan
                     ) -> tuple[Array, Array]:
    """The accelerometer's output (states, F_b) over the steady window of a recorded plan,
    integrating from rest but keeping only the internal samples the window is made of, and
    recording only what x2 and a2 need (x3 and v3 are NaN)."""
    inner = plan.integration
    assert inner is not None
    first, last = plan.recorded_rows()
    states, force = np.empty((last - first + 1, 6)), np.empty(last - first + 1)
    y = np.zeros(6)
    if inner.boundaries is not None:
        _on_grid(p, table, inner, y, states, force, first, _NONE, _NONE)
    else:
        status = integrate_loop(p, table, *_TABLEAU, inner.dt_s, 0, last, y, states, force,
                                first, _NONE, _NONE)
        if status >= 0:
            raise _diverged(status, inner.dt_s, y)
    return record_run(plan, states, c, force, window=True, columns=A2_STATES)


def bearing_force(c: ModelConstants, t: Array, u_m: Array,
                  schedule: SpeedSchedule | None = None) -> Array:
    """F_b(u, t) of eq. (21) [N] at times ``t`` [s] and relative displacements u = x2 - x3
    ``u_m`` [m] (1-d, same length), at constant speed or along ``schedule``, with the
    kernel's arithmetic: the compiled twin of :func:`millvib.mill.model.bearing_force_at`."""
    t_arr = np.ascontiguousarray(t, dtype=np.float64).ravel()
    u_arr = np.ascontiguousarray(u_m, dtype=np.float64).ravel()
    if t_arr.shape != u_arr.shape:
        raise MillvibError(f"bearing_force: {t_arr.size} times but {u_arr.size} displacements")
    out = np.empty(t_arr.size)
    forces_loop(pack(c), schedule_table(c, schedule), t_arr, u_arr, out)
    return out


@jit()
def roller_sin_cos(p: Array, t: float, dt: float, c_stage: float) -> tuple[Array, Array]:
    """sin and cos of the roller angles phi_j (eq. 22) at t + c_stage*dt [s] as the kernel
    forms them: cage angle omega_c*t rotated by omega_c*c_stage*dt, then by the offsets.
    (For tests of :data:`ANGLE_ERROR_BOUND`.)"""
    z = int(p[P_Z])
    oc = p[P_OMEGA_C]
    theta0 = oc * t
    ct, st = _rotate(math.cos(theta0), math.sin(theta0), math.cos(oc * (c_stage * dt)),
                     math.sin(oc * (c_stage * dt)))
    s = np.empty(z)
    c = np.empty(z)
    for j in range(z):
        offset = 2.0 * np.pi * float(j) / float(z)
        c[j], s[j] = _rotate(math.cos(offset), math.sin(offset), ct, st)
    return s, c


def default_threads() -> int:
    """Worker threads of :func:`run_batch` by default: the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - platforms without sched_getaffinity
        return max(1, os.cpu_count() or 1)


def map_batch(
    constants: list[ModelConstants],
    plans: list[RunPlan],
    reduce: Callable[[int, Array, Array], _T],
    threads: int | None = None,
    cancel: threading.Event | None = None,
) -> list[_T]:
    """Integrate every run (constants[i] on plans[i]) from rest and hand its steady window
    (samples n_settle .. n_settle + n_window - 1) of x2 [m] and of the work-roll acceleration
    a2 [m/s^2] (eq. 25 with F_b at the sample) to ``reduce(i, x2, a2)``, in the worker thread
    that ran it; return the reductions in input order.

    A recorded plan (``plan.integration``) keeps only the internal samples its window is
    made of (:meth:`RunPlan.recorded_rows`) and records them through its accelerometer: the
    same numbers as that window of :func:`integrate_one`'s whole record, bit for bit.

    The runs go to ``threads`` worker threads (default :func:`default_threads`), longest
    first; the kernel releases the GIL, and so do numpy and scipy.fft on large arrays, so a
    reduction overlaps the other runs. Only the windows of the runs in progress are held.
    Results do not depend on the thread count. A run that diverges raises
    :class:`~millvib.errors.IntegrationError` whose ``run_index`` is i (runs not yet started
    are cancelled). Once ``cancel`` is set, runs not yet started are skipped and give None.
    """
    if len(constants) != len(plans):
        raise MillvibError(
            f"batch: {len(constants)} constants but {len(plans)} plans; they must pair up"
        )
    if not plans:
        return []
    packed = [pack(c) for c in constants]
    tables = [schedule_table(c, None) for c in constants]

    def one(i: int) -> _T:
        if cancel is not None and cancel.is_set():
            return None  # type: ignore[return-value]
        try:
            return integrate(i)
        except IntegrationError as exc:
            exc.run_index = i
            raise

    def integrate(i: int) -> _T:
        plan = plans[i]
        if plan.integration is not None:  # the accelerometer's output, as simulate's
            states, force = _recorded_window(packed[i], tables[i], constants[i], plan)
            a2 = accelerations(states[:, :3].T, states[:, 3:].T, force, constants[i])[1]
            return reduce(i, np.ascontiguousarray(states[:, 1]), np.ascontiguousarray(a2))
        x2w, a2w, y = np.empty(plan.n_window), np.empty(plan.n_window), np.zeros(6)
        if plan.boundaries is not None:
            _on_grid(packed[i], tables[i], plan, y, _NO_STATES, _NONE, plan.n_settle, x2w, a2w)
            return reduce(i, x2w, a2w)
        status = integrate_loop(packed[i], tables[i], *_TABLEAU, plan.dt_s, 0, plan.n_steps,
                                y, _NO_STATES, _NONE, plan.n_settle, x2w, a2w)
        if status >= 0:
            raise _diverged(status, plan.dt_s, y)
        return reduce(i, x2w, a2w)

    workers = min(default_threads() if threads is None else max(1, threads), len(plans))
    order = sorted(range(len(plans)),
                   key=lambda i: -plans[i].integration_steps * constants[i].rollers)
    if workers == 1:
        done = {i: one(i) for i in order}
    else:
        pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="millvib-run")
        try:
            futures = {i: pool.submit(one, i) for i in order}
            done = {i: futures[i].result() for i in order}
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    return [done[i] for i in range(len(plans))]


def _windows(i: int, x2: Array, a2: Array) -> tuple[Array, Array]:
    return x2, a2


def run_batch(
    constants: list[ModelConstants], plans: list[RunPlan], threads: int | None = None
) -> list[tuple[Array, Array]]:
    """Integrate every run (constants[i] on plans[i]) from rest and return, for each, the
    steady window (samples n_settle .. n_settle + n_window - 1) of x2 [m] and of the work-roll
    acceleration a2 [m/s^2] (eq. 25 with F_b at the sample). Only the windows are stored.

    Parallel over ``threads`` worker threads (default: all usable cores), longest runs
    first; see :func:`map_batch`, which can also reduce each window in its worker.
    """
    return map_batch(constants, plans, _windows, threads)


__all__ = [
    "ANGLE_ERROR_BOUND",
    "DELTA_FLOOR_MM",
    "LANES",
    "N_PACKED",
    "POW_REL_ERROR_BOUND",
    "bearing_force",
    "default_threads",
    "integrate_one",
    "map_batch",
    "pack",
    "pow_10_9",
    "roller_sin_cos",
    "run_batch",
]
