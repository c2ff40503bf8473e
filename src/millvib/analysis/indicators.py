"""Time-domain condition indicators of a vibration signal (Fig. 20)."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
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
    """Peak, RMS, crest factor and kurtosis (m4/m2^2, the biased Pearson form) of the
    mean-removed ``signal``. A run's indicators are those of its samples on the output grid
    (a stated sampling rate, see :class:`millvib.integrate.plan.RunPlan`), not of the
    integration steps."""
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"signal: expected a 1-d array, got shape {x.shape}")
    if x.size < 2:
        raise ValueError(f"signal has {x.size} samples; indicators need at least 2")
    x = x - x.mean()
    peak = float(np.max(np.abs(x)))
    if peak == 0.0:
        return Indicators(peak=0.0, rms=0.0, crest=float("nan"), kurtosis=float("nan"))
    # Moments of x/peak (values in [-1, 1]): the same ratios without the underflow of x**4
    # for a tiny response (1e-104 m/s^2 to the fourth power is below the smallest double).
    xn = x / peak
    rms_n = float(np.sqrt(np.mean(xn * xn)))
    return Indicators(
        peak=peak, rms=peak * rms_n, crest=1.0 / rms_n,
        kurtosis=float(np.mean((xn * xn) ** 2) / (rms_n * rms_n) ** 2),  # m4 / m2^2
    )
