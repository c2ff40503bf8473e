"""Fig. 2: the outer-pit deformation release over one passage."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from millvib.bearing import faults, kinematics
from millvib.parameters import BearingGeometry

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ReleaseCurve:
    """gamma(t) of one roller over the outer pit and the sine of the same peak and span."""

    time_s: Array
    release_mm: Array
    sine_mm: Array
    peak_mm: float  #: eq. (14)
    width_mm: float
    speed_rpm: float

    @property
    def rms_difference(self) -> float:
        """RMS of (release - sine) over the passage, relative to the peak."""
        return float(np.sqrt(np.mean((self.release_mm - self.sine_mm) ** 2)) / self.peak_mm)

    @property
    def area_ratio(self) -> float:
        """Area under the release over area under the sine."""
        return float(np.sum(self.release_mm) / np.sum(self.sine_mm))


def release_curve(bearing: BearingGeometry, width_mm: float = 2.0, speed_rpm: float = 3.0,
                  samples: int = 801) -> ReleaseCurve:
    """Release of eqs. (15)-(17) for a roller crossing an outer pit of ``width_mm`` at
    ``speed_rpm`` (the paper's Fig. 2 uses b = 2 mm, n = 3 r/min)."""
    r0 = bearing.outer_race_radius_mm
    span = faults.outer_fault_angular_width(width_mm, r0)
    start = faults.OUTER_FAULT_CENTRE - 0.5 * span
    theta = start + np.linspace(0.0, span, samples)
    omega_c = kinematics.cage_angular_speed(bearing, speed_rpm)
    gamma = faults.outer_release(theta, width_mm, r0, bearing.roller_diameter_mm)
    peak = faults.max_outer_release(width_mm, bearing.roller_diameter_mm)
    sine = peak * np.sin(np.pi * (theta - start) / span)
    return ReleaseCurve(time_s=(theta - start) / omega_c, release_mm=gamma, sine_mm=sine,
                        peak_mm=peak, width_mm=width_mm, speed_rpm=speed_rpm)
