"""The model constants as one float64 vector for the compiled engine (layout ``P_*``), the
speed schedule's table, and the numerical constants the compiled parts share."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from millvib.bearing import contact, faults
from millvib.errors import MillvibError
from millvib.integrate.rk4 import ButcherTableau
from millvib.mill.model import M_TO_MM, ModelConstants, SpeedSchedule

Array = NDArray[np.float64]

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
#: partial sums (written out for 16 in loops.force_sum).
LANES = 16

TWO_PI = faults.TWO_PI
INV_TWO_PI = 1.0 / TWO_PI
STIFF_DIVISOR = 2.0 ** (10.0 / 9.0)  # eq. (12), as contact.roller_stiffness
EIGHT_NINTHS = 8.0 / 9.0
#: Margin of the pit candidate searches [roller spacings]; far above their rounding (1e-12).
MARGIN = 1e-6
#: Margin of the approximate load-zone pre-test [rad].
ZONE_MARGIN = 1e-9

#: Columns of a speed-schedule table (:meth:`millvib.mill.model.SpeedSchedule.table`).
S_T, S_WS, S_AS, S_ANG_S, S_WC, S_AC, S_ANG_C = 0, 1, 2, 3, 4, 5, 6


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
    p[P_COS_A], p[P_SIN_A] = np.cos(c.alpha_rad), np.sin(c.alpha_rad)
    p[P_LE], p[P_DB], p[P_D0] = c.roller_length_mm, c.roller_diameter_mm, c.outer_race_diameter_mm
    p[P_A_IN], p[P_B_IN] = c.inner_axial_mm, c.inner_circumferential_mm
    p[P_OMEGA_S], p[P_OMEGA_C] = c.omega_s_rad_s, c.omega_c_rad_s
    p[P_IN_START] = c.inner_start_rad
    p[P_Y0], p[P_Z0] = c.y0_mm, c.z0_mm
    p[P_CONSISTENT] = 1.0 if c.consistent else 0.0
    p[P_COEF] = c.coefficient
    p[P_K_HEALTHY] = contact.roller_stiffness(np.array([c.roller_length_mm]), c.coefficient)[0]
    r0 = 0.5 * c.outer_race_diameter_mm
    p[P_OUT_R0] = r0
    p[P_OUT_CENTRE] = faults.OUTER_FAULT_CENTRE
    p[P_ZONE_LO], p[P_ZONE_HI] = faults.LOAD_ZONE
    p[P_M_TO_MM] = M_TO_MM
    if c.outer_width_mm > 0.0:
        p[P_OUTER] = 1.0
        p[P_OUT_HALF] = 0.5 * faults.outer_fault_angular_width(c.outer_width_mm, r0)
    if c.inner_axial_mm > 0.0 and c.inner_circumferential_mm > 0.0:
        p[P_INNER] = 1.0
        p[P_IN_HALF] = 0.5 * faults.inner_fault_angular_width(c.inner_circumferential_mm,
                                                               c.outer_race_diameter_mm)
    return p


def tableau_arrays(tableau: ButcherTableau) -> tuple[Array, Array, Array]:
    """(c, A, b) of an explicit tableau as contiguous float64 arrays for the kernel."""
    a = np.ascontiguousarray(tableau.A, dtype=np.float64)
    if np.any(np.triu(a) != 0.0):
        raise MillvibError("kernels: the Butcher tableau must be explicit (A strictly lower)")
    return (np.ascontiguousarray(tableau.c, dtype=np.float64), a,
            np.ascontiguousarray(tableau.b, dtype=np.float64))




def schedule_table(c: ModelConstants, schedule: SpeedSchedule | None) -> Array:
    """The schedule's table for the kernel; without one, the constant speeds of ``c``."""
    if schedule is None:
        schedule = SpeedSchedule.constant(c.omega_s_rad_s, c.omega_c_rad_s)
    return schedule.table()
