"""Single-sided amplitude spectrum."""

from __future__ import annotations

import math

import numpy as np
import scipy.fft
import scipy.signal
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def amplitude_spectrum(
    signal: ArrayLike, dt: float, max_frequency_hz: float | None = None
) -> tuple[Array, Array]:
    """Single-sided peak-amplitude spectrum of ``signal`` sampled every ``dt`` seconds.

    The mean is removed, a periodic Hann window applied and the result scaled by 2/sum(w), so a
    sine of amplitude A whose frequency falls on a bin reads A there (the DC and Nyquist bins
    are not doubled). Taken at the full sampling rate, so nothing aliases. Returns (frequency [Hz],
    amplitude [unit of signal]); ``max_frequency_hz`` keeps only bins up to that frequency.
    """
    if isinstance(dt, bool) or not isinstance(dt, int | float | np.floating):
        raise TypeError(f"dt: expected a sampling interval [s] (a number > 0), got {dt!r}")
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r}: must be a finite sampling interval > 0 [s]")
    if max_frequency_hz is not None and not (
        isinstance(max_frequency_hz, int | float | np.floating)
        and not isinstance(max_frequency_hz, bool)
        and math.isfinite(max_frequency_hz) and max_frequency_hz > 0
    ):
        raise ValueError(f"max_frequency_hz = {max_frequency_hz!r}: must be None or a finite "
                         "frequency > 0 [Hz]")
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"signal: expected a 1-d array, got shape {x.shape}")
    n = x.size
    if n < 4:
        raise ValueError(f"signal has {n} samples; a spectrum needs at least 4")
    window = scipy.signal.windows.hann(n, sym=False)
    spec = np.abs(scipy.fft.rfft((x - x.mean()) * window)) * (2.0 / window.sum())
    spec[0] *= 0.5
    if n % 2 == 0:
        spec[-1] *= 0.5  # the Nyquist bin is not doubled either
    freq = scipy.fft.rfftfreq(n, dt)
    if max_frequency_hz is not None:
        keep = freq <= max_frequency_hz * (1 + 1e-9)  # a bin on the limit stays
        freq, spec = freq[keep], spec[keep]
    return freq, spec
