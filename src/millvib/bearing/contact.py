"""Contact stiffness (eqs. 9-12), contact deformation (eq. 20) and bearing force (eqs. 21, 24).

Deformations in mm, stiffness constants in N/mm^(10/9), forces in N.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: Load-deflection exponent of a line contact (eq. 21).
CONTACT_EXPONENT = 10.0 / 9.0
#: Constant of the line-contact stiffness law eq. (9). [N/mm^(10/9) per mm^(8/9)]
PALMGREN_COEFFICIENT = 8.06e4


def line_contact_stiffness(
    length_mm: ArrayLike, coefficient: float = PALMGREN_COEFFICIENT
) -> Array:
    """Stiffness of one roller-raceway line contact K_l = 8.06e4 * l^(8/9), eq. (9).
    [N/mm^(10/9)]"""
    return coefficient * np.asarray(length_mm, dtype=float) ** (8.0 / 9.0)


def series_stiffness(k_outer: ArrayLike, k_inner: ArrayLike) -> Array:
    """Roller stiffness of the outer and inner contacts in series,
    K = [1 / ((1/K_o)^(9/10) + (1/K_i)^(9/10))]^(10/9), eq. (11). [N/mm^(10/9)]"""
    ko = np.asarray(k_outer, dtype=float)
    ki = np.asarray(k_inner, dtype=float)
    return (1.0 / (ko ** (-0.9) + ki ** (-0.9))) ** (10.0 / 9.0)


def roller_stiffness(length_mm: ArrayLike, coefficient: float = PALMGREN_COEFFICIENT) -> Array:
    """Stiffness of roller j with equal inner and outer contacts (eq. 10),
    K_j = 8.06e4 * L_ej^(8/9) / 2^(10/9), eq. (12) (the printed exponent 9/10 is a typo:
    eq. (11) with K_o = K_i gives 10/9). [N/mm^(10/9)]"""
    return line_contact_stiffness(length_mm, coefficient) / 2.0 ** (10.0 / 9.0)


def contact_deformation(
    phi: ArrayLike,
    u_mm: ArrayLike,
    tau_x: ArrayLike,
    tau_z: ArrayLike,
    y0_mm: float,
    z0_mm: float,
    alpha_rad: float,
    formulation: str = "paper",
) -> Array:
    """Contact deformation delta_j of each roller, eq. (20). [mm]

    ``paper``: delta = y0*sin(phi)*cos(a) + (u - tau_x)*cos(phi)*cos(a) + (z0 - tau_z)*sin(a),
    as printed. ``consistent``: the vertical displacement u = x2 - x3 projects on roller j with
    sin(phi) (positive u, the roll moving down in the chock, loads the bottom rollers), the
    horizontal preload y0 with cos(phi), and the release gamma = tau_x*cos(a) + tau_z*sin(a)
    acts along the contact normal:
    delta = (y0*cos(phi) - u*sin(phi))*cos(a) + z0*sin(a) - gamma.
    ``u_mm`` broadcasts against ``phi`` (shape (..., 1) against (..., Z)).
    """
    p = np.asarray(phi, dtype=float)
    u = np.asarray(u_mm, dtype=float)
    ca, sa = np.cos(alpha_rad), np.sin(alpha_rad)
    tx = np.asarray(tau_x, dtype=float)
    tz = np.asarray(tau_z, dtype=float)
    if formulation == "paper":
        return y0_mm * np.sin(p) * ca + (u - tx) * np.cos(p) * ca + (z0_mm - tz) * sa
    if formulation == "consistent":
        gamma = tx * ca + tz * sa
        return (y0_mm * np.cos(p) - u * np.sin(p)) * ca + z0_mm * sa - gamma
    raise ValueError(f"formulation = {formulation!r}: allowed 'paper' or 'consistent'")


def bearing_force(
    stiffness: ArrayLike, delta: ArrayLike, phi: ArrayLike, alpha_rad: float, rows: int
) -> Array:
    """Vertical bearing force F_b = N_rows * sum_j K_j * max(delta_j, 0)^(10/9) * cos(a) *
    sin(phi_j), eqs. (21), (24); the sum runs over the last axis. [N]"""
    d = np.maximum(np.asarray(delta, dtype=float), 0.0)
    per_roller = np.asarray(stiffness) * d**CONTACT_EXPONENT * np.sin(np.asarray(phi))
    return rows * np.cos(alpha_rad) * per_roller.sum(axis=-1)
