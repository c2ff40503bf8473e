"""The operating point of a run and what it means for the run.

The static equilibrium under the mean bearing force and the modes linearised there
(:func:`operating_point`, cached), the natural frequencies reported for a run, the settling
time that follows from the slowest mode, and the warnings a run plan deserves before it starts.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from millvib.bearing import kinematics
from millvib.errors import MillvibError
from millvib.mill import structure
from millvib.parameters import Parameters, require_params

Array = NDArray[np.float64]

#: Settling time discarded when the settings give none and the bearing carries no static
#: load [s]: about 5 decay times of the slowest mode (0.057 s for Table 1), for the start-up of
#: the fault excitation.
DEFAULT_SETTLE_S = 0.3
#: With a static load (eq. (20) applies it as a step at t = 0), the settling lasts until the
#: slowest mode at the operating point has decayed to this fraction of the step response
#: (ln(1e6) = 13.8 decay times).
SETTLE_DECAY = 1e-6


@lru_cache(maxsize=512)
def _operating_point(params: Parameters) -> structure.OperatingPoint:
    return structure.operating_point(params)


def operating_point(params: Parameters) -> structure.OperatingPoint:
    """Static equilibrium under the mean bearing force and the modes linearised there (see
    :func:`millvib.mill.structure.operating_point`)."""
    require_params(params)
    return _operating_point(params)


def natural_frequencies(params: Parameters,
                        op: structure.OperatingPoint | None = None) -> Array:
    """Undamped natural frequencies of the mill with the bearing linearised at the operating
    point [Hz]. Without horizontal preload the paper formulation's bearing has no mean
    stiffness, so these are Table 1's 122.7, 388.2 and 687.8 Hz; a horizontal preload y0 puts
    a static load and a bearing spring on the work roll (y0 = 0.01 mm: 124.5, 392.6, 695.1
    Hz); the consistent formulation adds a bearing spring in any case. ``op``: the operating
    point of ``params`` when the caller has it already."""
    op = operating_point(params) if op is None else op
    return op.modal.natural_frequencies_hz.copy()


def settling_time(params: Parameters, op: structure.OperatingPoint | None = None) -> float:
    """Settling time of the operating point [s]: ``DEFAULT_SETTLE_S`` (0.3 s) without a
    static load; with one (eq. (20) applies it as a step at t = 0) the time the slowest mode
    at the operating point takes to decay to ``SETTLE_DECAY`` (13.8 of its decay times
    1/(zeta*omega)), and at least 0.3 s. ``op``: the operating point of ``params`` when the
    caller has it already."""
    op = operating_point(params) if op is None else op
    if not op.static_load:
        return DEFAULT_SETTLE_S
    tau = op.modal.slowest_decay_s
    if not math.isfinite(tau):
        raise MillvibError("the mill has an undamped mode, so the static load the preload "
                           "applies at t = 0 never decays; give settle_s (or damping c1..c3)")
    return max(DEFAULT_SETTLE_S, tau * math.log(1.0 / SETTLE_DECAY))


def slowest_fault_line(params: Parameters) -> tuple[str, float]:
    """The slowest line the fault repeats at [Hz]: f_axis with an inner pit (it enters the
    load zone once a revolution), else BPFO (the roller passes over the outer pit, or over
    the bottom of a healthy bearing)."""
    fr = kinematics.characteristic_frequencies(params.bearing, params.operation.speed_rpm)
    if params.fault.has_inner:
        return "f_axis", fr.f_axis
    return "BPFO", fr.bpfo
