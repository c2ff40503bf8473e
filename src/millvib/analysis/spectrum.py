"""Single-sided amplitude spectrum, and the amplitude of a line that falls between its bins.

A Hann-windowed spectrum reads a sine's amplitude exactly only when the sine sits on a bin;
halfway between two bins it reads 0.849 of it (the scalloping loss, -1.42 dB).
:func:`interpolated_peak` removes that loss: the Hann window's spectrum is known in closed
form, W(d) = sinc(d) / (1 - d^2) for an offset of d natural bins (1 / record length) from
the line, so the ratio of a peak bin to its larger neighbour gives the offset, and the peak
bin divided by W(offset) gives the amplitude (the interpolation of Grandke, IEEE Trans.
Instrum. Meas. 32(2), 1983, for the Hann window; exact for one sine, with or without zero
padding, as long as no other line shares the main lobe).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from millvib.errors import MillvibError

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
    window = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)  # periodic Hann
    spec = np.abs(np.fft.rfft((x - x.mean()) * window)) * (2.0 / window.sum())
    spec[0] *= 0.5
    if n % 2 == 0:
        spec[-1] *= 0.5  # the Nyquist bin is not doubled either
    freq = np.fft.rfftfreq(n, dt)
    if max_frequency_hz is not None:
        keep = freq <= max_frequency_hz * (1 + 1e-9)  # a bin on the limit stays
        freq, spec = freq[keep], spec[keep]
    return freq.astype(np.float64), spec


#: What the amplitudes from :func:`interpolated_peak` are (said in reports that use them).
PEAK_AMPLITUDE_METHOD = ("Hann window, peak amplitude corrected for the line's position "
                         "between bins from the ratio of the peak bin to its larger "
                         "neighbour (exact for a single sine)")


def hann_response(offset_bins: float) -> float:
    """Magnitude of the periodic Hann window's spectrum at ``offset_bins`` natural bins from
    a line, relative to its centre: |sinc(d) / (1 - d^2)| (0.5 at d = +/-1)."""
    d = abs(float(offset_bins))
    if abs(d - 1.0) < 1e-9:
        return 0.5
    return abs(float(np.sinc(d)) / (1.0 - d * d))


def interpolated_peak(freq: ArrayLike, amp: ArrayLike, index: int,
                      resolution_hz: float | None = None) -> tuple[float, float]:
    """Frequency [Hz] and amplitude [unit of ``amp``] of the sine whose Hann-windowed peak is
    bin ``index`` of the spectrum (``freq`` [Hz], ``amp``: e.g. from
    :func:`amplitude_spectrum`, or an order spectrum with orders for Hz).

    ``resolution_hz`` is the natural bin width 1 / (record length) [Hz]; by default the bin
    spacing (no zero padding). With zero padding give the record's own, e.g.
    ``fs / n_samples``. A bin that is not a local maximum, or one at either end of the
    spectrum, is returned as it reads (its frequency and amplitude)."""
    f = np.asarray(freq, dtype=float)
    a = np.asarray(amp, dtype=float)
    if f.ndim != 1 or a.shape != f.shape or f.size < 2:
        raise MillvibError(f"freq, amp: expected two 1-d arrays of one length >= 2, got shapes "
                         f"{f.shape} and {a.shape}")
    if isinstance(index, bool) or not isinstance(index, int | np.integer) \
            or not 0 <= index < f.size:
        raise MillvibError(f"index = {index!r}: must be a bin index 0..{f.size - 1}")
    i = int(index)
    df = float(f[1] - f[0])
    res = df if resolution_hz is None else float(resolution_hz)
    if not (math.isfinite(res) and res > 0 and res >= df * (1 - 1e-9)):
        raise MillvibError(f"resolution_hz = {resolution_hz!r}: must be a natural bin width "
                         f">= the bin spacing {df:g} [Hz]")
    peak = float(a[i])
    if i == 0 or i == f.size - 1 or not peak > 0 or a[i - 1] > peak or a[i + 1] > peak:
        return float(f[i]), peak
    side = 1 if a[i + 1] >= a[i - 1] else -1
    ratio = float(a[i + side]) / peak
    step = df / res  # bin spacing in natural bins (1 without zero padding)

    def excess(d: float) -> float:
        return hann_response(step - d) - ratio * hann_response(d)

    if excess(0.0) >= 0.0:  # the neighbour is no larger than a line on the bin gives
        offset = 0.0
    elif excess(step / 2) <= 0.0:
        offset = step / 2
    else:
        import scipy.optimize

        offset = float(scipy.optimize.brentq(excess, 0.0, step / 2, xtol=1e-12))
    return float(f[i]) + side * offset * res, peak / hann_response(offset)


def peak_amplitude(freq: ArrayLike, amp: ArrayLike, index: int,
                   resolution_hz: float | None = None) -> float:
    """Amplitude of the line whose Hann-windowed peak is bin ``index``, corrected for the
    line's position between bins (:func:`interpolated_peak`): a unit sine reads 1 wherever
    it falls, where the bin itself reads down to 0.849."""
    return interpolated_peak(freq, amp, index, resolution_hz)[1]
