"""Raceway faults: the inner elliptical pit (eqs. 2-8) and the outer rectangular pit
(eqs. 13-19). All functions broadcast over numpy arrays.

Lengths in mm, angles in rad measured from 3 o'clock.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * np.pi
#: Load zone of the inner pit for zero clearance, eq. (1) and the text after it. [rad]
LOAD_ZONE = (1.25 * np.pi, 1.75 * np.pi)
#: Centre of the outer pit: the bottom of the bearing. [rad]
OUTER_FAULT_CENTRE = 1.5 * np.pi

Array = NDArray[np.float64]


def inner_fault_angle(t: ArrayLike, omega_s: float, start_rad: float = 0.0) -> Array:
    """Angle of the inner pit centre phi_de = mod(start + omega_s*t, 2*pi), eq. (4). [rad]

    The printed eq. (4) omits t; the pit turns with the roll.
    """
    return np.mod(start_rad + omega_s * np.asarray(t, dtype=float), TWO_PI)


def in_load_zone(phi_de: ArrayLike) -> NDArray[np.bool_]:
    """True where the inner pit centre lies in the load zone 5*pi/4 < phi_de < 7*pi/4, eq. (6)."""
    phi = np.asarray(phi_de, dtype=float)
    return (phi > LOAD_ZONE[0]) & (phi < LOAD_ZONE[1])


def wrapped_distance(phi_a: ArrayLike, phi_b: ArrayLike) -> Array:
    """Angular distance between two angles, wrapped into [0, pi], eqs. (2)-(3). [rad]

    The printed eq. (2) is a plain absolute difference, which is wrong across 0/2*pi.
    """
    d = np.mod(np.asarray(phi_a, dtype=float) - np.asarray(phi_b, dtype=float), TWO_PI)
    return np.minimum(d, TWO_PI - d)


def inner_fault_angular_width(semi_axis_circ_mm: float, outer_race_diameter_mm: float) -> float:
    """Angular width of the inner pit phi_di = 4*b/D0, eq. (7). [rad]"""
    return 4.0 * semi_axis_circ_mm / outer_race_diameter_mm


def effective_contact_length(
    phi_roller: ArrayLike,
    phi_de: ArrayLike,
    roller_length_mm: float,
    semi_axis_axial_mm: float,
    semi_axis_circ_mm: float,
    outer_race_diameter_mm: float,
) -> Array:
    """Effective contact length L_ej of each roller with the inner raceway, eqs. (6), (8). [mm]

    While the pit centre is in the load zone and roller j is within phi_di/2 of it, the
    contact line loses y = 2a*sqrt(1 - d^2*D0^2/(4*b^2)) (the chord of the ellipse under the
    roller); L_ej = max(Le - y, 0). Otherwise L_ej = Le. ``phi_de`` broadcasts against
    ``phi_roller`` (typically shape (..., 1) against (..., Z)).
    """
    phi_r = np.asarray(phi_roller, dtype=float)
    length = np.full(np.broadcast_shapes(phi_r.shape, np.shape(phi_de)), roller_length_mm)
    if semi_axis_axial_mm <= 0.0 or semi_axis_circ_mm <= 0.0:
        return length
    half_width = 0.5 * inner_fault_angular_width(semi_axis_circ_mm, outer_race_diameter_mm)
    d = wrapped_distance(np.mod(phi_r, TWO_PI), phi_de)
    on_pit = in_load_zone(phi_de) & (d < half_width)
    ratio = d * outer_race_diameter_mm / (2.0 * semi_axis_circ_mm)
    y = 2.0 * semi_axis_axial_mm * np.sqrt(np.clip(1.0 - ratio**2, 0.0, None))
    return np.where(on_pit, np.maximum(roller_length_mm - y, 0.0), length)


def outer_fault_angular_width(width_mm: float, outer_race_radius_mm: float) -> float:
    """Angular width of the outer pit phi_do = 2*arcsin(b/r0), eq. (13). [rad]"""
    return 2.0 * float(np.arcsin(width_mm / outer_race_radius_mm))


def max_outer_release(width_mm: float, roller_diameter_mm: float) -> float:
    """Largest deformation release, at the pit centre, eq. (14). [mm]"""
    r = 0.5 * roller_diameter_mm
    return r - float(np.sqrt(r * r - (0.5 * width_mm) ** 2))


def outer_release(
    phi_roller: ArrayLike,
    width_mm: float,
    outer_race_radius_mm: float,
    roller_diameter_mm: float,
) -> Array:
    """Contact deformation release gamma_j of rollers over the outer pit, eqs. (15)-(17). [mm]

    With theta = mod(phi_j, 2*pi), the entry half p1 = theta - (3*pi/2 - phi_do/2) and the exit
    half p2 = phi_do/2 - (theta - 3*pi/2) each run over (0, phi_do/2); the release is
    gamma = Db/2 - sqrt((Db/2)^2 - c^2) with half chord c = r0*sin(p)/2. (The printed eq. (15)
    has Db where r0 belongs.) gamma = 0 off the pit.
    """
    theta = np.mod(np.asarray(phi_roller, dtype=float), TWO_PI)
    if width_mm <= 0.0:
        return np.zeros_like(theta)
    half = 0.5 * outer_fault_angular_width(width_mm, outer_race_radius_mm)
    # p1 (entry half, theta before the centre) and p2 (exit half) of eqs. (16), (17) are both
    # half - |theta - 3*pi/2|; computing them from the offset keeps the centre exact.
    p = half - np.abs(theta - OUTER_FAULT_CENTRE)
    on_pit = p > 0.0
    r = 0.5 * roller_diameter_mm
    c = 0.5 * outer_race_radius_mm * np.sin(np.where(on_pit, p, 0.0))
    gamma = r - np.sqrt(r * r - c * c)
    return np.where(on_pit, gamma, 0.0)


def release_components(gamma: ArrayLike, alpha_rad: float) -> tuple[Array, Array]:
    """Radial and axial parts of the release, tau_x = gamma*cos(alpha), tau_z =
    gamma*sin(alpha), eqs. (18), (19). [mm]"""
    g = np.asarray(gamma, dtype=float)
    return g * np.cos(alpha_rad), g * np.sin(alpha_rad)
