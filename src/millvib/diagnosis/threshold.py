"""The threshold of one harmonic: in a spectrum of noise each bin's amplitude is Rayleigh
distributed, so the ratio r of a bin to the median of its neighbours exceeds T with
probability 2^(-T^2); the largest of w bins of a search window exceeds T with probability
1 - (1 - 2^(-T^2))^w. :func:`threshold_db` solves this for T so that a window of w bins of
pure noise is flagged with probability :data:`PFA_PER_HARMONIC` (the rule that uses it:
:mod:`millvib.diagnosis.verdict`; the search that applies it: :mod:`millvib.diagnosis.lines`).
"""

from __future__ import annotations

import math

#: Probability that one harmonic's search window of pure noise reaches the threshold.
PFA_PER_HARMONIC = 1e-3


def threshold_ratio(window_bins: int, pfa: float = PFA_PER_HARMONIC) -> float:
    """Ratio to the median noise floor that the largest of ``window_bins`` Rayleigh bins
    exceeds with probability ``pfa``."""
    w = max(int(window_bins), 1)
    per_bin = -math.expm1(math.log1p(-pfa) / w)  # 1 - (1 - pfa)^(1/w), accurately
    return math.sqrt(-math.log2(per_bin))


def threshold_db(window_bins: int, pfa: float = PFA_PER_HARMONIC) -> float:
    """:func:`threshold_ratio` in dB (20 log10 of an amplitude ratio)."""
    return 20.0 * math.log10(threshold_ratio(window_bins, pfa))


__all__ = ["PFA_PER_HARMONIC", "threshold_db", "threshold_ratio"]
