"""Equations of motion of the mill with the faulty bearing, eq. (25).

:func:`prepare` turns :class:`~millvib.parameters.Parameters` into the plain numbers the model
needs (working units: bearing lengths in mm, everything else SI); :func:`bearing_force_at` and
:func:`rhs` are the readable numpy reference. The state vector is ``STATE_LABELS``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from millvib.bearing import contact, faults, kinematics
from millvib.parameters import Parameters

Array = NDArray[np.float64]

#: Order of the state vector: displacements [m] then velocities [m/s].
STATE_LABELS = ("x1", "x2", "x3", "v1", "v2", "v3")
#: Metres to millimetres: u = x2 - x3 enters eq. (20) in mm.
M_TO_MM = 1e3


@dataclass(frozen=True)
class ModelConstants:
    """Every number the equations of motion use, derived once from the parameters."""

    m1: float
    m2: float
    m3: float
    k0: float
    k1: float
    k2: float
    k3: float
    c1: float
    c2: float
    c3: float
    rollers: int
    rows: int
    alpha: float  #: contact angle [rad]
    coefficient: float  #: eq. (9) constant
    roller_length: float  #: Le [mm]
    roller_diameter: float  #: Db [mm]
    outer_race_diameter: float  #: D0 [mm]
    inner_axial: float  #: a [mm]
    inner_circ: float  #: b_i [mm]
    outer_width: float  #: b_o [mm]
    omega_s: float  #: roll angular speed [rad/s]
    omega_c: float  #: cage angular speed [rad/s]
    inner_start: float  #: inner pit angle at t = 0 [rad]
    y0: float  #: [mm]
    z0: float  #: [mm]
    consistent: bool  #: formulation == "consistent"

    def as_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


def prepare(params: Parameters) -> ModelConstants:
    """Derive the model constants of ``params``."""
    m, b, f, op = params.mill, params.bearing, params.fault, params.operation
    return ModelConstants(
        m1=m.m1, m2=m.m2, m3=m.m3, k0=m.k0, k1=m.k1, k2=m.k2, k3=m.k3,
        c1=m.c1, c2=m.c2, c3=m.c3,
        rollers=b.rollers, rows=b.rows, alpha=b.alpha_rad, coefficient=b.stiffness_coefficient,
        roller_length=b.roller_length_mm, roller_diameter=b.roller_diameter_mm,
        outer_race_diameter=b.outer_race_diameter_mm,
        inner_axial=f.inner_axial_mm if f.has_inner else 0.0,
        inner_circ=f.inner_circumferential_mm if f.has_inner else 0.0,
        outer_width=f.outer_width_mm,
        omega_s=kinematics.shaft_angular_speed(op.speed_rpm),
        omega_c=kinematics.cage_angular_speed(b, op.speed_rpm),
        inner_start=math.radians(op.inner_fault_start_deg),
        y0=op.preload_y0_mm, z0=op.preload_z0_mm,
        consistent=params.formulation == "consistent",
    )


def bearing_force_at(t: ArrayLike, u_m: ArrayLike, c: ModelConstants) -> Array:
    """Bearing force F_b(x2 - x3, t) of eq. (21) [N] at times ``t`` [s] and relative
    displacements ``u_m`` = x2 - x3 [m] (broadcast together)."""
    t_arr, u_arr = np.broadcast_arrays(np.asarray(t, dtype=float), np.asarray(u_m, dtype=float))
    phi = kinematics.roller_angles(t_arr, c.rollers, c.omega_c)  # (..., Z), eq. (22)
    phi_de = faults.inner_fault_angle(t_arr, c.omega_s, c.inner_start)[..., None]  # eq. (4)
    length = faults.effective_contact_length(  # eqs. (6), (8)
        phi, phi_de, c.roller_length, c.inner_axial, c.inner_circ, c.outer_race_diameter
    )
    stiffness = contact.roller_stiffness(length, c.coefficient)  # eq. (12)
    gamma = faults.outer_release(  # eqs. (15)-(17)
        phi, c.outer_width, 0.5 * c.outer_race_diameter, c.roller_diameter
    )
    tau_x, tau_z = faults.release_components(gamma, c.alpha)  # eqs. (18), (19)
    delta = contact.contact_deformation(  # eq. (20)
        phi, (u_arr * M_TO_MM)[..., None], tau_x, tau_z, c.y0, c.z0, c.alpha,
        "consistent" if c.consistent else "paper",
    )
    return contact.bearing_force(stiffness, delta, phi, c.alpha, c.rows)  # eqs. (21), (24)


def accelerations(
    x: Array, v: Array, force: ArrayLike, c: ModelConstants
) -> tuple[Array, Array, Array]:
    """Accelerations (x1'', x2'', x3'') of eq. (25) [m/s^2]; ``x`` and ``v`` have the three
    coordinates on their first axis, ``force`` is F_b [N]."""
    x1, x2, x3 = x[0], x[1], x[2]
    v1, v2, v3 = v[0], v[1], v[2]
    fb = np.asarray(force)
    a1 = -(c.c1 * v1 + c.c2 * (v1 - v2) + c.k1 * x1 + c.k2 * (x1 - x2)) / c.m1
    a2 = (fb - c.c2 * (v2 - v1) - c.k2 * (x2 - x1) - c.k0 * x2) / c.m2
    a3 = -(c.c3 * v3 + c.k3 * x3 + fb) / c.m3
    return a1, a2, a3


def rhs(t: float, y: Array, c: ModelConstants) -> Array:
    """Time derivative of the state ``y`` (``STATE_LABELS``) at time ``t``, eq. (25)."""
    x, v = y[:3], y[3:]
    fb = bearing_force_at(t, x[1] - x[2], c)
    a1, a2, a3 = accelerations(x, v, fb, c)
    return np.array([v[0], v[1], v[2], a1, a2, a3])


def linear_bearing_stiffness(c: ModelConstants, du_m: float = 1e-9, samples: int = 64) -> float:
    """Mean small-signal stiffness -dF_b/du of the healthy bearing about u = 0 [N/m],
    averaged over one roller pass (central difference). Nearly zero for the paper
    formulation, whose eq. (20) projects u with cos(phi_j) but eq. (21) the force with
    sin(phi_j)."""
    from dataclasses import replace

    healthy = replace(c, inner_axial=0.0, inner_circ=0.0, outer_width=0.0)
    if c.omega_c == 0.0:
        return 0.0
    t = np.linspace(0.0, 2 * np.pi / c.rollers / c.omega_c, samples, endpoint=False)
    f_plus = bearing_force_at(t, du_m, healthy)
    f_minus = bearing_force_at(t, -du_m, healthy)
    return float(-np.mean(f_plus - f_minus) / (2 * du_m))
