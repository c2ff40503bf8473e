"""Bearing kinematics and characteristic frequencies, eqs. (5), (22), (23).

Angles are measured from 3 o'clock, counter-clockwise; 3*pi/2 is the bottom of the bearing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from millvib.parameters import BearingGeometry


def shaft_angular_speed(speed_rpm: float) -> float:
    """Roll (inner ring) angular speed omega_s = 2*pi*n/60, eq. (5). [rad/s]"""
    return 2.0 * math.pi * speed_rpm / 60.0


def cage_angular_speed(bearing: BearingGeometry, speed_rpm: float) -> float:
    """Cage angular speed omega_c = (pi*n/60)*(1 - Db*cos(alpha)/dm), eq. (23). [rad/s]"""
    ratio = bearing.roller_diameter_mm * math.cos(bearing.alpha_rad) / bearing.pitch_mm
    return math.pi * speed_rpm / 60.0 * (1.0 - ratio)


def roller_angles(t: ArrayLike, rollers: int, omega_c: float) -> NDArray[np.float64]:
    """Roller angular positions phi_j(t) = 2*pi*(j-1)/Z + omega_c*t, eq. (22). [rad]

    Returns an array of shape ``shape(t) + (Z,)`` (not wrapped into [0, 2*pi)).
    """
    t_arr = np.asarray(t, dtype=float)
    offsets = 2.0 * np.pi * np.arange(rollers) / rollers
    return offsets + omega_c * t_arr[..., None]


@dataclass(frozen=True)
class CharacteristicFrequencies:
    """Characteristic frequencies of the bearing at one speed. [Hz]"""

    speed_rpm: float
    f_axis: float  #: shaft rotation n/60
    ftf: float  #: cage (fundamental train) frequency omega_c/(2*pi)
    bpfo: float  #: outer-race fault (ball pass) frequency Z*FTF
    bpfi: float  #: inner-race fault frequency Z*(f_axis - FTF)
    bsf: float  #: roller spin frequency (dm/(2*Db))*f_axis*(1 - (Db*cos(alpha)/dm)^2)

    def as_dict(self) -> dict[str, float]:
        return {"f_axis": self.f_axis, "ftf": self.ftf, "bpfo": self.bpfo,
                "bpfi": self.bpfi, "bsf": self.bsf}


def characteristic_frequencies(
    bearing: BearingGeometry, speed_rpm: float
) -> CharacteristicFrequencies:
    """f_axis, FTF, BPFO, BPFI and BSF of ``bearing`` at roll speed ``speed_rpm``. [Hz]"""
    f_axis = speed_rpm / 60.0
    ftf = cage_angular_speed(bearing, speed_rpm) / (2.0 * math.pi)
    z = bearing.rollers
    ratio = bearing.roller_diameter_mm * math.cos(bearing.alpha_rad) / bearing.pitch_mm
    bsf = bearing.pitch_mm / (2.0 * bearing.roller_diameter_mm) * f_axis * (1.0 - ratio**2)
    return CharacteristicFrequencies(
        speed_rpm=speed_rpm, f_axis=f_axis, ftf=ftf, bpfo=z * ftf,
        bpfi=z * (f_axis - ftf), bsf=bsf,
    )


def line_slopes_hz_per_rpm(bearing: BearingGeometry) -> dict[str, float]:
    """The fault lines f_axis, BPFO and BPFI per unit roll speed [Hz per r/min]: each is
    proportional to the speed, so this is the line of a waterfall or speed-frequency map."""
    per_rpm = characteristic_frequencies(bearing, 1.0)
    return {"f_axis": per_rpm.f_axis, "BPFO": per_rpm.bpfo, "BPFI": per_rpm.bpfi}
