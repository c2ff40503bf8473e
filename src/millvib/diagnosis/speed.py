"""The shaft speed as the recording shows it.

On a plant the speed is known from a drive's set point or a tacho, often to a per cent or so,
while the bearing's lines move with the true speed. Within a tolerance of the stated speed
(``speed_tolerance``, default 2 %) the speed is estimated from the shaft harmonics. The
comb k * f_r, k = 1..:data:`SHAFT_HARMONICS`, is laid on the amplitude spectrum of the
recording for every candidate f_r on a grid finer than the bin width over the highest
harmonic, over :data:`SEARCH_MARGIN` times the tolerance; each tooth scores
log(amplitude / local median) at its bin. The best comb is taken when it lies within the
tolerance and off the grid's edge, and its first tooth and at least
:data:`MIN_SHAFT_HARMONICS` of its teeth stand above the threshold of
:mod:`millvib.diagnosis.verdict` for the largest of as many bins as the comb had scales
(false-alarm rate :data:`~millvib.diagnosis.verdict.PFA_PER_HARMONIC` per tooth, the search
paid for); its teeth's peaks, placed between bins by a parabola through their log
amplitudes, then give f_r by least squares.

Fault families are not used to set the speed: a comb laid over each family and every
scale finds, in an envelope spectrum dense with one fault's harmonics and sidebands, some
other family's comb at some scale often enough to call the wrong component (measured on
the labelled real recordings with the speed stated 2-3 % off).

Failing that, the stated speed is used, and a note says that no speed was confirmed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from millvib.diagnosis.threshold import threshold_ratio

Array = NDArray[np.float64]

#: Shaft harmonics in the comb.
SHAFT_HARMONICS = 10
#: Teeth of the best comb above threshold for the shaft estimate to be taken.
MIN_SHAFT_HARMONICS = 3
#: The combs are laid over this many times the tolerance, and a best comb is taken only
#: inside the tolerance: a true speed just inside it is not lost on the edge of the grid.
SEARCH_MARGIN = 1.25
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
    """The speed used for the lines [r/min], how it was found ("shaft harmonics" or
    "stated"), and the teeth of its comb that stood above threshold."""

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
        """A warning when the stated speed is off by more than :data:`WARN_FRACTION`, when
        the estimate sits on the edge of the tolerance, or when no speed was found in it;
        else None."""
        if self.source == "stated":
            if self.tolerance <= 0:
                return None
            return (f"no shaft harmonics confirm a speed within {100 * self.tolerance:g} % "
                    f"of the stated {self.stated_rpm:g} r/min; the lines were searched at the "
                    "stated speed, and if it is off by more than the slip window the grades "
                    "do not hold (widen the speed tolerance if the speed is known less well)")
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
    on the largest sum of log(amplitude / local median) of ``amp`` (nearest bins; each tooth
    clipped to [1, twice the threshold of the search]), the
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
    # each tooth counts up to twice the threshold of the search: many teeth on lines beat
    # one strong line that a tooth happens to meet
    cap = 2.0 * threshold_ratio(scales.size)
    score = np.log(np.clip(ratio, 1.0, cap)).sum(axis=1)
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


def estimate_speed(direct: tuple[Array, Array], stated_rpm: float, tolerance: float
                   ) -> SpeedEstimate:
    """Estimate the shaft speed (module docstring) from ``direct``, the (frequency [Hz],
    amplitude) spectrum of the recording, within ``tolerance`` of ``stated_rpm``."""
    if tolerance <= 0:
        return SpeedEstimate(stated_rpm, stated_rpm, "stated", 0, tolerance)
    f_r = stated_rpm / 60.0
    span = SEARCH_MARGIN * tolerance
    shaft = np.arange(1.0, SHAFT_HARMONICS + 1)
    scale, teeth, inside, tried = comb_fit(*direct, f_r, shaft, span)
    paid = threshold_ratio(max(tried, 1))
    n = int(np.sum(teeth >= paid))
    if (n >= MIN_SHAFT_HARMONICS and teeth.size and teeth[0] >= paid and inside
            and abs(scale - 1.0) <= tolerance):
        hz = refine(*direct, f_r * scale, shaft[: teeth.size], teeth, paid)
        return SpeedEstimate(stated_rpm, 60.0 * hz, "shaft harmonics", n, tolerance)
    return SpeedEstimate(stated_rpm, stated_rpm, "stated", 0, tolerance)
