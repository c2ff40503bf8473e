"""Compiled (numba) twins of the model right-hand side and the classical RK4.

The readable reference is :func:`millvib.mill.model.rhs` on
:func:`millvib.integrate.rk4.integrate`; this module computes the same equations of motion
(eq. 25) with the same bearing force (eqs. 4, 6-8, 12, 13-20, 21) and the same Butcher
tableau (:data:`millvib.integrate.rk4.RK4`), allocation-free inside the time loop:

* :func:`integrate_one` returns the whole run (states and bearing force at every sample);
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

No fast-math flags are used: every operation rounds as written (fused multiply-adds only where
:func:`_fma` is written out). The model constants enter the kernel as one float64 vector built
by :func:`pack`; its layout is the ``P_*`` index constants below.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TYPE_CHECKING, Any, TypeVar, cast

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils
from numba.extending import intrinsic
from numpy.typing import NDArray

from millvib.bearing import contact, faults
from millvib.errors import IntegrationError, MillvibError
from millvib.integrate.rk4 import RK4, ButcherTableau
from millvib.mill.model import M_TO_MM, ModelConstants

if TYPE_CHECKING:
    from millvib.simulate import RunPlan

Array = NDArray[np.float64]
_F = TypeVar("_F", bound=Callable[..., Any])
_T = TypeVar("_T")


def _jit(inline: bool = False) -> Callable[[_F], _F]:
    """numba.njit with the module's options: on-disk cache, GIL released, no fast-math.
    ``inline`` inlines the function into its compiled callers (only used for functions of
    scalars: inlined array arguments would cost reference counting in the loop)."""
    return cast("Callable[[_F], _F]", numba.njit(cache=True, nogil=True,
                                                  inline="always" if inline else "never"))


# --------------------------------------------------------------------------------------------
# Packed constants: the layout of the float64 vector the kernel reads (built by ``pack``).
# --------------------------------------------------------------------------------------------
P_M1, P_M2, P_M3 = 0, 1, 2  #: masses m1, m2, m3 [kg]
P_K0, P_K1, P_K2, P_K3 = 3, 4, 5, 6  #: stiffnesses k0..k3 [N/m]
P_C1, P_C2, P_C3 = 7, 8, 9  #: dampings c1..c3 [N*s/m]
P_Z = 10  #: roller count Z (an integer stored as float)
P_ROWS = 11  #: roller rows N_rows acting in parallel, eq. (21)
P_COS_A, P_SIN_A = 12, 13  #: cos(alpha), sin(alpha) of the contact angle
P_LE = 14  #: roller effective length Le [mm]
P_DB = 15  #: roller mean diameter Db [mm]
P_D0 = 16  #: outer raceway mean diameter D0 [mm]
P_A_IN, P_B_IN = 17, 18  #: inner pit semi-axes a (axial), b_i (circumferential) [mm]
P_OMEGA_S, P_OMEGA_C = 19, 20  #: roll and cage angular speeds, eqs. (5), (23) [rad/s]
P_IN_START = 21  #: inner pit angle at t = 0 [rad]
P_Y0, P_Z0 = 22, 23  #: initial contact deformations y0, z0 [mm]
P_CONSISTENT = 24  #: 1.0 for the "consistent" formulation of eq. (20), 0.0 for "paper"
P_COEF = 25  #: constant of the line-contact law, eq. (9) [N/mm^(10/9) per mm^(8/9)]
P_K_HEALTHY = 26  #: roller stiffness with L_ej = Le, eq. (12) [N/mm^(10/9)]
P_OUT_HALF = 27  #: half angular width of the outer pit phi_do/2, eq. (13); 0 if none [rad]
P_OUT_R0 = 28  #: outer raceway radius r0 = D0/2 [mm]
P_IN_HALF = 29  #: half angular width of the inner pit phi_di/2, eq. (7); 0 if none [rad]
P_OUTER = 30  #: 1.0 if there is an outer pit
P_INNER = 31  #: 1.0 if there is an inner pit
P_OUT_CENTRE = 32  #: centre of the outer pit, faults.OUTER_FAULT_CENTRE [rad]
P_ZONE_LO, P_ZONE_HI = 33, 34  #: load zone of the inner pit, faults.LOAD_ZONE [rad]
P_M_TO_MM = 35  #: metres to millimetres for u = x2 - x3 in eq. (20), model.M_TO_MM
N_PACKED = 36

#: Smallest contact deformation the contact law resolves [mm]: 0 < delta < DELTA_FLOOR_MM
#: is evaluated at DELTA_FLOOR_MM (an absolute error below 1e-300 mm^(10/9)). Large
#: deformations overflow to inf where delta^(10/9) does (1.5e277 mm).
DELTA_FLOOR_MM = 1e-270
#: Relative error bound of :func:`pow_10_9` for delta >= DELTA_FLOOR_MM (tested).
POW_REL_ERROR_BOUND = 4e-15
#: Bound on the error of the kernel's sin/cos(phi_j), relative to 1 + |omega_c*t| (tested).
ANGLE_ERROR_BOUND = 2e-15
#: Roller arrays are padded to a multiple of this (padding rollers carry zero stiffness):
#: the roller loop runs four chains of 4-wide vectors, and the roller sum keeps this many
#: partial sums (written out for 16 in _kernel).
LANES = 16

_TWO_PI = faults.TWO_PI
_INV_TWO_PI = 1.0 / _TWO_PI
_STIFF_DIVISOR = 2.0 ** (10.0 / 9.0)  # eq. (12), as contact.roller_stiffness
_EIGHT_NINTHS = 8.0 / 9.0
#: Margin of the pit candidate searches [roller spacings]; far above their rounding (1e-12).
_MARGIN = 1e-6
#: Margin of the approximate load-zone pre-test [rad].
_ZONE_MARGIN = 1e-9

#: Kernel modes: whole run, steady window only, bearing force at given (t, u).
_FULL, _WINDOW, _FORCES = 0, 1, 2


def pack(c: ModelConstants) -> Array:
    """The model constants as the float64 vector of the ``P_*`` layout.

    Derived numbers (cos/sin of alpha, the healthy roller stiffness of eq. 12, the pit half
    widths of eqs. 7 and 13) are computed here with the reference's own functions, so both
    backends start from identical values; the reference's module constants (pit centre,
    load zone, unit conversion) travel here too rather than being frozen into the compiled,
    disk-cached kernel.
    """
    p = np.zeros(N_PACKED)
    p[P_M1], p[P_M2], p[P_M3] = c.m1, c.m2, c.m3
    p[P_K0], p[P_K1], p[P_K2], p[P_K3] = c.k0, c.k1, c.k2, c.k3
    p[P_C1], p[P_C2], p[P_C3] = c.c1, c.c2, c.c3
    p[P_Z] = c.rollers
    p[P_ROWS] = c.rows
    p[P_COS_A], p[P_SIN_A] = np.cos(c.alpha), np.sin(c.alpha)
    p[P_LE], p[P_DB], p[P_D0] = c.roller_length, c.roller_diameter, c.outer_race_diameter
    p[P_A_IN], p[P_B_IN] = c.inner_axial, c.inner_circ
    p[P_OMEGA_S], p[P_OMEGA_C] = c.omega_s, c.omega_c
    p[P_IN_START] = c.inner_start
    p[P_Y0], p[P_Z0] = c.y0, c.z0
    p[P_CONSISTENT] = 1.0 if c.consistent else 0.0
    p[P_COEF] = c.coefficient
    p[P_K_HEALTHY] = contact.roller_stiffness(np.array([c.roller_length]), c.coefficient)[0]
    r0 = 0.5 * c.outer_race_diameter
    p[P_OUT_R0] = r0
    p[P_OUT_CENTRE] = faults.OUTER_FAULT_CENTRE
    p[P_ZONE_LO], p[P_ZONE_HI] = faults.LOAD_ZONE
    p[P_M_TO_MM] = M_TO_MM
    if c.outer_width > 0.0:
        p[P_OUTER] = 1.0
        p[P_OUT_HALF] = 0.5 * faults.outer_fault_angular_width(c.outer_width, r0)
    if c.inner_axial > 0.0 and c.inner_circ > 0.0:
        p[P_INNER] = 1.0
        p[P_IN_HALF] = 0.5 * faults.inner_fault_angular_width(c.inner_circ,
                                                               c.outer_race_diameter)
    return p


def _tableau_arrays(tableau: ButcherTableau) -> tuple[Array, Array, Array]:
    """(c, A, b) of an explicit tableau as contiguous float64 arrays for the kernel."""
    a = np.ascontiguousarray(tableau.A, dtype=np.float64)
    if np.any(np.triu(a) != 0.0):
        raise MillvibError("kernels: the Butcher tableau must be explicit (A strictly lower)")
    return (np.ascontiguousarray(tableau.c, dtype=np.float64), a,
            np.ascontiguousarray(tableau.b, dtype=np.float64))


# --------------------------------------------------------------------------------------------
# Scalar building blocks (bit casts, fused multiply-add, the contact law, angle addition).
# --------------------------------------------------------------------------------------------
def _bitcast_intrinsic(src: Any, dst: Any, llvm_dst: Any) -> Any:
    def impl(typingctx: Any, x: Any) -> Any:
        if x != src:
            return None

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            return builder.bitcast(args[0], llvm_dst)

        return dst(src), codegen

    return intrinsic(impl)


#: The bit pattern of a float64 as int64, and back (LLVM bitcast: vectorisable).
_f64_bits = cast("Callable[[float], int]", _bitcast_intrinsic(
    numba.types.float64, numba.types.int64, ir.IntType(64)))
_bits_f64 = cast("Callable[[np.int64], float]", _bitcast_intrinsic(
    numba.types.int64, numba.types.float64, ir.DoubleType()))


def _fma_impl(typingctx: Any, a: Any, b: Any, c: Any) -> Any:
    f64 = numba.types.float64
    if not all(isinstance(v, numba.types.Float) for v in (a, b, c)):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        dbl = ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(dbl, [dbl] * 3),
                                            "llvm.fma.f64")
        return builder.call(fn, [context.cast(builder, v, t, f64)
                                 for v, t in zip(args, signature.args, strict=True)])

    return f64(f64, f64, f64), codegen


#: a*b + c with one rounding (llvm.fma: the FMA instruction, or libm where there is none).
_fma = cast("Callable[[float, float, float], float]", intrinsic(_fma_impl))

#: Bit pattern of 1.0.
_ONE_BITS = 0x3FF0000000000000
#: First guess of x^(-1/9) from the bit pattern of x: bits(1)*10/9 - bits(x)/9, lowered by
#: 0.053 units of the exponent (minimises the worst first-guess error, about 3 %).
_GUESS_OFFSET = _ONE_BITS * (10.0 / 9.0) - 0.053 * 2.0**52
_NINTH = 1.0 / 9.0
# Taylor coefficients of (1 - r)^(-1/9) = 1 + r/9 + 5 r^2/81 + 95 r^3/2187 + ...
_S1 = 1.0 / 9.0
_S2 = _S1 * (1.0 + 1.0 / 9.0) / 2.0
_S3 = _S2 * (2.0 + 1.0 / 9.0) / 3.0
_S4 = _S3 * (3.0 + 1.0 / 9.0) / 4.0


@_jit(inline=True)
def _inv_root9_step(x: float, z: float) -> float:
    """One fourth-order correction of z ~ x^(-1/9): z*(1 - r)^(-1/9) with r = 1 - x*z^9,
    by its Taylor polynomial to r^4 (a 3 % error becomes 4e-5, 4e-5 becomes 1e-16). Written
    for a short dependency chain (Estrin form)."""
    z2 = z * z
    xz = x * z
    z4 = z2 * z2
    z8 = z4 * z4
    r = _fma(-z8, xz, 1.0)
    r2 = r * r
    lo = r * _fma(r, _S2, _S1)  # r/9 + 5 r^2/81
    hi = _fma(r, _S4, _S3)
    return _fma(z, _fma(r2 * r, hi, lo), z)


@_jit(inline=True)
def _pow_10_9_pos(x: float) -> float:
    """x^(10/9) for normal x > 0 as (x*z^4)^2, z = x^(-1/9): first guess from the bit
    pattern, two corrections of :func:`_inv_root9_step`. Branch-free, no library calls; no
    intermediate overflows or underflows before the result does."""
    z = _bits_f64(np.int64(_fma(float(_f64_bits(x)), -_NINTH, _GUESS_OFFSET)))
    z = _inv_root9_step(x, z)
    z = _inv_root9_step(x, z)
    z2 = z * z
    h = x * (z2 * z2)  # x^(5/9)
    return h * h


@_jit(inline=True)
def _contact_law(d: float) -> float:
    """max(d, 0)^(10/9) of eq. (21) for a contact deformation d [mm]. [mm^(10/9)]"""
    pw = _pow_10_9_pos(d if d > DELTA_FLOOR_MM else DELTA_FLOOR_MM)
    return pw if d > 0.0 else 0.0


@_jit()
def pow_10_9(delta: Array) -> Array:
    """max(delta, 0)^(10/9) elementwise, the contact law of eq. (21), exactly as the kernel
    computes it (relative error < POW_REL_ERROR_BOUND for delta >= DELTA_FLOOR_MM).
    [mm^(10/9)]"""
    out = np.empty_like(delta)
    for i in range(delta.size):
        out[i] = _contact_law(delta[i])
    return out


@_jit(inline=True)
def _roller_term(so: float, co: float, kj: float, qj: float, rj: float, ct: float, st: float,
                 p_s: float, p_c: float, p_0: float) -> float:
    """K_j * max(delta_j, 0)^(10/9) * sin(phi_j) of one roller, eq. (21): sin/cos(phi_j)
    from the offset's (so, co) and the cage angle's (ct, st) (eq. 22), and
    delta_j = p_s*sin(phi_j) + (p_c - q_j)*cos(phi_j) + p_0 - r_j [mm], eq. (20). [N]"""
    c, s = _rotate(co, so, ct, st)
    d = _fma(p_s, s, _fma(p_c - qj, c, p_0 - rj))
    return _contact_law(d) * (kj * s)


@_jit(inline=True)
def _rotate(c: float, s: float, cr: float, sr: float) -> tuple[float, float]:
    """Angle addition: (cos, sin) of a + b from (c, s) = (cos a, sin a) and (cr, sr) =
    (cos b, sin b)."""
    return _fma(c, cr, -(s * sr)), _fma(s, cr, c * sr)


# --------------------------------------------------------------------------------------------
# Fault geometry of one roller, repeating millvib.bearing.faults operation for operation.
# --------------------------------------------------------------------------------------------
@_jit(inline=True)
def _candidate_range(centre: float, half: float, theta: float, z: int) -> tuple[int, int]:
    """Roller indices j0..j1 (not yet wrapped into 0..Z-1) whose angle offset_j + theta
    (mod 2*pi) may lie within ``half`` of ``centre`` [rad], with a margin; at most Z of them.
    Approximate arithmetic is enough: the exact test follows."""
    per_rad = z * _INV_TWO_PI
    th = theta - _TWO_PI * math.floor(theta * _INV_TWO_PI)
    j0 = math.ceil((centre - half - th) * per_rad - _MARGIN)
    j1 = math.floor((centre + half - th) * per_rad + _MARGIN)
    if j1 - j0 + 1 > z:
        j1 = j0 + z - 1
    return j0, j1


@_jit(inline=True)
def _wrap_index(j: int, z: int) -> int:
    """j mod Z, without an integer division for -Z <= j < 2Z (all the pit searches need)."""
    if 0 <= j < z:
        return j
    if -z <= j < 0:
        return j + z
    if z <= j < 2 * z:
        return j - z
    return j % z


@_jit(inline=True)
def _outer_release(theta: float, centre: float, half: float, roller_diameter: float,
                   r0: float) -> float:
    """Release gamma [mm] of a roller at theta = mod(phi_j, 2*pi) [rad] over the outer pit
    centred at ``centre`` with half width ``half`` [rad], eqs. (15)-(17), or -1.0 when the
    roller is off the pit. Entry and exit halves p1, p2 of eqs. (16), (17) are both
    half - |theta - centre|."""
    p = half - abs(theta - centre)
    if not p > 0.0:
        return -1.0
    r = 0.5 * roller_diameter
    c = 0.5 * r0 * math.sin(p)  # half chord
    return r - math.sqrt(r * r - c * c)


@_jit(inline=True)
def _inner_length(theta: float, phi_de: float, half: float, axial: float, circ: float,
                  d0: float, length: float) -> float:
    """Effective contact length L_ej [mm] of a roller at theta = mod(phi_j, 2*pi) [rad] with
    the inner pit centre at phi_de (in the load zone), eqs. (2), (3), (6), (8); -1.0 when the
    roller is off the pit."""
    d = (theta - phi_de) % _TWO_PI  # wrapped distance, eqs. (2), (3)
    d = min(d, _TWO_PI - d)
    if not d < half:
        return -1.0
    ratio = d * d0 / (2.0 * circ)
    y = 2.0 * axial * math.sqrt(max(1.0 - ratio**2, 0.0))  # eq. (8)
    return max(length - y, 0.0)  # eq. (6)


# --------------------------------------------------------------------------------------------
# The kernel: RK4 time loop (eq. 25) around the bearing force (eqs. 4-22).
# --------------------------------------------------------------------------------------------
@_jit()
def _kernel(p: Array, tab_c: Array, tab_a: Array, tab_b: Array, dt: float, n_steps: int,
            mode: int, states: Array, force: Array, first: int, x2w: Array, a2w: Array,
            last: Array, t_query: Array, u_query: Array) -> int:
    """Explicit Runge-Kutta (tableau tab_c, tab_a, tab_b) from rest over ``n_steps`` steps of
    ``dt`` [s]; samples at t_k = k*dt; F_b at a sample is that of the step's first stage
    (for the last sample evaluated once more).

    mode _FULL: every state to ``states`` (n_steps + 1, 6) [m, m/s], F_b [N] to ``force``.
    mode _WINDOW: x2 [m] and a2 [m/s^2] (eq. 25) of samples first .. first + x2w.size - 1 to
    ``x2w``, ``a2w``. mode _FORCES: no integration; F_b(u_query[i], t_query[i]) to
    ``force``. ``last`` receives the final state. Returns -1, or the index of the first
    sample that is not finite.
    """
    # ---- constants
    m1, m2, m3 = p[P_M1], p[P_M2], p[P_M3]
    k0, k1, k2, k3 = p[P_K0], p[P_K1], p[P_K2], p[P_K3]
    c1, c2, c3 = p[P_C1], p[P_C2], p[P_C3]
    ca, sa = p[P_COS_A], p[P_SIN_A]
    oc, os_ = p[P_OMEGA_C], p[P_OMEGA_S]
    consistent = p[P_CONSISTENT] != 0.0
    has_outer, has_inner = p[P_OUTER] != 0.0, p[P_INNER] != 0.0
    out_half, in_half = p[P_OUT_HALF], p[P_IN_HALF]
    out_centre, zone_lo, zone_hi = p[P_OUT_CENTRE], p[P_ZONE_LO], p[P_ZONE_HI]
    k_healthy = p[P_K_HEALTHY]
    rows_ca = p[P_ROWS] * ca  # eq. (21): N_rows * cos(alpha) * sum
    p_0 = p[P_Z0] * sa  # z0*sin(alpha), eq. (20)
    y0_ca = p[P_Y0] * ca
    # ---- workspace (the only allocations)
    z = int(p[P_Z])
    zp = (z + LANES - 1) // LANES * LANES
    quarter = zp // 4
    offsets = np.empty(z)  # phi_j(0) = 2*pi*(j-1)/Z, eq. (22), as kinematics.roller_angles
    so = np.zeros(zp)  # sin, cos of the offsets; zero for the padding rollers
    co = np.zeros(zp)
    kj = np.zeros(zp)  # K_j, eq. (12); zero for the padding rollers
    for j in range(z):
        offsets[j] = 2.0 * np.pi * float(j) / float(z)
        so[j] = math.sin(offsets[j])
        co[j] = math.cos(offsets[j])
        kj[j] = k_healthy
    qj = np.zeros(zp)  # release term multiplying cos(phi_j) in delta_j [mm]
    rj = np.zeros(zp)  # constant release term of delta_j [mm]
    terms = np.zeros(zp)  # per-roller terms of eq. (21)
    part = np.zeros(LANES)  # partial sums of the terms
    touched = np.zeros(2 * z, dtype=np.int64)  # rollers whose K_j, q_j, r_j are changed
    n_touched = 0
    t_marked = math.nan  # time the pit marks belong to (none yet)
    n_stages = tab_b.size
    rot_c = np.empty(n_stages)  # cos, sin of the stage increments omega_c*c_i*dt
    rot_s = np.empty(n_stages)
    for i in range(n_stages):
        rot_c[i] = math.cos(oc * (tab_c[i] * dt))
        rot_s[i] = math.sin(oc * (tab_c[i] * dt))
    kx = np.zeros((n_stages, 6))  # stage derivatives
    y = np.zeros(6)  # state x1, x2, x3, v1, v2, v3: from rest
    yi = np.zeros(6)  # stage state
    n_win = x2w.size
    if mode == _FORCES:
        n_outer, n_inner = t_query.size, 1
    else:
        n_outer, n_inner = n_steps + 1, n_stages
    status = -1
    done = False
    ct0 = st0 = 0.0
    for k in range(n_outer):
        t = k * dt
        if mode != _FORCES:
            theta0 = oc * t
            ct0, st0 = math.cos(theta0), math.sin(theta0)
            if mode == _WINDOW and k == n_steps and not first <= k < first + n_win:
                break  # the last sample is not needed
        for i in range(n_inner):
            # ---- stage time, state and cage angle
            if mode == _FORCES:
                ti = t_query[k]
                u_m = u_query[k]
                ct, st = math.cos(oc * ti), math.sin(oc * ti)
            else:
                ti = t + tab_c[i] * dt
                for m in range(6):
                    acc = 0.0
                    for j in range(i):
                        acc += tab_a[i, j] * kx[j, m]
                    yi[m] = y[m] + dt * acc
                u_m = yi[1] - yi[2]
                ct, st = _rotate(ct0, st0, rot_c[i], rot_s[i])
            # ---- rollers over a pit at ti: K_j (eqs. 4, 6-8, 12), q_j and r_j (13-19)
            if ti != t_marked:
                for n in range(n_touched):
                    jj = touched[n]
                    kj[jj] = k_healthy
                    qj[jj] = 0.0
                    rj[jj] = 0.0
                n_touched = 0
                theta = oc * ti  # omega_c*t of eq. (22), rounded as in the reference
                if has_outer:
                    j0, j1 = _candidate_range(out_centre, out_half, theta, z)
                    for j in range(j0, j1 + 1):
                        jj = _wrap_index(j, z)
                        gamma = _outer_release((offsets[jj] + theta) % _TWO_PI, out_centre,
                                               out_half, p[P_DB], p[P_OUT_R0])
                        if gamma >= 0.0:
                            tau_x = gamma * ca  # eq. (18)
                            tau_z = gamma * sa  # eq. (19)
                            if consistent:  # release along the contact normal
                                qj[jj] = 0.0
                                rj[jj] = tau_x * ca + tau_z * sa
                            else:  # (u - tau_x)*cos(phi)*cos(a) + (z0 - tau_z)*sin(a)
                                qj[jj] = tau_x * ca
                                rj[jj] = tau_z * sa
                            touched[n_touched] = jj
                            n_touched += 1
                if has_inner:
                    phase = p[P_IN_START] + os_ * ti
                    approx = phase - _TWO_PI * math.floor(phase * _INV_TWO_PI)
                    if zone_lo - _ZONE_MARGIN < approx < zone_hi + _ZONE_MARGIN:
                        phi_de = phase % _TWO_PI  # eq. (4)
                        if zone_lo < phi_de < zone_hi:  # load zone, eq. (6)
                            j0, j1 = _candidate_range(phi_de, in_half, theta, z)
                            for j in range(j0, j1 + 1):
                                jj = _wrap_index(j, z)
                                length = _inner_length(
                                    (offsets[jj] + theta) % _TWO_PI, phi_de, in_half,
                                    p[P_A_IN], p[P_B_IN], p[P_D0], p[P_LE])
                                if length >= 0.0:
                                    kj[jj] = p[P_COEF] * length**_EIGHT_NINTHS / _STIFF_DIVISOR
                                    touched[n_touched] = jj
                                    n_touched += 1
                t_marked = ti
            # ---- contact deformation, eq. (20), and bearing force, eq. (21)
            u = u_m * p[P_M_TO_MM]
            if consistent:  # delta = (y0*cos - u*sin)*cos(a) + z0*sin(a) - gamma
                p_s, p_c = -u * ca, y0_ca
            else:  # delta = y0*sin*cos(a) + (u - tau_x)*cos*cos(a) + (z0 - tau_z)*sin(a)
                p_s, p_c = y0_ca, u * ca
            for j in range(quarter):  # vectorised loop over rollers, four chains
                j1, j2, j3 = j + quarter, j + 2 * quarter, j + 3 * quarter
                terms[j] = _roller_term(so[j], co[j], kj[j], qj[j], rj[j], ct, st, p_s, p_c,
                                        p_0)
                terms[j1] = _roller_term(so[j1], co[j1], kj[j1], qj[j1], rj[j1], ct, st,
                                         p_s, p_c, p_0)
                terms[j2] = _roller_term(so[j2], co[j2], kj[j2], qj[j2], rj[j2], ct, st,
                                         p_s, p_c, p_0)
                terms[j3] = _roller_term(so[j3], co[j3], kj[j3], qj[j3], rj[j3], ct, st,
                                         p_s, p_c, p_0)
            for lane in range(LANES):  # LANES partial sums, roller j into j mod LANES
                part[lane] = terms[lane]
            for base in range(LANES, zp, LANES):
                for lane in range(LANES):
                    part[lane] += terms[base + lane]
            fb = rows_ca * (  # the LANES = 16 partial sums pairwise
                (((part[0] + part[1]) + (part[2] + part[3]))
                 + ((part[4] + part[5]) + (part[6] + part[7])))
                + (((part[8] + part[9]) + (part[10] + part[11]))
                   + ((part[12] + part[13]) + (part[14] + part[15]))))
            if mode == _FORCES:
                force[k] = fb
                continue
            # ---- samples
            if i == 0:
                if mode == _FULL:
                    for m in range(6):
                        states[k, m] = y[m]
                    force[k] = fb
                elif first <= k < first + n_win:
                    x2w[k - first] = y[1]
                    a2w[k - first] = (fb - c2 * (y[4] - y[3]) - k2 * (y[1] - y[0])
                                      - k0 * y[1]) / m2
                if k == n_steps:
                    done = True
                    break
            # ---- equations of motion, eq. (25)
            kx[i, 0], kx[i, 1], kx[i, 2] = yi[3], yi[4], yi[5]
            kx[i, 3] = -(c1 * yi[3] + c2 * (yi[3] - yi[4]) + k1 * yi[0]
                         + k2 * (yi[0] - yi[1])) / m1
            kx[i, 4] = (fb - c2 * (yi[4] - yi[3]) - k2 * (yi[1] - yi[0]) - k0 * yi[1]) / m2
            kx[i, 5] = -(c3 * yi[5] + k3 * yi[2] + fb) / m3
        if done or mode == _FORCES:
            continue
        # ---- y + dt*sum_i b_i*k_i
        finite = True
        for m in range(6):
            acc = 0.0
            for i in range(n_stages):
                acc += tab_b[i] * kx[i, m]
            y[m] = y[m] + dt * acc
            finite = finite and math.isfinite(y[m])
        if not finite:
            status = k + 1
            break
    for m in range(6):
        last[m] = y[m]
    return status


# --------------------------------------------------------------------------------------------
# Python entry points.
# --------------------------------------------------------------------------------------------
_TABLEAU = _tableau_arrays(RK4)
_NO_STATES = np.empty((0, 6))
_NONE = np.empty(0)


def _diverged(status: int, dt: float, last: Array) -> IntegrationError:
    return IntegrationError(
        f"integration diverged at t = {status * dt:.6g} s (state {last.tolist()}); "
        "try a smaller dt_s"
    )


def integrate_one(c: ModelConstants, plan: RunPlan) -> tuple[Array, Array]:
    """Fast twin of :func:`millvib.simulate.integrate_reference`: the states (n_steps + 1, 6)
    [m, m/s] at t_k = k*dt from rest, and F_b [N] (eq. 21) at each sample."""
    states = np.empty((plan.n_steps + 1, 6))
    force = np.empty(plan.n_steps + 1)
    last = np.empty(6)
    status = _kernel(pack(c), *_TABLEAU, plan.dt_s, plan.n_steps, _FULL, states, force, 0,
                     _NONE, _NONE, last, _NONE, _NONE)
    if status >= 0:
        raise _diverged(status, plan.dt_s, last)
    return states, force


def bearing_force(c: ModelConstants, t: Array, u_m: Array) -> Array:
    """F_b(u, t) of eq. (21) [N] at times ``t`` [s] and relative displacements u = x2 - x3
    ``u_m`` [m] (1-d, same length), with the kernel's arithmetic: the compiled twin of
    :func:`millvib.mill.model.bearing_force_at`."""
    t_arr = np.ascontiguousarray(t, dtype=np.float64).ravel()
    u_arr = np.ascontiguousarray(u_m, dtype=np.float64).ravel()
    if t_arr.shape != u_arr.shape:
        raise MillvibError(f"bearing_force: {t_arr.size} times but {u_arr.size} displacements")
    out = np.empty(t_arr.size)
    _kernel(pack(c), *_TABLEAU, 1.0, 0, _FORCES, _NO_STATES, out, 0, _NONE, _NONE,
            np.empty(6), t_arr, u_arr)
    return out


@_jit()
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
) -> list[_T]:
    """Integrate every run (constants[i] on plans[i]) from rest and hand its steady window
    (samples n_settle .. n_settle + n_window - 1) of x2 [m] and of the work-roll acceleration
    a2 [m/s^2] (eq. 25 with F_b at the sample) to ``reduce(i, x2, a2)``, in the worker thread
    that ran it; return the reductions in input order.

    The runs go to ``threads`` worker threads (default :func:`default_threads`), longest
    first; the kernel releases the GIL, and so do numpy and scipy.fft on large arrays, so a
    reduction overlaps the other runs. Only the windows of the runs in progress are held.
    Results do not depend on the thread count. A run that diverges raises
    :class:`~millvib.errors.IntegrationError` (runs not yet started are cancelled).
    """
    if len(constants) != len(plans):
        raise MillvibError(
            f"batch: {len(constants)} constants but {len(plans)} plans; they must pair up"
        )
    if not plans:
        return []
    packed = [pack(c) for c in constants]

    def one(i: int) -> _T:
        plan = plans[i]
        x2w, a2w, last = np.empty(plan.n_window), np.empty(plan.n_window), np.empty(6)
        status = _kernel(packed[i], *_TABLEAU, plan.dt_s, plan.n_steps, _WINDOW, _NO_STATES,
                         _NONE, plan.n_settle, x2w, a2w, last, _NONE, _NONE)
        if status >= 0:
            raise _diverged(status, plan.dt_s, last)
        return reduce(i, x2w, a2w)

    workers = min(default_threads() if threads is None else max(1, threads), len(plans))
    order = sorted(range(len(plans)), key=lambda i: -plans[i].n_steps * constants[i].rollers)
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
