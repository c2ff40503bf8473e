"""What a reproduction is run with and what it makes: the profile (how finely), the speed
range, frequency limit and settling of its sweeps (which the calibration's runs share), and
the :class:`Reproduction` (runs, sweeps, figures, timings, claims).

This module sits below both :mod:`millvib.reproduce.claims`, which reads a reproduction, and
:mod:`millvib.reproduce.pipeline`, which fills one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from millvib.analysis.resonance import SPEED_RANGE_RPM
from millvib.parameters import Parameters, SolverSettings
from millvib.reproduce.report import Claim
from millvib.simulate import SimulationResult, settling_time

#: The paper's speed range [r/min]: the waterfalls' and the calibration's runs lie in it.
SPEED_RANGE = SPEED_RANGE_RPM
#: Highest frequency the reproduction's sweeps (and the calibration's runs) keep [Hz].
WATERFALL_MAX_HZ = 1000.0


@dataclass(frozen=True)
class Profile:
    """How finely to reproduce: the speed grid of the waterfalls, the steady window and
    settling time of the sweeps, and the design grid."""

    name: str
    speed_step_rpm: float
    window_s: float
    settle_s: float
    design_rollers: tuple[int, ...]
    design_angles_deg: tuple[float, ...]
    add_crossings: bool  #: add the exact resonance-crossing speeds to the waterfall grid
    preloads: tuple[tuple[float, float], ...]  #: (y0, z0) of the sensitivity study [mm]


FULL = Profile(
    name="full", speed_step_rpm=10.0, window_s=1.0, settle_s=0.3,
    design_rollers=tuple(range(34, 47)),
    design_angles_deg=tuple(float(a) for a in np.arange(10.0, 14.01, 0.5)),
    add_crossings=False,
    preloads=((0.0, 0.01), (0.0, 0.02), (0.0, 0.04), (0.01, 0.02), (0.02, 0.02)),
)
QUICK = Profile(
    name="quick", speed_step_rpm=100.0, window_s=0.5, settle_s=0.2,
    design_rollers=tuple(range(34, 47)), design_angles_deg=(10.0, 12.0, 14.0),
    add_crossings=True,
    preloads=((0.0, 0.01), (0.0, 0.04), (0.01, 0.02)),
)


def settle_for(base: Parameters, settle_s: float) -> float:
    """The settling time [s] of a sweep on ``base``: ``settle_s``, or longer where a
    horizontal preload y0 gives the mill a static load whose transient lasts longer
    (:func:`millvib.simulate.settling_time`; the speed and the pits do not change it). The
    reproduction's sweeps and the calibration's runs both settle by it."""
    if base.operation.preload_y0_mm == 0.0:
        return settle_s
    return max(settle_s, settling_time(base))


@dataclass
class Reproduction:
    """Everything a reproduction made: runs, sweeps, figure files, timings, claims."""

    out_dir: Path
    profile: Profile
    base: Parameters
    settings: SolverSettings
    runs: dict[str, SimulationResult] = field(default_factory=dict)
    sweeps: dict[str, xr.Dataset] = field(default_factory=dict)
    figures: list[tuple[str, str]] = field(default_factory=list)  #: (relative path, caption)
    timings: dict[str, float] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)  #: the report's rows
    #: the calibration's result (:class:`millvib.reproduce.calibrate.CalibrationResult`),
    #: None unless it ran
    calibration: Any = None
    #: the f2 study (:class:`millvib.reproduce.f2_study.F2Study`), None unless it ran
    f2_study: Any = None
