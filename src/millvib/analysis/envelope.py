"""Band-pass filtering and the squared envelope spectrum (scipy.signal).

The squared envelope of the band-passed signal y is |y + i H[y]|^2 (H the Hilbert transform,
``scipy.signal.hilbert``); its amplitude spectrum (Hann, amplitude-corrected, the conventions
of :func:`millvib.analysis.spectrum.amplitude_spectrum`) shows the repetition frequencies of
the transients in the band: the fault lines (Randall and Antoni 2011, section 3).
"""

from __future__ import annotations

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from millvib.analysis.spectrum import amplitude_spectrum
from millvib.errors import ParameterError

Array = NDArray[np.float64]

#: Butterworth order of each band edge.
FILTER_ORDER = 4


def check_band(band_hz: tuple[float, float], fs_hz: float, what: str = "band") -> None:
    """A band [lo, hi] must satisfy 0 <= lo < hi <= fs/2 [Hz]."""
    lo, hi = (float(v) for v in band_hz)
    if not (np.isfinite(lo) and np.isfinite(hi)) or not 0 <= lo < hi <= fs_hz / 2 * (1 + 1e-9):
        raise ParameterError(f"{what} = {lo:g} {hi:g}: allowed 0 <= LO < HI <= fs/2 = "
                             f"{fs_hz / 2:g} Hz", "band")


def bandpass(signal: ArrayLike, fs_hz: float, band_hz: tuple[float, float]) -> Array:
    """Zero-phase Butterworth band-pass (low- or high-pass where the band touches 0 or
    fs/2) of ``signal`` [unit of signal]; the whole band returns the mean-removed signal."""
    x = np.asarray(signal, dtype=float)
    x = x - x.mean()
    lo, hi = band_hz
    nyq = fs_hz / 2.0
    low_open, high_open = lo <= 1e-6 * nyq, hi >= nyq * (1 - 1e-6)
    if low_open and high_open:
        return x
    if low_open:
        sos = scipy.signal.butter(FILTER_ORDER, hi, "lowpass", fs=fs_hz, output="sos")
    elif high_open:
        sos = scipy.signal.butter(FILTER_ORDER, lo, "highpass", fs=fs_hz, output="sos")
    else:
        sos = scipy.signal.butter(FILTER_ORDER, [lo, hi], "bandpass", fs=fs_hz, output="sos")
    return np.asarray(scipy.signal.sosfiltfilt(sos, x), dtype=float)


def squared_envelope(band_signal: ArrayLike) -> Array:
    """|analytic signal|^2 of a (band-passed) signal [unit^2]."""
    z = scipy.signal.hilbert(np.asarray(band_signal, dtype=float))
    return np.asarray(z.real**2 + z.imag**2, dtype=float)


def envelope_spectrum(signal: ArrayLike, fs_hz: float, band_hz: tuple[float, float]
                      ) -> tuple[Array, Array]:
    """Amplitude spectrum of the squared envelope of ``signal`` band-passed to ``band_hz``,
    up to the band's width (the envelope holds nothing above it). Returns (frequency [Hz],
    amplitude [unit^2])."""
    se = squared_envelope(bandpass(signal, fs_hz, band_hz))
    width = float(band_hz[1] - band_hz[0])
    return amplitude_spectrum(se, 1.0 / fs_hz, max_frequency_hz=width)
