"""Resonance-risk speeds: where a low harmonic of a bearing line meets a natural frequency."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass

from millvib.bearing.kinematics import characteristic_frequencies
from millvib.parameters import BearingGeometry

#: The paper's speed range [r/min].
SPEED_RANGE_RPM = (100.0, 2300.0)


@dataclass(frozen=True)
class ResonanceSpeed:
    """Roll speed [r/min] at which ``harmonic`` x ``source`` equals natural frequency ``mode``."""

    speed_rpm: float
    source: str  #: "f_axis", "BPFO" or "BPFI"
    harmonic: int
    mode: str  #: "f1", "f2", ...
    frequency_hz: float

    def as_dict(self) -> dict[str, float | int | str]:
        return asdict(self)


def resonance_speeds(
    bearing: BearingGeometry,
    natural_hz: Iterable[float],
    speed_range_rpm: tuple[float, float] = SPEED_RANGE_RPM,
    harmonics: int = 20,
    modes: int = 2,
) -> list[ResonanceSpeed]:
    """Speeds within ``speed_range_rpm`` at which k*f_axis, k*BPFO or k*BPFI (k = 1..harmonics)
    equals one of the first ``modes`` natural frequencies, sorted by speed. Every line is
    proportional to speed, so each crossing is n = 60*f_mode / (k*line_per_shaft_order)."""
    for name, value in (("harmonics", harmonics), ("modes", modes)):
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{name}: expected an integer >= 1, got {value!r}")
        if value < 1:
            raise ValueError(f"{name} = {value}: must be an integer >= 1")
    lo, hi = speed_range_rpm
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ValueError(f"speed_range_rpm = {speed_range_rpm!r}: must be (low, high) with "
                         "0 < low <= high [r/min]")
    per_rpm = characteristic_frequencies(bearing, 1.0)
    sources = {"f_axis": per_rpm.f_axis, "BPFO": per_rpm.bpfo, "BPFI": per_rpm.bpfi}
    lo, hi = speed_range_rpm
    out: list[ResonanceSpeed] = []
    for m, fn in enumerate(list(natural_hz)[:modes], start=1):
        for source, slope in sources.items():
            for k in range(1, harmonics + 1):
                n = float(fn) / (k * slope)
                if lo <= n <= hi:
                    out.append(ResonanceSpeed(n, source, k, f"f{m}", float(fn)))
    return sorted(out, key=lambda r: r.speed_rpm)
