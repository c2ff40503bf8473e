"""Mass, damping and stiffness matrices of the linear mill structure and its modal analysis.

Degrees of freedom (x1, x2, x3): back-up roll, work roll, bearing chock [m]; eq. (25) without
the bearing force. A linear bearing spring between work roll and chock may be added.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from millvib.parameters import MillStructure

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
    undamped shapes scaled so the largest entry of each is +1; decay_times_s = 1/(zeta*omega).
    """

    natural_frequencies_hz: Array
    damped_frequencies_hz: Array
    damping_ratios: Array
    mode_shapes: Array
    decay_times_s: Array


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
        decay_times_s=1.0 / (zeta * omega),
    )
