"""The compiled engine's loops: the roller workspace, the pit marks of one instant, the roller
sum of eq. (21), and the two drivers built from them (the RK4 time loop of eq. 25 and the
bearing force at given (t, u)). The physics is in :mod:`millvib.integrate.scalars`; eq. (25)
is :func:`millvib.mill.model.eom` itself, compiled.

The roll and cage angles come from a speed-schedule table (rows t_i, omega_s, accel_s,
angle_s, omega_c, accel_c, angle_c; :meth:`millvib.mill.model.SpeedSchedule.table`). With one
constant piece the loops run the constant-speed arithmetic (cage angle omega_c*t_k per step,
rotated by the fixed stage increments omega_c*c_i*dt). Otherwise the pit tests take each
stage time's angles from its piece in closed form (:func:`~millvib.integrate.scalars.piece_angle`),
and the smooth part rotates sin/cos of the cage angle at t_k by the stage increment
omega_c(t_k)*h + a_c*h^2/2 (h = c_i*dt, :func:`~millvib.integrate.scalars.small_cos_sin`);
a stage beyond the next knot takes sin/cos of its own angle.

numba's disk cache is keyed on the source file of each compiled function, not on the files
of the functions it inlines: after editing :mod:`.scalars`, :mod:`.packing` or
:func:`millvib.mill.model.eom`, remove ``src/millvib/integrate/__pycache__/*.nb*`` (or touch
this file) so the loops are compiled again.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from millvib.integrate.packing import (
    INV_TWO_PI,
    LANES,
    P_A_IN,
    P_B_IN,
    P_C1,
    P_C2,
    P_C3,
    P_COEF,
    P_CONSISTENT,
    P_COS_A,
    P_D0,
    P_DB,
    P_IN_HALF,
    P_IN_START,
    P_INNER,
    P_K0,
    P_K1,
    P_K2,
    P_K3,
    P_K_HEALTHY,
    P_LE,
    P_M1,
    P_M2,
    P_M3,
    P_M_TO_MM,
    P_OUT_CENTRE,
    P_OUT_HALF,
    P_OUT_R0,
    P_OUTER,
    P_ROWS,
    P_SIN_A,
    P_Y0,
    P_Z,
    P_Z0,
    P_ZONE_HI,
    P_ZONE_LO,
    S_AC,
    S_ANG_C,
    S_ANG_S,
    S_AS,
    S_T,
    S_WC,
    S_WS,
    TWO_PI,
    ZONE_MARGIN,
)
from millvib.integrate.scalars import (
    _candidate_range,
    _fma,
    _inner_length,
    _outer_release,
    _roller_term,
    _rotate,
    _wrap_index,
    deformation_coefficients,
    in_load_zone,
    inner_stiffness,
    jit,
    piece_angle,
    release_terms,
    small_cos_sin,
)
from millvib.mill.model import eom as _eom_py

Array = NDArray[np.float64]

#: Rows of the roller workspace: sin and cos of the roller offsets, K_j, the release terms
#: q_j and r_j of eq. (20), the per-roller terms of eq. (21), and the offsets themselves.
W_SO, W_CO, W_K, W_Q, W_R, W_TERM, W_OFFSET = 0, 1, 2, 3, 4, 5, 6
N_ROWS = 7

#: Eq. (25), :func:`millvib.mill.model.eom` compiled for floats.
eom = jit(inline=True)(_eom_py)


@jit()
def workspace(p: Array) -> tuple[Array, NDArray[np.int64]]:
    """The roller workspace (rows ``W_*``, Z padded to a multiple of LANES; padding rollers
    carry zero stiffness) and the list of rollers whose K_j, q_j, r_j a pit has changed."""
    z = int(p[P_Z])
    zp = (z + LANES - 1) // LANES * LANES
    ws = np.zeros((N_ROWS, zp))
    for j in range(z):  # phi_j(0) = 2*pi*(j-1)/Z, eq. (22), as kinematics.roller_angles
        ws[W_OFFSET, j] = 2.0 * np.pi * float(j) / float(z)
        ws[W_SO, j] = math.sin(ws[W_OFFSET, j])
        ws[W_CO, j] = math.cos(ws[W_OFFSET, j])
        ws[W_K, j] = p[P_K_HEALTHY]
    return ws, np.zeros(2 * z, dtype=np.int64)


@jit()
def mark_pits(p: Array, ws: Array, touched: NDArray[np.int64], n_touched: int, theta: float,
              phase: float) -> int:
    """Restore the rollers marked before, then mark those over a pit when the cage angle is
    ``theta`` and the inner pit is at ``phase`` (unwrapped) [rad]: K_j (eqs. 4, 6-8, 12) and
    q_j, r_j (eqs. 13-20). Only candidate rollers near each pit are examined; for them the
    tests repeat the reference's floating-point operations (phi_j = offset + theta, mod
    2*pi), so a roller is over a pit here exactly when it is in the reference. Returns the
    new count of marked rollers.

    The candidates depend on positions only (the cage angle and the pit centre at this
    instant), not on how fast the angles change, so the search holds at variable speed."""
    k_healthy = p[P_K_HEALTHY]
    for n in range(n_touched):
        jj = touched[n]
        ws[W_K, jj] = k_healthy
        ws[W_Q, jj] = 0.0
        ws[W_R, jj] = 0.0
    n_touched = 0
    z = int(p[P_Z])
    ca, sa = p[P_COS_A], p[P_SIN_A]
    consistent = p[P_CONSISTENT] != 0.0
    if p[P_OUTER] != 0.0:
        out_centre, out_half = p[P_OUT_CENTRE], p[P_OUT_HALF]
        j0, j1 = _candidate_range(out_centre, out_half, theta, z)
        for j in range(j0, j1 + 1):
            jj = _wrap_index(j, z)
            gamma = _outer_release((ws[W_OFFSET, jj] + theta) % TWO_PI, out_centre, out_half,
                                   p[P_DB], p[P_OUT_R0])
            if gamma >= 0.0:
                ws[W_Q, jj], ws[W_R, jj] = release_terms(gamma, ca, sa, consistent)
                touched[n_touched] = jj
                n_touched += 1
    if p[P_INNER] != 0.0:
        zone_lo, zone_hi = p[P_ZONE_LO], p[P_ZONE_HI]
        approx = phase - TWO_PI * math.floor(phase * INV_TWO_PI)
        if zone_lo - ZONE_MARGIN < approx < zone_hi + ZONE_MARGIN:
            phi_de = phase % TWO_PI  # eq. (4)
            if in_load_zone(phi_de, zone_lo, zone_hi):  # eq. (6)
                in_half = p[P_IN_HALF]
                j0, j1 = _candidate_range(phi_de, in_half, theta, z)
                for j in range(j0, j1 + 1):
                    jj = _wrap_index(j, z)
                    length = _inner_length((ws[W_OFFSET, jj] + theta) % TWO_PI, phi_de,
                                           in_half, p[P_A_IN], p[P_B_IN], p[P_D0], p[P_LE])
                    if length >= 0.0:
                        ws[W_K, jj] = inner_stiffness(length, p[P_COEF])
                        touched[n_touched] = jj
                        n_touched += 1
    return n_touched


@jit(inline=True)
def pits_near(theta: float, phase: float, z: int, has_outer: bool, out_centre: float,
              out_half: float, has_inner: bool, in_half: float, zone_lo: float,
              zone_hi: float) -> bool:
    """Whether :func:`mark_pits` would find a candidate roller at cage angle ``theta`` with
    the inner pit at ``phase`` [rad] (the same candidate ranges and zone tests). When it is
    False and no roller is marked, :func:`mark_pits` would change nothing, and the loops skip
    the call (most instants: no roller is near a pit)."""
    if has_outer:
        j0, j1 = _candidate_range(out_centre, out_half, theta, z)
        if j1 >= j0:
            return True
    if has_inner:
        approx = phase - TWO_PI * math.floor(phase * INV_TWO_PI)
        if zone_lo - ZONE_MARGIN < approx < zone_hi + ZONE_MARGIN:
            phi_de = phase % TWO_PI
            if in_load_zone(phi_de, zone_lo, zone_hi):
                j0, j1 = _candidate_range(phi_de, in_half, theta, z)
                if j1 >= j0:
                    return True
    return False


@jit(inline=True)
def force_sum(so: Array, co: Array, kj: Array, qj: Array, rj: Array, terms: Array,
              part: Array, ct: float, st: float, u_m: float, p_m_to_mm: float, y0_ca: float,
              ca: float, p_0: float, rows_ca: float, consistent: bool) -> float:
    """F_b of eq. (21) [N] for the cage angle's (ct, st) and u = x2 - x3 ``u_m`` [m]: every
    roller's term (:func:`~millvib.integrate.scalars._roller_term`; the rows of the
    workspace: sin/cos of the offsets, K_j, q_j, r_j, and room for the terms) in a loop of
    four chains, summed in LANES partial sums (roller j into j mod LANES), then pairwise.
    Twin of :func:`millvib.bearing.contact.bearing_force` (which sums pairwise by numpy)."""
    zp = so.size
    quarter = zp // 4
    p_s, p_c = deformation_coefficients(u_m * p_m_to_mm, y0_ca, ca, consistent)
    for j in range(quarter):
        j1, j2, j3 = j + quarter, j + 2 * quarter, j + 3 * quarter
        terms[j] = _roller_term(so[j], co[j], kj[j], qj[j], rj[j], ct, st, p_s, p_c, p_0)
        terms[j1] = _roller_term(so[j1], co[j1], kj[j1], qj[j1], rj[j1], ct, st, p_s, p_c,
                                 p_0)
        terms[j2] = _roller_term(so[j2], co[j2], kj[j2], qj[j2], rj[j2], ct, st, p_s, p_c,
                                 p_0)
        terms[j3] = _roller_term(so[j3], co[j3], kj[j3], qj[j3], rj[j3], ct, st, p_s, p_c,
                                 p_0)
    for lane in range(LANES):
        part[lane] = terms[lane]
    for base in range(LANES, zp, LANES):
        for lane in range(LANES):
            part[lane] += terms[base + lane]
    return rows_ca * (
        (((part[0] + part[1]) + (part[2] + part[3]))
         + ((part[4] + part[5]) + (part[6] + part[7])))
        + (((part[8] + part[9]) + (part[10] + part[11]))
           + ((part[12] + part[13]) + (part[14] + part[15]))))


@jit(inline=True)
def piece_index(sched: Array, t: float, hint: int) -> int:
    """Index of the schedule piece holding ``t`` (the last knot <= t; 0 before the first),
    searched from ``hint``. Twin of :meth:`millvib.mill.model.SpeedSchedule.piece`."""
    n = sched.shape[0]
    while hint + 1 < n and t >= sched[hint + 1, S_T]:
        hint += 1
    while hint > 0 and t < sched[hint, S_T]:
        hint -= 1
    return hint


@jit(inline=True)
def is_constant(sched: Array) -> bool:
    """One piece without acceleration: the constant-speed arithmetic applies."""
    return sched.shape[0] == 1 and sched[0, S_AS] == 0.0 and sched[0, S_AC] == 0.0


@jit(inline=True)
def structure_constants(p: Array) -> tuple[float, float, float, float, float, float, float,
                                            float, float, float]:
    """m1, m2, m3 [kg], k0..k3 [N/m], c1..c3 [N s/m] of eq. (25), as :func:`eom` takes them."""
    return (p[P_M1], p[P_M2], p[P_M3], p[P_K0], p[P_K1], p[P_K2], p[P_K3], p[P_C1], p[P_C2],
            p[P_C3])


@jit(inline=True)
def contact_constants(p: Array) -> tuple[float, float, float, float, float, bool]:
    """What :func:`force_sum` takes of the contact law: to_mm [mm/m], y0*cos(alpha) [mm],
    cos(alpha), z0*sin(alpha) [mm] (eq. 20), N_rows*cos(alpha) (eq. 21), the formulation."""
    ca = p[P_COS_A]
    return (p[P_M_TO_MM], p[P_Y0] * ca, ca, p[P_Z0] * p[P_SIN_A], p[P_ROWS] * ca,
            p[P_CONSISTENT] != 0.0)


@jit(inline=True)
def pit_constants(p: Array) -> tuple[int, bool, float, float, bool, float, float, float]:
    """What :func:`pits_near` takes of the pits: Z, the outer pit (present, centre, half
    width [rad]), the inner pit (present, half width [rad]), the load zone's ends [rad]."""
    return (int(p[P_Z]), p[P_OUTER] != 0.0, p[P_OUT_CENTRE], p[P_OUT_HALF], p[P_INNER] != 0.0,
            p[P_IN_HALF], p[P_ZONE_LO], p[P_ZONE_HI])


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
    """Sample k: its state and F_b [N] (``full``), or x2 [m] and a2 [m/s^2] in the window."""
    if full:
        for m in range(6):
            states[k, m] = y[m]
        force[k] = fb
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

    With ``states`` of n_steps + 1 rows: samples k_start..n_steps to ``states`` [m, m/s] and
    F_b [N] to ``force``. With ``states`` of no rows: x2 [m] and a2 [m/s^2] (eq. 25) of samples
    first .. first + x2w.size - 1 to ``x2w``, ``a2w``. ``y`` receives the final state. Returns
    -1, or the index of the first sample that is not finite.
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
    n_win = x2w.size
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
        if not full and k == n_steps and not first <= k < first + n_win:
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


__all__ = [
    "_fma",
    "advance",
    "contact_constants",
    "eom",
    "force_sum",
    "forces_loop",
    "integrate_loop",
    "mark_pits",
    "piece_index",
    "pit_constants",
    "record_sample",
    "structure_constants",
    "workspace",
]
