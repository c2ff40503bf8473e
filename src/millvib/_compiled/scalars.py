"""Scalar building blocks of the compiled engine, each the twin of a reference function
(named in its docstring and paired with it in ``tests/backends/test_kernel_parts.py``):
the contact law (eq. 21), angle addition and the piecewise angle (eqs. 4, 22, 23), the pit
geometry (eqs. 2-8, 13-19), the release terms of eq. (20) and the roller stiffness (eq. 12).

They are compiled inline into :mod:`millvib.integrate.loops`; every operation rounds as
written (no fast-math; fused multiply-adds only where :func:`_fma` is written out).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np
from llvmlite import ir
from numba.extending import intrinsic
from numpy.typing import NDArray

from millvib._compiled.packing import (
    DELTA_FLOOR_MM,
    EIGHT_NINTHS,
    INV_TWO_PI,
    MARGIN,
    STIFF_DIVISOR,
    TWO_PI,
)

Array = NDArray[np.float64]
_F = TypeVar("_F", bound=Callable[..., Any])


def jit(inline: bool = False) -> Callable[[_F], _F]:
    """numba.njit with the engine's options: on-disk cache, GIL released, no fast-math.
    ``inline`` inlines the function into its compiled callers (only used for functions of
    scalars: inlined array arguments would cost reference counting in the loop)."""
    return cast("Callable[[_F], _F]", numba.njit(cache=True, nogil=True,
                                                  inline="always" if inline else "never"))


_jit = jit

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


@_jit(inline=True)
def _fma(a: float, b: float, c: float) -> float:
    """a*b + c, rounded twice as written. (A hand-made llvm.fma intrinsic once fused it;
    ``benchmarks/bench_engine.py`` measures what fusing would buy: about 1 %, so the plain
    form stays and the compiler is free to fuse nothing.)"""
    return a * b + c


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
    """max(d, 0)^(10/9) of eq. (21) for a contact deformation d [mm]. [mm^(10/9)]
    Twin of ``np.maximum(delta, 0)**CONTACT_EXPONENT`` in
    :func:`millvib.bearing.contact.bearing_force` (NaN counts as unloaded here)."""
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
    delta_j = p_s*sin(phi_j) + (p_c - q_j)*cos(phi_j) + p_0 - r_j [mm], eq. (20). [N]
    Twin of one roller's term of :func:`millvib.bearing.contact.bearing_force` with the
    deformation of :func:`millvib.bearing.contact.contact_deformation`."""
    c, s = _rotate(co, so, ct, st)
    d = _fma(p_s, s, _fma(p_c - qj, c, p_0 - rj))
    return _contact_law(d) * (kj * s)


@_jit(inline=True)
def _rotate(c: float, s: float, cr: float, sr: float) -> tuple[float, float]:
    """Angle addition: (cos, sin) of a + b from (c, s) = (cos a, sin a) and (cr, sr) =
    (cos b, sin b). Twin of ``np.cos/np.sin`` of the sum in
    :func:`millvib.bearing.kinematics.roller_angles` (eq. 22)."""
    return _fma(c, cr, -(s * sr)), _fma(s, cr, c * sr)


# --------------------------------------------------------------------------------------------
# Fault geometry of one roller, repeating millvib.bearing.faults operation for operation.
# --------------------------------------------------------------------------------------------
@_jit(inline=True)
def _candidate_range(centre: float, half: float, theta: float, z: int) -> tuple[int, int]:
    """Roller indices j0..j1 (not yet wrapped into 0..Z-1) whose angle offset_j + theta
    (mod 2*pi) may lie within ``half`` of ``centre`` [rad], with a margin; at most Z of them.
    Approximate arithmetic is enough: the exact test follows."""
    per_rad = z * INV_TWO_PI
    th = theta - TWO_PI * math.floor(theta * INV_TWO_PI)
    j0 = math.ceil((centre - half - th) * per_rad - MARGIN)
    j1 = math.floor((centre + half - th) * per_rad + MARGIN)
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
    half - |theta - centre|. Twin of :func:`millvib.bearing.faults.outer_release`."""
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
    roller is off the pit. Twin of :func:`millvib.bearing.faults.effective_contact_length`
    (without the load-zone test, :func:`in_load_zone`)."""
    d = (theta - phi_de) % TWO_PI  # wrapped distance, eqs. (2), (3)
    d = min(d, TWO_PI - d)
    if not d < half:
        return -1.0
    ratio = d * d0 / (2.0 * circ)
    y = 2.0 * axial * math.sqrt(max(1.0 - ratio**2, 0.0))  # eq. (8)
    return max(length - y, 0.0)  # eq. (6)




# --------------------------------------------------------------------------------------------
# Twins added with the variable-speed angles and the split of the kernel.
# --------------------------------------------------------------------------------------------
@_jit(inline=True)
def piece_angle(t: float, t_i: float, omega: float, accel: float, angle_i: float) -> float:
    """Angle at ``t`` [s] in a piece of linear speed that starts at ``t_i`` with speed
    ``omega`` [rad/s], acceleration ``accel`` [rad/s^2] and angle ``angle_i`` [rad]:
    angle_i + (omega*tau + (0.5*accel*tau)*tau), tau = t - t_i. Twin of
    :meth:`millvib.mill.model.SpeedSchedule.angles` (the same operations, so the same
    float)."""
    tau = t - t_i
    return angle_i + (omega * tau + (0.5 * accel * tau) * tau)


#: Below this |angle| [rad], :func:`small_cos_sin` uses its polynomials (truncation below
#: 0.05^10/10! = 3e-20); above it, the library functions.
SMALL_ANGLE = 0.05


@_jit(inline=True)
def small_cos_sin(d: float) -> tuple[float, float]:
    """(cos d, sin d) of a small stage increment of the cage angle [rad]: Taylor polynomials
    to d^9 for |d| < SMALL_ANGLE, math.cos/sin beyond. Twin of ``np.cos``/``np.sin``."""
    if not abs(d) < SMALL_ANGLE:
        return math.cos(d), math.sin(d)
    d2 = d * d
    c = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0 - d2 * (1.0 / 40320.0))))
    s = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0
                                                               - d2 * (1.0 / 362880.0)))))
    return c, s


@_jit(inline=True)
def in_load_zone(phi_de: float, lo: float, hi: float) -> bool:
    """lo < phi_de < hi, the load zone of eq. (6). Twin of
    :func:`millvib.bearing.faults.in_load_zone`."""
    return lo < phi_de < hi


@_jit(inline=True)
def inner_stiffness(length: float, coefficient: float) -> float:
    """Roller stiffness K_j = coefficient * L_ej^(8/9) / 2^(10/9), eq. (12), for a contact
    length L_ej [mm]. Twin of :func:`millvib.bearing.contact.roller_stiffness`.
    [N/mm^(10/9)]"""
    return coefficient * length**EIGHT_NINTHS / STIFF_DIVISOR


@_jit(inline=True)
def release_terms(gamma: float, ca: float, sa: float, consistent: bool) -> tuple[float, float]:
    """(q_j, r_j) [mm] of an outer-pit release gamma [mm]: the parts of eq. (20) that
    multiply cos(phi_j) and that are constant, from tau_x = gamma*cos(a), tau_z =
    gamma*sin(a) (eqs. 18, 19). Twin of :func:`millvib.bearing.faults.release_components`
    inside :func:`millvib.bearing.contact.contact_deformation`."""
    tau_x = gamma * ca  # eq. (18)
    tau_z = gamma * sa  # eq. (19)
    if consistent:  # release along the contact normal
        return 0.0, tau_x * ca + tau_z * sa
    return tau_x * ca, tau_z * sa  # (u - tau_x)*cos(phi)*cos(a) + (z0 - tau_z)*sin(a)


@_jit(inline=True)
def deformation_coefficients(u_mm: float, y0_ca: float, ca: float, consistent: bool
                             ) -> tuple[float, float]:
    """(p_s, p_c) of delta_j = p_s*sin(phi_j) + (p_c - q_j)*cos(phi_j) + p_0 - r_j, eq. (20),
    for u = x2 - x3 [mm] and y0*cos(a) [mm]. Twin of
    :func:`millvib.bearing.contact.contact_deformation`."""
    if consistent:  # delta = (y0*cos - u*sin)*cos(a) + z0*sin(a) - gamma
        return -u_mm * ca, y0_ca
    return y0_ca, u_mm * ca  # y0*sin*cos(a) + (u - tau_x)*cos*cos(a) + (z0 - tau_z)*sin(a)


@_jit()
def contact_deformation(s: Array, c: Array, u_mm: float, gamma: Array, y0: float, z0: float,
                        ca: float, sa: float, consistent: bool) -> Array:
    """delta_j [mm] of eq. (20) from sin/cos(phi_j) as the engine forms it (for tests)."""
    p_s, p_c = deformation_coefficients(u_mm, y0 * ca, ca, consistent)
    out = np.empty(s.size)
    for j in range(s.size):
        q, r = release_terms(gamma[j], ca, sa, consistent)
        out[j] = _fma(p_s, s[j], _fma(p_c - q, c[j], z0 * sa - r))
    return out
