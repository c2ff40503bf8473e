"""Time-domain condition indicators of a vibration signal (Fig. 20)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.stats
from numpy.typing import ArrayLike


@dataclass(frozen=True)
class Indicators:
    """peak = max|x|, rms, crest = peak/rms, kurtosis (Pearson: a normal signal gives 3),
    all of the mean-removed signal. Units of peak and rms are those of the signal."""

    peak: float
    rms: float
    crest: float
    kurtosis: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def indicators(signal: ArrayLike) -> Indicators:
    """Peak, RMS, crest factor and kurtosis of the mean-removed ``signal``."""
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"signal: expected a 1-d array, got shape {x.shape}")
    if x.size < 2:
        raise ValueError(f"signal has {x.size} samples; indicators need at least 2")
    x = x - x.mean()
    peak = float(np.max(np.abs(x)))
    rms = float(np.sqrt(np.mean(x * x)))
    if rms == 0.0:
        return Indicators(peak=0.0, rms=0.0, crest=float("nan"), kurtosis=float("nan"))
    return Indicators(
        peak=peak, rms=rms, crest=peak / rms,
        kurtosis=float(scipy.stats.kurtosis(x, fisher=False, bias=True)),
    )
