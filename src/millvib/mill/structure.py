"""Mass, damping and stiffness matrices of the linear mill structure and its modal analysis.

Degrees of freedom (x1, x2, x3): back-up roll, work roll, bearing chock [m]; eq. (25) without
the bearing force. A linear bearing spring between work roll and chock may be added;
:func:`operating_point` finds the static equilibrium with the mean bearing force of eq. (21)
and the bearing spring there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from millvib.bearing import contact, kinematics
from millvib.mill import model
from millvib.parameters import MillStructure, Parameters

Array = NDArray[np.float64]


def mass_matrix(mill: MillStructure) -> Array:
    """M = diag(m1, m2, m3). [kg]"""
    return np.diag([mill.m1, mill.m2, mill.m3])


def stiffness_matrix(mill: MillStructure, bearing_stiffness: float = 0.0) -> Array:
    """Stiffness matrix of eq. (25) [N/m]; ``bearing_stiffness`` couples x2 and x3 [N/m]."""
    kb = bearing_stiffness
    return np.array(
        [
            [mill.k1 + mill.k2, -mill.k2, 0.0],
            [-mill.k2, mill.k2 + mill.k0 + kb, -kb],
            [0.0, -kb, mill.k3 + kb],
        ]
    )


def damping_matrix(mill: MillStructure) -> Array:
    """Damping matrix of eq. (25) (with c3 on the chock velocity). [N*s/m]"""
    return np.array(
        [
            [mill.c1 + mill.c2, -mill.c2, 0.0],
            [-mill.c2, mill.c2, 0.0],
            [0.0, 0.0, mill.c3],
        ]
    )


@dataclass(frozen=True)
class ModalResult:
    """Modes sorted by natural frequency.

    natural_frequencies_hz: undamped natural frequencies; damped_frequencies_hz and
    damping_ratios from the state-space eigenvalues; mode_shapes: columns, mass-normalised
    undamped shapes scaled so the largest entry of each is +1; decay_times_s = 1/(zeta*omega)
    (inf for an undamped mode); slowest_decay_s the longest decay time of all modes,
    overdamped ones included.
    """

    natural_frequencies_hz: Array
    damped_frequencies_hz: Array
    damping_ratios: Array
    mode_shapes: Array
    decay_times_s: Array
    slowest_decay_s: float = float("inf")  #: 1/min(-Re lambda) over all modes [s]


def modal_analysis(mill: MillStructure, bearing_stiffness: float = 0.0) -> ModalResult:
    """Natural frequencies, damping ratios and mode shapes of the linear structure."""
    M = mass_matrix(mill)
    K = stiffness_matrix(mill, bearing_stiffness)
    C = damping_matrix(mill)
    lam, shapes = scipy.linalg.eigh(K, M)
    order = np.argsort(lam)
    lam, shapes = lam[order], shapes[:, order]
    idx = np.argmax(np.abs(shapes), axis=0)
    shapes = shapes / shapes[idx, np.arange(shapes.shape[1])]
    omega_n = np.sqrt(lam)

    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    eig = scipy.linalg.eigvals(A)
    rate = float(np.min(-eig.real))  # slowest decay rate of every (also overdamped) mode
    slowest = 1.0 / rate if rate > 0 else float("inf")
    eig = eig[eig.imag > 0]
    # Pair each damped eigenvalue with the nearest undamped mode.
    eig = eig[np.argsort(np.abs(eig))]
    omega = np.abs(eig)
    zeta = -eig.real / omega
    return ModalResult(
        natural_frequencies_hz=omega_n / (2 * np.pi),
        damped_frequencies_hz=eig.imag / (2 * np.pi),
        damping_ratios=zeta,
        mode_shapes=shapes,
        decay_times_s=np.divide(1.0, zeta * omega, out=np.full(zeta.shape, np.inf),
                                where=zeta * omega > 0),
        slowest_decay_s=slowest,
    )


#: Samples of one roller pass over which the bearing force is averaged.
PASS_SAMPLES = 64
#: Relative size of the static load below which the operating point is the rest position:
#: |mean F_b(u = 0)| below this fraction of the sum of the roller forces is round-off.
STATIC_LOAD_RELATIVE = 1e-9


@dataclass(frozen=True)
class OperatingPoint:
    """Static equilibrium of the mill under the mean bearing force and its linearisation.

    ``x_m``: static displacements (x1, x2, x3) [m]; ``u_m`` = x2 - x3 [m];
    ``force_n``: mean bearing force there [N]; ``bearing_stiffness``: -dF_b/du there [N/m]
    (clipped at 0); ``static_load``: whether the bearing carries a mean vertical load, which
    eq. (20) applies as a step at t = 0; ``modal``: the modes of the mill with that bearing
    spring.
    """

    x_m: Array
    u_m: float
    force_n: float
    bearing_stiffness: float
    static_load: bool
    modal: ModalResult
    load_scale_n: float  #: rows * sum_j K_j*delta_j^(10/9) at the preload, u = 0 [N]
    compliance_m_per_n: float  #: g = e^T K^-1 e, static compliance of x2 - x3 [m/N]


def _mean_force(u_m: float, c: model.ModelConstants, t: Array) -> float:
    return float(np.mean(model.bearing_force_at(t, u_m, c)))


def operating_point(params: Parameters) -> OperatingPoint:
    """The operating point of ``params``: the healthy bearing's force averaged over one roller
    pass, F(u), balances the structure, K x = (0, F, -F) with u = x2 - x3, solved for u by
    Brent's method on u = g*F(u), g = e^T K^-1 e, e = (0, 1, -1). Its stiffness -dF/du at u
    (central difference of 1e-9 m) is the bearing spring of the modes. Without a static load
    (the paper formulation without horizontal preload, whose roller forces cancel at u = 0)
    the point is the rest position and the spring is the small-signal one of
    :func:`millvib.mill.model.linear_bearing_stiffness`, as before."""
    from dataclasses import replace

    import scipy.optimize

    c = replace(model.prepare(params), inner_axial=0.0, inner_circ=0.0, outer_width=0.0)
    mill = params.mill
    K = stiffness_matrix(mill)
    e = np.array([0.0, 1.0, -1.0])
    g = float(e @ np.linalg.solve(K, e))
    if c.omega_c == 0.0:
        t = np.zeros(1)
    else:
        t = np.linspace(0.0, 2 * np.pi / c.rollers / c.omega_c, PASS_SAMPLES, endpoint=False)
    f0 = _mean_force(0.0, c, t)
    phi = kinematics.roller_angles(t, c.rollers, c.omega_c)
    delta0 = contact.contact_deformation(
        phi, np.zeros((t.size, 1)), 0.0, 0.0, c.y0, c.z0, c.alpha,
        "consistent" if c.consistent else "paper")
    k_roller = contact.roller_stiffness(c.roller_length, c.coefficient)
    scale = c.rows * float(np.mean(np.sum(
        k_roller * np.maximum(delta0, 0.0) ** contact.CONTACT_EXPONENT, axis=-1)))
    if abs(f0) <= STATIC_LOAD_RELATIVE * scale or f0 == 0.0:
        kb = max(model.linear_bearing_stiffness(model.prepare(params)), 0.0)
        return OperatingPoint(x_m=np.zeros(3), u_m=0.0, force_n=f0, bearing_stiffness=kb,
                              static_load=False, modal=modal_analysis(mill, kb),
                              load_scale_n=scale, compliance_m_per_n=g)

    def residual(u: float) -> float:
        return u - g * _mean_force(u, c, t)

    lo, hi = sorted((0.0, g * f0))
    width = abs(g * f0)
    for _ in range(60):  # widen the bracket until the residual changes sign
        if residual(lo) <= 0.0 <= residual(hi):
            break
        lo, hi, width = lo - width, hi + width, 2 * width
    u = float(scipy.optimize.brentq(residual, lo, hi, xtol=1e-18, rtol=1e-12))
    f = _mean_force(u, c, t)
    du = 1e-9
    kb = max(-(_mean_force(u + du, c, t) - _mean_force(u - du, c, t)) / (2 * du), 0.0)
    x = np.asarray(np.linalg.solve(K, e * f), dtype=np.float64)
    return OperatingPoint(x_m=x, u_m=u, force_n=f, bearing_stiffness=kb, static_load=True,
                          modal=modal_analysis(mill, kb), load_scale_n=scale,
                          compliance_m_per_n=g)
