"""The compiled bearing and mill terms the engine's loops drive: the roller workspace, the pit
marks of one instant, the roller sum of eq. (21), the speed-schedule lookups, the packed
constants unpacked, and eq. (25), :func:`millvib.mill.model.eom` itself compiled. Each term's
physics is in :mod:`millvib._compiled.scalars` (one compiled twin per reference function of
:mod:`millvib.bearing` and :mod:`millvib.mill.model`).

numba's disk cache is keyed on the source file of each compiled function, not on the files of
the functions it inlines: after editing this package or :func:`millvib.mill.model.eom`,
remove ``src/millvib/_compiled/__pycache__/*.nb*`` and ``src/millvib/integrate/__pycache__/*.nb*``
so the loops are compiled again.
"""


from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from millvib._compiled.packing import (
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
    S_AS,
    S_T,
    TWO_PI,
    ZONE_MARGIN,
)
from millvib._compiled.scalars import (
    _candidate_range,
    _inner_length,
    _outer_release,
    _roller_term,
    _wrap_index,
    deformation_coefficients,
    in_load_zone,
    inner_stiffness,
    jit,
    release_terms,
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
    roller's term (:func:`~millvib._compiled.scalars._roller_term`; the rows of the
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


