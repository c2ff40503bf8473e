"""The shaft speed as the recording shows it.

On a plant the speed is known from a drive's set point or a tacho, often to a per cent or so,
while the bearing's lines move with the true speed. Within a tolerance of the stated speed
(``speed_tolerance``, default 2 %) the speed is estimated in two ways, in this order:

1. **Shaft harmonics.** The comb k * f_r, k = 1..:data:`SHAFT_HARMONICS`, is laid on the
   amplitude spectrum of the recording for every candidate f_r on a grid finer than the bin
   width over the highest harmonic; each tooth scores log(amplitude / local median) at its
   bin. The best comb is taken when at least :data:`MIN_SHAFT_HARMONICS` of its teeth stand
   above the single-bin threshold of :mod:`millvib.diagnosis.verdict` (false-alarm rate
   :data:`~millvib.diagnosis.verdict.PFA_PER_HARMONIC` per tooth).
2. **The strongest fault family.** Otherwise the same comb is laid, for each fault line, on the
   squared envelope spectrum with teeth at its harmonics; the family and scale with the best
   score is taken when its fundamental and one more harmonic stand above that threshold.

A best comb on the edge of the range is not taken (the true speed may lie beyond it).
Failing both, the stated speed is used. A fault line slips by 1-2 % against the shaft
(Randall and Antoni 2011), so a speed from a fault family is the speed that puts that
family's lines on the kinematic multiples, not the shaft's exact speed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from millvib.diagnosis.verdict import threshold_ratio

Array = NDArray[np.float64]

#: Shaft harmonics in the comb.
SHAFT_HARMONICS = 10
#: Teeth of the best comb above threshold for the shaft estimate to be taken.
MIN_SHAFT_HARMONICS = 3
#: Harmonics of a fault family in its comb.
FAMILY_HARMONICS = 5
#: Bins of local median taken on each side of a tooth.
FLOOR_BINS = 100
#: Default tolerance of the stated speed [fraction].
DEFAULT_SPEED_TOLERANCE = 0.02
#: Largest tolerance accepted [fraction].
MAX_SPEED_TOLERANCE = 0.2
#: A stated speed further than this from the estimate is warned about [fraction].
WARN_FRACTION = 0.005


@dataclass(frozen=True)
class SpeedEstimate:
    """The speed used for the lines [r/min], how it was found ("shaft harmonics",
    "<line> family" or "stated"), and the teeth of its comb that stood above threshold."""

    stated_rpm: float
    estimated_rpm: float
    source: str
    teeth: int
    tolerance: float

    @property
    def deviation(self) -> float:
        """(stated - estimated) / estimated: how far the stated speed is off."""
        return (self.stated_rpm - self.estimated_rpm) / self.estimated_rpm

    def note(self) -> str | None:
        """A warning when the stated speed is off by more than :data:`WARN_FRACTION`, or the
        estimate sits on the edge of the tolerance, else None."""
        if self.source == "stated":
            return None
        edge = abs(self.estimated_rpm / self.stated_rpm - 1) > self.tolerance * 0.98
        if abs(self.deviation) <= WARN_FRACTION and not edge:
            return None
        text = (f"the stated speed {self.stated_rpm:g} r/min is {100 * self.deviation:+.2f} % "
                f"off the {self.estimated_rpm:.5g} r/min found from the {self.source} of the "
                f"recording; the lines were searched at {self.estimated_rpm:.5g} r/min")
        if edge:
            text += (f" (at the edge of the {100 * self.tolerance:g} % tolerance: the true "
                     "speed may lie further out)")
        return text


def _floors(freq: Array, amp: Array, centres: Array) -> Array:
    df = float(freq[1] - freq[0])
    out = np.empty(centres.size)
    for j, c in enumerate(centres):
        i = round(c / df)
        seg = amp[max(i - FLOOR_BINS, 1): i + FLOOR_BINS + 1]
        out[j] = float(np.median(seg)) if seg.size else 0.0
    return out


def comb_fit(freq: Array, amp: Array, base_hz: float, multiples: Array, tolerance: float
             ) -> tuple[float, Array, bool, int]:
    """The scale s in [1 - tolerance, 1 + tolerance] whose comb s * base_hz * multiples lies
    on the largest sum of log(amplitude / local median) of ``amp`` (nearest bins), the
    ratios amplitude / median of its teeth, whether s lies inside the range (not on
    its first or last two grid points, where the best comb may lie beyond it) and the number
    of scales tried. Teeth beyond the spectrum are dropped."""
    df = float(freq[1] - freq[0])
    top = float(freq[-1]) / (1 + tolerance)
    mult = multiples[multiples * base_hz < top]
    if mult.size == 0:
        return 1.0, np.zeros(0), False, 0
    floors = _floors(freq, amp, mult * base_hz)
    floors = np.where(floors > 0, floors, np.inf)
    step = df / (2.0 * float(mult.max()) * base_hz)
    scales = np.arange(1 - tolerance, 1 + tolerance + step / 2, step)
    idx = np.rint(np.outer(scales, mult * base_hz) / df).astype(np.int64)
    ratio = amp[idx] / floors
    score = np.log(np.maximum(ratio, 1e-300)).sum(axis=1)
    best = int(np.argmax(score))
    return float(scales[best]), ratio[best], 2 <= best < scales.size - 2, int(scales.size)


def refine(freq: Array, amp: Array, base_hz: float, multiples: Array, teeth: Array,
           threshold: float) -> float:
    """Least-squares base frequency [Hz] through the peaks of the teeth at or above
    ``threshold`` (each peak the local maximum within a bin of the tooth, placed between bins
    by a parabola through the log amplitudes of its neighbours); ``base_hz`` when none."""
    df = float(freq[1] - freq[0])
    num = den = 0.0
    for m, r in zip(multiples, teeth, strict=False):
        if r < threshold:
            continue
        i = round(m * base_hz / df)
        if i < 2 or i > amp.size - 3:
            continue
        i += int(np.argmax(amp[i - 1: i + 2])) - 1
        la, lb, lc = (math.log(max(float(v), 1e-300)) for v in amp[i - 1: i + 2])
        curv = la - 2 * lb + lc
        shift = 0.5 * (la - lc) / curv if curv < 0 else 0.0
        num += (i + max(-0.5, min(0.5, shift))) * df * m
        den += m * m
    return num / den if den else base_hz


def estimate_speed(direct: tuple[Array, Array], envelope: tuple[Array, Array],
                   stated_rpm: float, families: Mapping[str, float], tolerance: float
                   ) -> SpeedEstimate:
    """Estimate the shaft speed (module docstring). ``direct`` and ``envelope`` are
    (frequency [Hz], amplitude) spectra of the recording and of its squared envelope;
    ``families`` maps a fault line's name to its multiple of the shaft frequency."""
    if tolerance <= 0:
        return SpeedEstimate(stated_rpm, stated_rpm, "stated", 0, tolerance)
    f_r = stated_rpm / 60.0
    thr = threshold_ratio(1)
    shaft = np.arange(1.0, SHAFT_HARMONICS + 1)
    scale, teeth, inside, _ = comb_fit(*direct, f_r, shaft, tolerance)
    n = int(np.sum(teeth >= thr))
    if n >= MIN_SHAFT_HARMONICS and inside:
        hz = refine(*direct, f_r * scale, shaft[: teeth.size], teeth, thr)
        return SpeedEstimate(stated_rpm, 60.0 * hz, "shaft harmonics", n, tolerance)
    best: tuple[float, str, float, int] | None = None
    for name, multiple in families.items():
        if not math.isfinite(multiple) or multiple <= 0:
            continue
        mult = multiple * np.arange(1.0, FAMILY_HARMONICS + 1)
        s, r, inside, tried = comb_fit(*envelope, f_r, mult, tolerance)
        strict = threshold_ratio(max(tried, 1))
        if not inside or r.size < 2 or r[0] < strict or int(np.sum(r[1:] >= strict)) < 1:
            continue
        if r.size < 2 or r[0] < thr or int(np.sum(r[1:] >= thr)) < 1:
            continue
        score = float(np.log(np.maximum(r, 1e-300)).sum())
        if best is None or score > best[0]:
            hz = refine(*envelope, f_r * s, mult[: r.size], r, strict)
            best = (score, name, hz / f_r, int(np.sum(r >= strict)))
    if best is not None:
        return SpeedEstimate(stated_rpm, stated_rpm * best[2], f"{best[1]} family", best[3],
                             tolerance)
    return SpeedEstimate(stated_rpm, stated_rpm, "stated", 0, tolerance)
