"""The model constants as one float64 vector for the compiled engine (layout ``P_*``), the
speed schedule's table, and the numerical constants the compiled parts share."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import NDArray

from millvib.bearing import contact, faults
from millvib.mill.model import M_TO_MM, ModelConstants, SpeedSchedule

Array = NDArray[np.float64]

#: The derived numbers packed after the fields of ModelConstants, with their meaning.
DERIVED: dict[str, str] = {
    "cos_alpha": "cos(alpha) of the contact angle",
    "sin_alpha": "sin(alpha) of the contact angle",
    "k_healthy": "roller stiffness with L_ej = Le, eq. (12) [N/mm^(10/9)]",
    "out_half": "half angular width of the outer pit phi_do/2, eq. (13); 0 if none [rad]",
    "out_r0": "outer raceway radius r0 = D0/2 [mm]",
    "in_half": "half angular width of the inner pit phi_di/2, eq. (7); 0 if none [rad]",
    "outer": "1.0 if there is an outer pit",
    "inner": "1.0 if there is an inner pit",
    "out_centre": "centre of the outer pit, faults.OUTER_FAULT_CENTRE [rad]",
    "zone_lo": "start of the load zone of the inner pit, faults.LOAD_ZONE [rad]",
    "zone_hi": "end of the load zone of the inner pit, faults.LOAD_ZONE [rad]",
    "m_to_mm": "metres to millimetres for u = x2 - x3 in eq. (20), model.M_TO_MM",
}
#: The packed layout: every field of ModelConstants in declaration order (an int or bool
#: as a float: "consistent" is 1.0 for the "consistent" formulation of eq. (20)), then
#: :data:`DERIVED`. The slot of a name is its position here.
LAYOUT: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(ModelConstants)) + tuple(
    DERIVED)
SLOT: dict[str, int] = {name: i for i, name in enumerate(LAYOUT)}
N_PACKED = len(LAYOUT)

# The slots the compiled code reads, as module-level ints (compile-time constants to numba).
P_M1, P_M2, P_M3 = SLOT["m1"], SLOT["m2"], SLOT["m3"]  #: masses [kg]
P_K0, P_K1, P_K2, P_K3 = SLOT["k0"], SLOT["k1"], SLOT["k2"], SLOT["k3"]  #: [N/m]
P_C1, P_C2, P_C3 = SLOT["c1"], SLOT["c2"], SLOT["c3"]  #: dampings [N*s/m]
P_Z = SLOT["rollers"]  #: roller count Z (an integer stored as float)
P_ROWS = SLOT["rows"]  #: roller rows N_rows acting in parallel, eq. (21)
P_COS_A, P_SIN_A = SLOT["cos_alpha"], SLOT["sin_alpha"]
P_LE = SLOT["roller_length_mm"]  #: roller effective length Le [mm]
P_DB = SLOT["roller_diameter_mm"]  #: roller mean diameter Db [mm]
P_D0 = SLOT["outer_race_diameter_mm"]  #: outer raceway mean diameter D0 [mm]
P_A_IN, P_B_IN = SLOT["inner_axial_mm"], SLOT["inner_circumferential_mm"]  #: a, b_i [mm]
P_OMEGA_S, P_OMEGA_C = SLOT["omega_s_rad_s"], SLOT["omega_c_rad_s"]  #: eqs. (5), (23)
P_IN_START = SLOT["inner_start_rad"]  #: inner pit angle at t = 0 [rad]
P_Y0, P_Z0 = SLOT["y0_mm"], SLOT["z0_mm"]  #: initial contact deformations y0, z0 [mm]
P_CONSISTENT = SLOT["consistent"]  #: 1.0 for "consistent", 0.0 for "paper"
P_COEF = SLOT["coefficient"]  #: constant of the line-contact law, eq. (9)
P_K_HEALTHY = SLOT["k_healthy"]
P_OUT_HALF = SLOT["out_half"]
P_OUT_R0 = SLOT["out_r0"]
P_IN_HALF = SLOT["in_half"]
P_OUTER = SLOT["outer"]
P_INNER = SLOT["inner"]
P_OUT_CENTRE = SLOT["out_centre"]
P_ZONE_LO, P_ZONE_HI = SLOT["zone_lo"], SLOT["zone_hi"]
P_M_TO_MM = SLOT["m_to_mm"]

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
    """The model constants as the float64 vector of :data:`LAYOUT`.

    Derived numbers (cos/sin of alpha, the healthy roller stiffness of eq. 12, the pit half
    widths of eqs. 7 and 13) are computed here with the reference's own functions, so both
    backends start from identical values; the reference's module constants (pit centre,
    load zone, unit conversion) travel here too rather than being frozen into the compiled,
    disk-cached kernel.
    """
    p = np.zeros(N_PACKED)
    for i, f in enumerate(dataclasses.fields(c)):
        p[i] = float(getattr(c, f.name))
    p[P_COS_A], p[P_SIN_A] = np.cos(c.alpha_rad), np.sin(c.alpha_rad)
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


def schedule_table(c: ModelConstants, schedule: SpeedSchedule | None) -> Array:
    """The schedule's table for the kernel; without one, the constant speeds of ``c``."""
    if schedule is None:
        schedule = SpeedSchedule.constant(c.omega_s_rad_s, c.omega_c_rad_s)
    return schedule.table()
