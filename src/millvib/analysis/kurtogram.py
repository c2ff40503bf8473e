"""Fast kurtogram: spectral kurtosis over the 1/3-binary tree of frequency bands.

After J. Antoni, "Fast computation of the kurtogram for the detection of transient faults",
Mechanical Systems and Signal Processing 21(1), 2007, 108-124. The band [0, fs/2] is split
into 2^k equal bands at level k and into 3*2^(k-1) bands at the intermediate level k + 0.6
(log2(3) - 1 = 0.585, labelled as in the paper: 0, 1, 1.6, 2, 2.6, 3, ...). For each band the
kurtosis of its complex envelope c is K = <|c|^4> / <|c|^2>^2 - 2, which is 0 for Gaussian
noise and large for a band where repetitive transients dominate.

Antoni computes the band signals with a tree of quasi-analytic FIR filters and decimation.
Here each band's complex envelope is cut directly from the discrete Fourier transform of the
whole signal (the band's bins, inverse-transformed at the band's own rate): the same bands and
the same statistic, with ideal (rectangular) band edges, and the same cost order, one
O(N log N) pass per level. For white Gaussian noise the band envelope samples are then exactly
independent complex Gaussian, so K has mean ~0 and standard deviation 2/sqrt(m) for m samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

#: Fewest envelope samples a band must have to enter the kurtogram.
MIN_BAND_SAMPLES = 32
#: Deepest level computed by default.
DEFAULT_MAX_LEVEL = 8


@dataclass(frozen=True)
class Band:
    """One band of the tree: level label, edges [Hz] and kurtosis of its complex envelope."""

    level: float
    lo_hz: float
    hi_hz: float
    kurtosis: float

    @property
    def width_hz(self) -> float:
        return self.hi_hz - self.lo_hz

    @property
    def centre_hz(self) -> float:
        return 0.5 * (self.lo_hz + self.hi_hz)


@dataclass(frozen=True)
class Kurtogram:
    """Every band of the tree, level by level, and the band chosen for demodulation."""

    fs_hz: float
    levels: tuple[float, ...]  #: level labels 0, 1, 1.6, 2, ...
    bands: tuple[tuple[Band, ...], ...]  #: bands of each level, in frequency order
    best: Band  #: band of largest kurtosis among those allowed

    def image(self, columns: int = 768) -> tuple[Array, Array]:
        """The kurtogram as an image: (frequency grid [Hz], kurtosis of shape (levels,
        columns)), each band spread over the columns it covers (for plotting)."""
        f = (np.arange(columns) + 0.5) * (self.fs_hz / 2) / columns
        img = np.full((len(self.levels), columns), np.nan)
        for i, bands in enumerate(self.bands):
            for b in bands:
                img[i, (f >= b.lo_hz) & (f < b.hi_hz)] = b.kurtosis
        return f, img


def level_labels(max_level: int) -> list[tuple[float, int]]:
    """(label, number of bands) of each level: 0 -> 1, 1 -> 2, 1.6 -> 3, 2 -> 4, 2.6 -> 6..."""
    out: list[tuple[float, int]] = [(0.0, 1)]
    for k in range(1, max_level + 1):
        out.append((float(k), 2**k))
        if k < max_level:
            out.append((k + 0.6, 3 * 2 ** (k - 1)))
    return out


def envelope_kurtosis(c: NDArray[np.complex128]) -> Array:
    """Kurtosis of complex envelopes along the last axis, <|c|^4>/<|c|^2>^2 - 2 (0 for
    complex Gaussian samples); 0 where the envelope is zero."""
    p = c.real**2 + c.imag**2
    mean_p = p.mean(axis=-1)
    mean_p2 = (p * p).mean(axis=-1)
    safe = np.where(mean_p > 0, mean_p, 1.0)
    return np.asarray(np.where(mean_p > 0, mean_p2 / (safe * safe) - 2.0, 0.0), dtype=float)


def kurtogram(
    signal: ArrayLike,
    fs_hz: float,
    max_level: int = DEFAULT_MAX_LEVEL,
    min_width_hz: float = 0.0,
    min_lo_hz: float = 0.0,
) -> Kurtogram:
    """Kurtogram of ``signal`` sampled at ``fs_hz`` [Hz] down to ``max_level`` (levels with
    fewer than :data:`MIN_BAND_SAMPLES` samples per band are left out).

    The demodulation band (``best``) is the band of largest kurtosis among those at least
    ``min_width_hz`` wide [Hz] (wide enough for the envelope lines sought) whose lower edge
    is at least ``min_lo_hz`` [Hz]; the whole band [0, fs/2] if none qualifies.
    """
    x = np.asarray(signal, dtype=float)
    x = x - x.mean()
    spec = scipy.fft.rfft(x)
    n_bins = spec.size - 1  # bins 0 .. n/2 (the Nyquist bin is left to the top band)
    nyquist = fs_hz / 2.0
    labels: list[float] = []
    all_bands: list[tuple[Band, ...]] = []
    for label, count in level_labels(max_level):
        if n_bins // count < MIN_BAND_SAMPLES:
            break
        m = n_bins // count  # bins per band; the top few (< count) bins are left out
        c = scipy.fft.ifft(spec[: count * m].reshape(count, m), axis=1)
        k = envelope_kurtosis(c)
        level = [Band(label, j * m / n_bins * nyquist, (j + 1) * m / n_bins * nyquist,
                      float(k[j])) for j in range(count)]
        labels.append(label)
        all_bands.append(tuple(level))
    allowed = [b for lev in all_bands for b in lev
               if b.width_hz >= min_width_hz * (1 - 1e-9) and b.lo_hz >= min_lo_hz]
    best = max(allowed, key=lambda b: b.kurtosis) if allowed else all_bands[0][0]
    return Kurtogram(fs_hz, tuple(labels), tuple(all_bands), best)

