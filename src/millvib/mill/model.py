"""Equations of motion of the mill with the faulty bearing, eq. (25).

:func:`prepare` turns :class:`~millvib.parameters.Parameters` into the plain numbers the model
needs (working units: bearing lengths in mm, everything else SI); :func:`bearing_force_at` and
:func:`rhs` are the readable numpy reference. The state vector is ``STATE_LABELS``.

The roll and cage angles are omega_s*t and omega_c*t at constant speed; a
:class:`SpeedSchedule` (piecewise-linear roll speed) replaces them by the integrals of
omega_s(t) and omega_c(t) for run-ups. :func:`eom` is eq. (25) on scalars or arrays, the one
formula both engines evaluate.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from millvib.bearing import contact, faults, kinematics
from millvib.parameters import BearingGeometry, Parameters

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
    alpha_rad: float  #: contact angle [rad]
    coefficient: float  #: eq. (9) constant
    roller_length_mm: float  #: Le [mm]
    roller_diameter_mm: float  #: Db [mm]
    outer_race_diameter_mm: float  #: D0 [mm]
    inner_axial_mm: float  #: a [mm]
    inner_circumferential_mm: float  #: b_i [mm]
    outer_width_mm: float  #: b_o [mm]
    omega_s_rad_s: float  #: roll angular speed [rad/s]
    omega_c_rad_s: float  #: cage angular speed [rad/s]
    inner_start_rad: float  #: inner pit angle at t = 0 [rad]
    y0_mm: float  #: [mm]
    z0_mm: float  #: [mm]
    consistent: bool  #: formulation == "consistent"

    def as_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class SpeedSchedule:
    """Piecewise-linear roll speed for the angles of eqs. (4), (22), (23).

    Knots (t_i, omega_s_i, omega_c_i), t_0 = 0, strictly increasing; the speeds vary linearly
    between knots and stay at the last knot's after it. The roll angle is
    theta_s(t) = A_i + (omega_i*tau + (0.5*a_i*tau)*tau) with tau = t - t_i in the piece that
    holds t (a_i its acceleration, A_i the angle at t_i), the cage angle likewise; a single
    constant piece gives exactly omega*t, the constant-speed expression, to the last bit.
    Built by :meth:`from_rpm` (or :meth:`constant`); the compiled engine reads :meth:`table`.
    """

    times_s: Array  #: knot times [s]
    omega_s: Array  #: roll speed at the knots [rad/s], eq. (5)
    omega_c: Array  #: cage speed at the knots [rad/s], eq. (23)
    accel_s: Array = field(init=False)  #: roll angular acceleration of each piece [rad/s^2]
    accel_c: Array = field(init=False)  #: cage angular acceleration of each piece [rad/s^2]
    angle_s: Array = field(init=False)  #: roll angle at each knot [rad]
    angle_c: Array = field(init=False)  #: cage angle at each knot [rad]

    def __post_init__(self) -> None:
        t = np.asarray(self.times_s, dtype=float)
        ws = np.asarray(self.omega_s, dtype=float)
        wc = np.asarray(self.omega_c, dtype=float)
        if t.ndim != 1 or t.size < 1 or ws.shape != t.shape or wc.shape != t.shape:
            raise ValueError("SpeedSchedule: times_s, omega_s, omega_c must be 1-d, same length")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0.0) or not np.all(np.isfinite(t)):
            raise ValueError("SpeedSchedule: times_s must start at 0 and increase strictly")
        h = np.diff(t)
        acc_s = np.append(np.diff(ws) / h, 0.0)
        acc_c = np.append(np.diff(wc) / h, 0.0)
        ang_s, ang_c = np.zeros(t.size), np.zeros(t.size)
        for i in range(1, t.size):  # the angle at the end of each piece, by the piece formula
            ang_s[i] = ang_s[i - 1] + (ws[i - 1] * h[i - 1] + (0.5 * acc_s[i - 1] * h[i - 1])
                                       * h[i - 1])
            ang_c[i] = ang_c[i - 1] + (wc[i - 1] * h[i - 1] + (0.5 * acc_c[i - 1] * h[i - 1])
                                       * h[i - 1])
        for name, value in (("times_s", t), ("omega_s", ws), ("omega_c", wc), ("accel_s", acc_s),
                            ("accel_c", acc_c), ("angle_s", ang_s), ("angle_c", ang_c)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def constant(cls, omega_s: float, omega_c: float) -> SpeedSchedule:
        """One piece at constant speed: the angles are omega_s*t and omega_c*t exactly."""
        return cls(np.zeros(1), np.array([omega_s]), np.array([omega_c]))

    @classmethod
    def from_rpm(cls, bearing: BearingGeometry, times_s: ArrayLike, speed_rpm: ArrayLike
                 ) -> SpeedSchedule:
        """Schedule of roll speeds ``speed_rpm`` [r/min] at ``times_s`` [s]: omega_s and
        omega_c at each knot by eqs. (5), (23) exactly as at constant speed. Interior knots
        with the same speed on both sides are dropped, so a constant profile is one piece."""
        t = np.asarray(times_s, dtype=float)
        n = np.asarray(speed_rpm, dtype=float)
        keep = np.ones(t.size, dtype=bool)
        keep[1:-1] = ~((n[1:-1] == n[:-2]) & (n[1:-1] == n[2:]))
        if t.size > 1 and n[-1] == n[-2]:  # the last piece is constant: it extends anyway
            keep[-1] = False
        t, n = t[keep], n[keep]
        return cls(t, np.array([kinematics.shaft_angular_speed(float(v)) for v in n]),
                   np.array([kinematics.cage_angular_speed(bearing, float(v)) for v in n]))

    @property
    def is_constant(self) -> bool:
        """True for a single piece of constant speed."""
        return self.times_s.size == 1

    def piece(self, t: ArrayLike) -> NDArray[np.intp]:
        """Index of the piece that holds each time (the first for t < 0)."""
        i = np.searchsorted(self.times_s, np.asarray(t, dtype=float), side="right") - 1
        return np.clip(i, 0, self.times_s.size - 1)

    def angles(self, t: ArrayLike) -> tuple[Array, Array]:
        """Roll and cage angles theta_s(t), theta_c(t) [rad] (the integrals of omega_s and
        omega_c from 0), by the piece formula of the class docstring."""
        t_arr = np.asarray(t, dtype=float)
        i = self.piece(t_arr)
        tau = t_arr - self.times_s[i]
        roll = self.angle_s[i] + (self.omega_s[i] * tau + (0.5 * self.accel_s[i] * tau) * tau)
        cage = self.angle_c[i] + (self.omega_c[i] * tau + (0.5 * self.accel_c[i] * tau) * tau)
        return roll, cage

    def speeds(self, t: ArrayLike) -> tuple[Array, Array]:
        """Roll and cage angular speeds omega_s(t), omega_c(t) [rad/s]."""
        t_arr = np.asarray(t, dtype=float)
        i = self.piece(t_arr)
        tau = t_arr - self.times_s[i]
        return (self.omega_s[i] + self.accel_s[i] * tau,
                self.omega_c[i] + self.accel_c[i] * tau)

    def table(self) -> Array:
        """The pieces as rows (t_i, omega_s, accel_s, angle_s, omega_c, accel_c, angle_c),
        the layout the compiled engine reads. [s, rad/s, rad/s^2, rad, ...]"""
        return np.ascontiguousarray(np.column_stack([
            self.times_s, self.omega_s, self.accel_s, self.angle_s,
            self.omega_c, self.accel_c, self.angle_c]))


def prepare(params: Parameters) -> ModelConstants:
    """Derive the model constants of ``params``."""
    m, b, f, op = params.mill, params.bearing, params.fault, params.operation
    return ModelConstants(
        m1=m.m1, m2=m.m2, m3=m.m3, k0=m.k0, k1=m.k1, k2=m.k2, k3=m.k3,
        c1=m.c1, c2=m.c2, c3=m.c3,
        rollers=b.rollers, rows=b.rows, alpha_rad=b.alpha_rad, coefficient=b.stiffness_coefficient,
        roller_length_mm=b.roller_length_mm, roller_diameter_mm=b.roller_diameter_mm,
        outer_race_diameter_mm=b.outer_race_diameter_mm,
        inner_axial_mm=f.inner_axial_mm if f.has_inner else 0.0,
        inner_circumferential_mm=f.inner_circumferential_mm if f.has_inner else 0.0,
        outer_width_mm=f.outer_width_mm,
        omega_s_rad_s=kinematics.shaft_angular_speed(op.speed_rpm),
        omega_c_rad_s=kinematics.cage_angular_speed(b, op.speed_rpm),
        inner_start_rad=math.radians(op.inner_fault_start_deg),
        y0_mm=op.preload_y0_mm, z0_mm=op.preload_z0_mm,
        consistent=params.formulation == "consistent",
    )


def bearing_force_at(t: ArrayLike, u_m: ArrayLike, c: ModelConstants,
                     schedule: SpeedSchedule | None = None) -> Array:
    """Bearing force F_b(x2 - x3, t) of eq. (21) [N] at times ``t`` [s] and relative
    displacements ``u_m`` = x2 - x3 [m] (broadcast together). Without a ``schedule`` the roll
    turns at the constant c.omega_s_rad_s; with one, at the schedule's omega_s(t)."""
    t_arr, u_arr = np.broadcast_arrays(np.asarray(t, dtype=float), np.asarray(u_m, dtype=float))
    if schedule is None:
        phi = kinematics.roller_angles(t_arr, c.rollers, c.omega_c_rad_s)  # (..., Z), eq. (22)
        phi_de = faults.inner_fault_angle(t_arr, c.omega_s_rad_s,  # eq. (4)
                                          c.inner_start_rad)[..., None]
    else:  # eqs. (4), (22) with the integrated angles
        roll, cage = schedule.angles(t_arr)
        phi = kinematics.roller_angles(0.0, c.rollers, 0.0) + cage[..., None]
        phi_de = np.mod(c.inner_start_rad + roll, faults.TWO_PI)[..., None]
    length = faults.effective_contact_length(  # eqs. (6), (8)
        phi, phi_de, c.roller_length_mm, c.inner_axial_mm, c.inner_circumferential_mm,
        c.outer_race_diameter_mm,
    )
    stiffness = contact.roller_stiffness(length, c.coefficient)  # eq. (12)
    gamma = faults.outer_release(  # eqs. (15)-(17)
        phi, c.outer_width_mm, 0.5 * c.outer_race_diameter_mm, c.roller_diameter_mm
    )
    tau_x, tau_z = faults.release_components(gamma, c.alpha_rad)  # eqs. (18), (19)
    delta = contact.contact_deformation(  # eq. (20)
        phi, (u_arr * M_TO_MM)[..., None], tau_x, tau_z, c.y0_mm, c.z0_mm, c.alpha_rad,
        "consistent" if c.consistent else "paper",
    )
    return contact.bearing_force(stiffness, delta, phi, c.alpha_rad, c.rows)  # eqs. (21), (24)


def eom(x1: Any, x2: Any, x3: Any, v1: Any, v2: Any, v3: Any, fb: Any,
        m1: float, m2: float, m3: float, k0: float, k1: float, k2: float, k3: float,
        c1: float, c2: float, c3: float) -> tuple[Any, Any, Any]:
    """Accelerations (x1'', x2'', x3'') of eq. (25) [m/s^2] from displacements [m],
    velocities [m/s] and the bearing force F_b [N]; plain arithmetic on floats or arrays, so
    the compiled engine evaluates this very function (:mod:`millvib.integrate.kernels`)."""
    a1 = -(c1 * v1 + c2 * (v1 - v2) + k1 * x1 + k2 * (x1 - x2)) / m1
    a2 = (fb - c2 * (v2 - v1) - k2 * (x2 - x1) - k0 * x2) / m2
    a3 = -(c3 * v3 + k3 * x3 + fb) / m3
    return a1, a2, a3


def accelerations(
    x: Array, v: Array, force: ArrayLike, c: ModelConstants
) -> tuple[Array, Array, Array]:
    """Accelerations (x1'', x2'', x3'') of eq. (25) [m/s^2]; ``x`` and ``v`` have the three
    coordinates on their first axis, ``force`` is F_b [N]."""
    return eom(x[0], x[1], x[2], v[0], v[1], v[2], np.asarray(force),
               c.m1, c.m2, c.m3, c.k0, c.k1, c.k2, c.k3, c.c1, c.c2, c.c3)


def rhs(t: float, y: Array, c: ModelConstants, schedule: SpeedSchedule | None = None
        ) -> Array:
    """Time derivative of the state ``y`` (``STATE_LABELS``) at time ``t``, eq. (25), at
    constant speed or along ``schedule``."""
    x, v = y[:3], y[3:]
    fb = bearing_force_at(t, x[1] - x[2], c, schedule)
    a1, a2, a3 = accelerations(x, v, fb, c)
    return np.array([v[0], v[1], v[2], a1, a2, a3])


def linear_bearing_stiffness(c: ModelConstants, du_m: float = 1e-9, samples: int = 64) -> float:
    """Mean small-signal stiffness -dF_b/du of the healthy bearing about u = 0 [N/m],
    averaged over one roller pass (central difference). Nearly zero for the paper
    formulation, whose eq. (20) projects u with cos(phi_j) but eq. (21) the force with
    sin(phi_j)."""
    from dataclasses import replace

    healthy = replace(c, inner_axial_mm=0.0, inner_circumferential_mm=0.0, outer_width_mm=0.0)
    if c.omega_c_rad_s == 0.0:
        return 0.0
    t = np.linspace(0.0, 2 * np.pi / c.rollers / c.omega_c_rad_s, samples, endpoint=False)
    f_plus = bearing_force_at(t, du_m, healthy)
    f_minus = bearing_force_at(t, -du_m, healthy)
    return float(-np.mean(f_plus - f_minus) / (2 * du_m))
