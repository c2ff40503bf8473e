"""The compiled engine's drivers: the RK4 time loop of eq. (25) and the bearing force at given
(t, u), built from the compiled terms of :mod:`millvib._compiled.forces` (the roller workspace,
the pit marks of one instant, the roller sum of eq. 21; their physics in
:mod:`millvib._compiled.scalars`; eq. 25 is :func:`millvib.mill.model.eom` itself, compiled).

The roll and cage angles come from a speed-schedule table (rows t_i, omega_s, accel_s,
angle_s, omega_c, accel_c, angle_c; :meth:`millvib.mill.model.SpeedSchedule.table`). With one
constant piece the loops run the constant-speed arithmetic (cage angle omega_c*t_k per step,
rotated by the fixed stage increments omega_c*c_i*dt). Otherwise the pit tests take each
stage time's angles from its piece in closed form (:func:`~millvib._compiled.scalars.piece_angle`),
and the smooth part rotates sin/cos of the cage angle at t_k by the stage increment
omega_c(t_k)*h + a_c*h^2/2 (h = c_i*dt, :func:`~millvib._compiled.scalars.small_cos_sin`);
a stage beyond the next knot takes sin/cos of its own angle.

numba's disk cache is keyed on the source file of each compiled function, not on the files
of the functions it inlines: after editing :mod:`millvib._compiled` or
:func:`millvib.mill.model.eom`, remove ``src/millvib/integrate/__pycache__/*.nb*`` and
``src/millvib/_compiled/__pycache__/*.nb*`` so the loops are compiled again.
"""

from __future__ import annotations

import math

import numpy as np

from millvib._compiled.forces import (
    W_CO,
    W_K,
    W_Q,
    W_R,
    W_SO,
    W_TERM,
    Array,
    contact_constants,
    eom,
    force_sum,
    is_constant,
    mark_pits,
    piece_index,
    pit_constants,
    pits_near,
    structure_constants,
    workspace,
)
from millvib._compiled.packing import (
    LANES,
    P_IN_START,
    S_AC,
    S_ANG_C,
    S_ANG_S,
    S_AS,
    S_T,
    S_WC,
    S_WS,
)
from millvib._compiled.scalars import (
    _rotate,
    jit,
    piece_angle,
    small_cos_sin,
)


@jit(inline=True)
def advance(y: Array, kx: Array, tab_b: Array, h: float) -> bool:
    """The step's end state y + h*sum_i b_i*k_i, in place; whether it is finite."""
    finite = True
    for m in range(6):
        acc = 0.0
        for i in range(tab_b.size):
            acc += tab_b[i] * kx[i, m]
        y[m] = y[m] + h * acc
        finite = finite and math.isfinite(y[m])
    return finite


@jit(inline=True)
def record_sample(k: int, y: Array, fb: float, full: bool, states: Array, force: Array, first: int,
            n_win: int, x2w: Array, a2w: Array, m1: float, m2: float, m3: float, k0: float,
            k1: float, k2: float, k3: float, c1: float, c2: float, c3: float) -> None:
    """Sample k: its state and F_b [N] to row k - first of ``states``, ``force`` (``full``;
    the rows first .. first + len(states) - 1), or x2 [m] and a2 [m/s^2] in the window."""
    if full:
        if first <= k < first + states.shape[0]:
            for m in range(6):
                states[k - first, m] = y[m]
            force[k - first] = fb
    elif first <= k < first + n_win:
        x2w[k - first] = y[1]
        a2w[k - first] = eom(y[0], y[1], y[2], y[3], y[4], y[5], fb, m1, m2, m3, k0, k1, k2,
                             k3, c1, c2, c3)[1]



@jit()
def integrate_loop(p: Array, sched: Array, tab_c: Array, tab_a: Array, tab_b: Array,
                   dt: float, k_start: int, n_steps: int, y: Array, states: Array,
                   force: Array, first: int, x2w: Array, a2w: Array) -> int:
    """Explicit Runge-Kutta (tableau tab_c, tab_a, tab_b) from the state ``y`` at sample
    ``k_start`` to sample ``n_steps``, step ``dt`` [s]; samples at t_k = k*dt; F_b at a sample
    is that of the step's first stage (for the last sample evaluated once more).

    With ``states`` of rows: samples first .. first + len(states) - 1 (of those the loop
    reaches) to ``states`` [m, m/s] and F_b [N] to ``force``, row k - first. With ``states``
    of no rows: x2 [m] and a2 [m/s^2] (eq. 25) of samples first .. first + x2w.size - 1 to
    ``x2w``, ``a2w``. ``y`` receives the final state. Returns -1, or the index of the first
    sample that is not finite.
    """
    full = states.shape[0] > 0
    m1, m2, m3, k0, k1, k2, k3, c1, c2, c3 = structure_constants(p)
    to_mm, y0_ca, ca, p_0, rows_ca, consistent = contact_constants(p)
    z, has_outer, out_centre, out_half, has_inner, in_half, zone_lo, zone_hi = pit_constants(p)
    start = p[P_IN_START]
    constant = is_constant(sched)
    oc, os_ = sched[0, S_WC], sched[0, S_WS]
    ws, touched = workspace(p)
    so, co, kj, qj, rj, terms = ws[W_SO], ws[W_CO], ws[W_K], ws[W_Q], ws[W_R], ws[W_TERM]
    part = np.zeros(LANES)
    n_touched = 0
    t_marked = math.nan  # time the pit marks belong to (none yet)
    hint = 0
    n_stages = tab_b.size
    rot_c = np.empty(n_stages)  # cos, sin of the stage increments omega_c*c_i*dt
    rot_s = np.empty(n_stages)
    for i in range(n_stages):
        rot_c[i] = math.cos(oc * (tab_c[i] * dt))
        rot_s[i] = math.sin(oc * (tab_c[i] * dt))
    kx = np.zeros((n_stages, 6))  # stage derivatives
    yi = np.zeros(6)  # stage state
    n_win = states.shape[0] if full else x2w.size  # the samples recorded: first .. + n_win
    status = -1
    done = False
    ct0 = st0 = ct = st = 0.0
    n_pieces = sched.shape[0]
    t_next = w_k = a_k = 0.0
    for k in range(k_start, n_steps + 1):
        t = k * dt
        if constant:
            theta0 = oc * t
            ct0, st0 = math.cos(theta0), math.sin(theta0)
        else:  # cage angle, speed and acceleration at t_k, and where the piece ends
            hint = piece_index(sched, t, hint)
            t_h = sched[hint, S_T]
            theta0 = piece_angle(t, t_h, sched[hint, S_WC], sched[hint, S_AC],
                                 sched[hint, S_ANG_C])
            ct0, st0 = math.cos(theta0), math.sin(theta0)
            a_k = sched[hint, S_AC]
            w_k = sched[hint, S_WC] + a_k * (t - t_h)
            t_next = sched[hint + 1, S_T] if hint + 1 < n_pieces else math.inf
        if k == n_steps and not first <= k < first + n_win:
            break  # the last sample is not needed
        for i in range(n_stages):
            ti = t + tab_c[i] * dt
            for m in range(6):
                acc = 0.0
                for j in range(i):
                    acc += tab_a[i, j] * kx[j, m]
                yi[m] = y[m] + dt * acc
            if constant:
                ct, st = _rotate(ct0, st0, rot_c[i], rot_s[i])
            elif ti < t_next:
                h = tab_c[i] * dt
                cd, sd = small_cos_sin(w_k * h + (0.5 * a_k * h) * h)
                ct, st = _rotate(ct0, st0, cd, sd)
            if ti != t_marked:
                if constant:
                    theta = oc * ti  # omega_c*t of eq. (22), rounded as in the reference
                    phase = start + os_ * ti
                else:
                    hs = piece_index(sched, ti, hint)
                    t_i = sched[hs, S_T]
                    phase = start + piece_angle(ti, t_i, sched[hs, S_WS], sched[hs, S_AS],
                                                sched[hs, S_ANG_S])
                    theta = piece_angle(ti, t_i, sched[hs, S_WC], sched[hs, S_AC],
                                        sched[hs, S_ANG_C])
                    if not ti < t_next:
                        ct, st = math.cos(theta), math.sin(theta)
                if n_touched > 0 or pits_near(theta, phase, z, has_outer, out_centre, out_half,
                                              has_inner, in_half, zone_lo, zone_hi):
                    n_touched = mark_pits(p, ws, touched, n_touched, theta, phase)
                t_marked = ti
            fb = force_sum(so, co, kj, qj, rj, terms, part, ct, st, yi[1] - yi[2], to_mm,
                           y0_ca, ca, p_0, rows_ca, consistent)
            if i == 0:  # ---- samples
                record_sample(k, y, fb, full, states, force, first, n_win, x2w, a2w, m1, m2,
                              m3, k0, k1, k2, k3, c1, c2, c3)
                if k == n_steps:
                    done = True
                    break
            kx[i, 0], kx[i, 1], kx[i, 2] = yi[3], yi[4], yi[5]  # ---- eq. (25)
            kx[i, 3], kx[i, 4], kx[i, 5] = eom(yi[0], yi[1], yi[2], yi[3], yi[4], yi[5], fb,
                                               m1, m2, m3, k0, k1, k2, k3, c1, c2, c3)
        if done:
            break
        if not advance(y, kx, tab_b, dt):  # ---- y + dt*sum_i b_i*k_i
            status = k + 1
            break
    return status


@jit()
def forces_loop(p: Array, sched: Array, t_query: Array, u_query: Array, out: Array) -> None:
    """F_b(u_query[i], t_query[i]) of eq. (21) [N] to ``out``, with the arithmetic of
    :func:`integrate_loop`. Twin of :func:`millvib.mill.model.bearing_force_at`."""
    to_mm, y0_ca, ca, p_0, rows_ca, consistent = contact_constants(p)
    z, has_outer, out_centre, out_half, has_inner, in_half, zone_lo, zone_hi = pit_constants(p)
    start = p[P_IN_START]
    constant = is_constant(sched)
    oc, os_ = sched[0, S_WC], sched[0, S_WS]
    ws, touched = workspace(p)
    so, co, kj, qj, rj, terms = ws[W_SO], ws[W_CO], ws[W_K], ws[W_Q], ws[W_R], ws[W_TERM]
    part = np.zeros(LANES)
    n_touched = 0
    t_marked = math.nan
    hint = 0
    ct = st = 0.0
    for k in range(t_query.size):
        ti = t_query[k]
        if constant:
            ct, st = math.cos(oc * ti), math.sin(oc * ti)
        if ti != t_marked:
            if constant:
                theta = oc * ti
                phase = start + os_ * ti
            else:
                hint = piece_index(sched, ti, hint)
                t_i = sched[hint, S_T]
                phase = start + piece_angle(ti, t_i, sched[hint, S_WS], sched[hint, S_AS],
                                            sched[hint, S_ANG_S])
                theta = piece_angle(ti, t_i, sched[hint, S_WC], sched[hint, S_AC],
                                    sched[hint, S_ANG_C])
                ct, st = math.cos(theta), math.sin(theta)
            if n_touched > 0 or pits_near(theta, phase, z, has_outer, out_centre, out_half,
                                          has_inner, in_half, zone_lo, zone_hi):
                n_touched = mark_pits(p, ws, touched, n_touched, theta, phase)
            t_marked = ti
        out[k] = force_sum(so, co, kj, qj, rj, terms, part, ct, st, u_query[k], to_mm,
                           y0_ca, ca, p_0, rows_ca, consistent)


__all__ = ["advance", "forces_loop", "integrate_loop", "record_sample"]
