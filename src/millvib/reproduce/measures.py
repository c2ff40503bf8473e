"""Measurements on sweep results that the paper's claims are stated in.

A waterfall Dataset has ``amplitude`` over (``speed_rpm``, ``frequency_hz``) [m]. A line of a
bearing source (f_axis, BPFO, BPFI) moves with speed; a resonance is where a harmonic of it
crosses a natural frequency.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal
import xarray as xr

from millvib.bearing.kinematics import characteristic_frequencies
from millvib.parameters import BearingGeometry

#: Relative band around a crossing within which speeds count as "at" the resonance.
RESONANCE_BAND = 0.03


def source_slopes(bearing: BearingGeometry) -> dict[str, float]:
    """Frequency per r/min of each bearing source [Hz/(r/min)]."""
    per_rpm = characteristic_frequencies(bearing, 1.0)
    return {"f_axis": per_rpm.f_axis, "BPFO": per_rpm.bpfo, "BPFI": per_rpm.bpfi}


def line_amplitude(ds: xr.Dataset, speed_rpm: float, frequency_hz: float) -> float:
    """Amplitude [m] of the spectrum at the grid speed nearest ``speed_rpm``, at the bin
    nearest ``frequency_hz`` (the largest of it and its two neighbours, so a line that falls
    between bins is not missed)."""
    spec = ds["amplitude"].sel(speed_rpm=speed_rpm, method="nearest")
    f = spec["frequency_hz"].values
    i = int(np.argmin(np.abs(f - frequency_hz)))
    lo, hi = max(i - 1, 0), min(i + 2, f.size)
    return float(spec.values[lo:hi].max())


@dataclass(frozen=True)
class Resonance:
    """The largest response of harmonic ``harmonic`` of ``source`` where it crosses a
    natural frequency: at ``speed_rpm`` the line is at ``frequency_hz`` with ``amplitude`` [m].
    ``crossing_rpm`` is the exact crossing speed."""

    source: str
    harmonic: int
    mode_hz: float
    crossing_rpm: float
    speed_rpm: float
    frequency_hz: float
    amplitude: float


def resonance(ds: xr.Dataset, bearing: BearingGeometry, source: str, harmonic: int,
              mode_hz: float, band: float = RESONANCE_BAND) -> Resonance | None:
    """Largest amplitude of the line ``harmonic`` x ``source`` over the grid speeds at which
    it lies within ``band`` (relative) of ``mode_hz``; None if no grid speed does."""
    slope = source_slopes(bearing)[source] * harmonic
    crossing = mode_hz / slope
    speeds = ds["speed_rpm"].values
    near = speeds[np.abs(speeds * slope - mode_hz) <= band * mode_hz]
    if near.size == 0:
        return None
    amps = [line_amplitude(ds, float(n), float(n) * slope) for n in near]
    k = int(np.argmax(amps))
    return Resonance(source=source, harmonic=harmonic, mode_hz=mode_hz,
                     crossing_rpm=crossing, speed_rpm=float(near[k]),
                     frequency_hz=float(near[k]) * slope, amplitude=float(amps[k]))


def harmonic_amplitudes(ds: xr.Dataset, bearing: BearingGeometry, speed_rpm: float,
                        harmonics: tuple[int, ...] = (1, 2, 3)) -> dict[int, float]:
    """Amplitudes [m] of k*f_axis at one speed."""
    f_axis = source_slopes(bearing)["f_axis"] * speed_rpm
    return {k: line_amplitude(ds, speed_rpm, k * f_axis) for k in harmonics}


def band_maximum_over_speed(ds: xr.Dataset, mode_hz: float, band: float = RESONANCE_BAND
                            ) -> tuple[np.ndarray, np.ndarray]:
    """For each speed, the largest amplitude within ``band`` of ``mode_hz``: returns
    (speed_rpm, amplitude [m]); its local maxima are the resonance speeds of that mode."""
    amp = ds["amplitude"]
    f = amp["frequency_hz"]
    sel = amp.where((f >= mode_hz * (1 - band)) & (f <= mode_hz * (1 + band)), drop=True)
    return ds["speed_rpm"].values, sel.max("frequency_hz").values


def local_peaks(x: np.ndarray, y: np.ndarray, count: int) -> list[tuple[float, float]]:
    """The ``count`` largest local maxima (x, y) of a sampled curve, by height."""
    idx, _ = scipy.signal.find_peaks(y)
    idx = idx[np.argsort(y[idx])[::-1]][:count]
    return [(float(x[i]), float(y[i])) for i in idx]


def turning_point(values: np.ndarray) -> int | None:
    """Index of the first interior local maximum of a short series, or None if monotone."""
    for i in range(1, len(values) - 1):
        if values[i] >= values[i - 1] and values[i] > values[i + 1]:
            return i
    return None
