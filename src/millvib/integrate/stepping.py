"""Compiled RK4 on a grid of step boundaries (constant speed): the twin of
:func:`millvib.integrate.rk4.integrate_on` with :func:`millvib.mill.model.rhs`.

The steps go from boundary to boundary of a :class:`~millvib.integrate.plan.RunPlan`
(event times, substeps, output samples); samples are recorded at the boundaries whose kind
is a sample index, and the samples inside a step from the step's continuous extension. The
arithmetic per stage is that of :func:`.loops.integrate_loop` at constant speed, except that
the sin/cos of the cage angle come from the stage time itself (the steps are not all equal,
so there is no fixed rotation per stage), and a stage on an event boundary is evaluated
:data:`~millvib.integrate.plan.EVENT_NUDGE` of its step inside the step, as in the reference.
The force at a sample (recorded, and in a2) is F_b at the sample's own time: the first
stage's where that is the sample, else one more evaluation.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from millvib._compiled.forces import (
    contact_constants,
    eom,
    force_sum,
    mark_pits,
    pit_constants,
    pits_near,
    structure_constants,
    workspace,
)
from millvib._compiled.packing import (
    LANES,
    P_IN_START,
    Array,
)
from millvib._compiled.scalars import jit
from millvib.integrate.loops import advance, record_sample
from millvib.integrate.plan import EVENT_NUDGE


@jit(inline=True)
def _marked(p: Array, ws: Array, touched: NDArray[np.int64], n_touched: int, ti: float,
            oc: float, os_: float) -> int:
    """The pit marks of time ``ti`` (see :func:`.loops.mark_pits`): the new count."""
    z, has_outer, out_centre, out_half, has_inner, in_half, zone_lo, zone_hi = pit_constants(p)
    theta = oc * ti
    phase = p[P_IN_START] + os_ * ti
    if n_touched > 0 or pits_near(theta, phase, z, has_outer, out_centre, out_half, has_inner,
                                  in_half, zone_lo, zone_hi):
        n_touched = mark_pits(p, ws, touched, n_touched, theta, phase)
    return n_touched


@jit()
def grid_loop(p: Array, oc: float, os_: float, tab_c: Array, tab_a: Array, tab_b: Array,
              tab_d: Array, tb: Array, kinds: NDArray[np.int64], nudge: NDArray[np.bool_],
              dense_steps: NDArray[np.int64], dense_samples: NDArray[np.int64], dt: float,
              y: Array, states: Array, force: Array, first: int, x2w: Array,
              a2w: Array) -> int:
    """Explicit Runge-Kutta (tableau tab_c, tab_a, tab_b; continuous extension tab_d) from rest
    over the boundaries ``tb`` [s] at constant cage and roll speeds ``oc``, ``os_`` [rad/s];
    the stages of a step starting or ending on a boundary with ``nudge`` are evaluated
    EVENT_NUDGE of the step inside it. A boundary of kind k >= 0 is sample k; sample
    dense_samples[j] (at its own time dense_samples[j]*dt) lies inside step dense_steps[j].
    With ``states`` of rows, the state and F_b [N] of samples first .. first + len(states)
    - 1 go to ``states[k - first]``, ``force[k - first]``; with ``states`` of no rows, x2 [m]
    and a2 [m/s^2] of samples first .. first + x2w.size - 1 go to ``x2w``, ``a2w``. Returns -1,
    or the index of the boundary at which the state is first not finite."""
    full = states.shape[0] > 0
    m1, m2, m3, k0, k1, k2, k3, c1, c2, c3 = structure_constants(p)
    to_mm, y0_ca, ca, p_0, rows_ca, consistent = contact_constants(p)
    ws, touched = workspace(p)
    so, co, kj, qj, rj, terms = ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]
    part = np.zeros(LANES)
    n_touched = 0
    t_marked = math.nan
    t_trig = math.nan
    ct = st = 0.0
    n_stages = tab_b.size
    n_dense = tab_d.shape[1]
    kx = np.zeros((n_stages, 6))
    yi = np.zeros(6)
    wd = np.zeros(n_stages)
    n_win = states.shape[0] if full else x2w.size  # the samples recorded: first .. + n_win
    n_b = tb.size
    n_ds = dense_samples.size
    j_d = 0
    last_c = tab_c[n_stages - 1]
    for i in range(n_b):
        t = tb[i]
        kind = kinds[i]
        last = i == n_b - 1
        wanted = kind >= 0 and first <= kind < first + n_win
        if last and not wanted:
            break
        h = 0.0 if last else tb[i + 1] - t
        nudge_lo = EVENT_NUDGE * h if nudge[i] else 0.0
        nudge_hi = 0.0 if last or not nudge[i + 1] else EVENT_NUDGE * h
        if wanted and (nudge[i] or last):  # ---- a sample whose steps see F_b inside them
            if t != t_marked:
                n_touched = _marked(p, ws, touched, n_touched, t, oc, os_)
                t_marked = t
            fs = force_sum(so, co, kj, qj, rj, terms, part, math.cos(oc * t), math.sin(oc * t),
                           y[1] - y[2], to_mm, y0_ca, ca, p_0, rows_ca, consistent)
            record_sample(kind, y, fs, full, states, force, first, n_win, x2w, a2w, m1, m2, m3, k0,
                          k1, k2, k3, c1, c2, c3)
        if last:
            break
        for s in range(n_stages):
            ti = t + tab_c[s] * h
            if s == 0:
                ti = t + nudge_lo
            elif tab_c[s] == last_c and last_c == 1.0:
                ti = tb[i + 1] - nudge_hi
            for m in range(6):
                acc = 0.0
                for jj in range(s):
                    acc += tab_a[s, jj] * kx[jj, m]
                yi[m] = y[m] + h * acc
            if ti != t_marked:
                n_touched = _marked(p, ws, touched, n_touched, ti, oc, os_)
                t_marked = ti
            if ti != t_trig:  # (stages 2 and 3 share their time)
                ct, st = math.cos(oc * ti), math.sin(oc * ti)
                t_trig = ti
            fb = force_sum(so, co, kj, qj, rj, terms, part, ct, st, yi[1] - yi[2], to_mm, y0_ca,
                           ca, p_0, rows_ca, consistent)
            if s == 0 and wanted and not nudge[i]:  # ---- a sample: the first stage's F_b
                record_sample(kind, y, fb, full, states, force, first, n_win, x2w, a2w, m1, m2, m3,
                              k0, k1, k2, k3, c1, c2, c3)
            kx[s, 0], kx[s, 1], kx[s, 2] = yi[3], yi[4], yi[5]  # ---- eq. (25)
            kx[s, 3], kx[s, 4], kx[s, 5] = eom(yi[0], yi[1], yi[2], yi[3], yi[4], yi[5], fb,
                                               m1, m2, m3, k0, k1, k2, k3, c1, c2, c3)
        while j_d < n_ds and dense_steps[j_d] == i:  # ---- samples inside the step
            kd = dense_samples[j_d]
            j_d += 1
            if not first <= kd < first + n_win:
                continue
            td = float(kd) * dt
            theta = (td - t) / h
            for s in range(n_stages):
                acc = 0.0
                for q in range(n_dense - 1, -1, -1):
                    acc = acc * theta + tab_d[s, q]
                wd[s] = acc * theta
            for m in range(6):
                acc = 0.0
                for s in range(n_stages):
                    acc += wd[s] * kx[s, m]
                yi[m] = y[m] + h * acc
            if td != t_marked:
                n_touched = _marked(p, ws, touched, n_touched, td, oc, os_)
                t_marked = td
            fs = force_sum(so, co, kj, qj, rj, terms, part, math.cos(oc * td),
                           math.sin(oc * td), yi[1] - yi[2], to_mm, y0_ca, ca, p_0, rows_ca,
                           consistent)
            record_sample(kd, yi, fs, full, states, force, first, n_win, x2w, a2w, m1, m2, m3, k0,
                          k1, k2, k3, c1, c2, c3)
        if not advance(y, kx, tab_b, h):
            return i + 1
    return -1


__all__ = ["grid_loop"]
