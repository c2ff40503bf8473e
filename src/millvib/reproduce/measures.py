"""Measurements on sweep results that the paper's claims are stated in.

The rows of :data:`millvib.reproduce.paper_values.PAPER_CLAIMS` name these functions; the
report and ``tests/paper`` both measure with them (the tests build their small waterfalls
with :func:`spectra_over_speed`). A waterfall Dataset has ``amplitude`` over (``speed_rpm``,
``frequency``) [m]. A line of a bearing source (f_axis, BPFO, BPFI) moves with speed; a
resonance is where a harmonic of it crosses a natural frequency.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.signal
import xarray as xr

from millvib.analysis import Peak
from millvib.bearing.faults import max_outer_release
from millvib.bearing.kinematics import line_slopes_hz_per_rpm
from millvib.parameters import BearingGeometry
from millvib.reproduce.release import release_curve
from millvib.simulate import PointResult, SimulationResult

#: Relative band around a crossing within which speeds count as "at" the resonance.
RESONANCE_BAND = 0.03


def source_slopes(bearing: BearingGeometry) -> dict[str, float]:
    """Frequency per r/min of each bearing source [Hz/(r/min)]."""
    return line_slopes_hz_per_rpm(bearing)


def line_amplitude(ds: xr.Dataset, speed_rpm: float, frequency_hz: float) -> float:
    """Amplitude [m] of the spectrum at the grid speed nearest ``speed_rpm``, at the bin
    nearest ``frequency_hz`` (the largest of it and its two neighbours, so a line that falls
    between bins is not missed)."""
    spec = ds["amplitude"].sel(speed_rpm=speed_rpm, method="nearest")
    f = spec["frequency"].values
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
    f = amp["frequency"]
    sel = amp.where((f >= mode_hz * (1 - band)) & (f <= mode_hz * (1 + band)), drop=True)
    return ds["speed_rpm"].values, sel.max("frequency").values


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


def grows(values: Sequence[float] | np.ndarray) -> bool:
    """Whether a series rises strictly from each value to the next."""
    return bool(np.all(np.diff(values) > 0))


def falls(values: Sequence[float] | np.ndarray) -> bool:
    """Whether a series falls strictly from each value to the next."""
    return bool(np.all(np.diff(values) < 0))


def interior_maximum(values: Sequence[float] | np.ndarray) -> int | None:
    """Index of the largest value if it is not at an end of the series, else None."""
    k = int(np.argmax(values))
    return k if 0 < k < len(values) - 1 else None


def interior_minimum(values: Sequence[float] | np.ndarray) -> tuple[int, bool]:
    """Index of the smallest value, and whether the series falls strictly to it and rises
    strictly after it."""
    v = np.asarray(values)
    k = int(np.argmin(v))
    return k, falls(v[: k + 1]) and grows(v[k:])


def implied_frequency(harmonic: int, speed_rpm: float) -> float:
    """Frequency [Hz] of ``harmonic`` x f_axis at ``speed_rpm``: a natural frequency implied
    by a super-harmonic resonance speed."""
    return harmonic * speed_rpm / 60


def primary_resonance(ds: xr.Dataset, bearing: BearingGeometry, mode_hz: float,
                      source: str | None = None) -> float | None:
    """Amplitude [m] of the primary (1x) resonance of ``source`` (BPFO or BPFI) at
    ``mode_hz``, None where no grid speed is near the crossing; with no source, the stronger
    of the two (NaN if neither is found)."""
    if source is not None:
        r = resonance(ds, bearing, source, 1, mode_hz)
        return None if r is None else r.amplitude
    found = [primary_resonance(ds, bearing, mode_hz, s) for s in ("BPFO", "BPFI")]
    return max((v for v in found if v is not None), default=float("nan"))


def largest_line(result: SimulationResult) -> Peak:
    """The largest labelled line of a run's x2 spectrum."""
    return result.peaks(1)[0]


def peak_to_peak(result: SimulationResult) -> float:
    """Peak-to-peak of a run's steady x2 [m]."""
    return float(result.displacement()["p2p_m"])


@dataclass(frozen=True)
class ReleaseShape:
    """Fig. 2: the shape of the release over the outer pit (eqs. 14-17) against the sine of
    the same peak and span."""

    peak_mm: float  #: largest release
    lambda_max_mm: float  #: eq. (14)
    centred: bool  #: the largest release is at the pit centre (within one sample)
    first_step: float  #: release one sample in from the pit edge, over lambda_max
    area_ratio: float  #: area under the release over the sine's
    rms_difference: float  #: RMS of release - sine, over lambda_max


def release_shape(bearing: BearingGeometry, width_mm: float, speed_rpm: float
                  ) -> ReleaseShape:
    """Measure the release curve of an outer pit ``width_mm`` wide at ``speed_rpm``."""
    curve = release_curve(bearing, width_mm, speed_rpm)
    lam = max_outer_release(width_mm, bearing.roller_diameter_mm)
    centre = int(np.argmax(curve.release_mm))
    peak = float(curve.release_mm.max())
    return ReleaseShape(
        peak_mm=peak, lambda_max_mm=lam,
        centred=abs(peak - lam) <= 1e-9 * lam and abs(centre - (curve.release_mm.size - 1) / 2)
        <= 1, first_step=float(curve.release_mm[1] / lam), area_ratio=curve.area_ratio,
        rms_difference=curve.rms_difference)


def design_p2p(ds: xr.Dataset) -> xr.DataArray:
    """The x2 peak-to-peak [m] of a design sweep over (rollers, contact_angle_deg)."""
    return ds["x2_p2p"].transpose("rollers", "contact_angle_deg")


def monotone_fraction(p2p: xr.DataArray) -> float:
    """Fraction of the roller counts for which p2p rises strictly with the contact angle."""
    return float(np.mean(np.all(np.diff(p2p.values, axis=1) > 0, axis=1)))


def spectra_over_speed(speeds_rpm: Sequence[float], points: Sequence[PointResult]
                       ) -> xr.Dataset:
    """A waterfall Dataset (``amplitude`` over ``speed_rpm``, ``frequency`` [m]) from the
    summaries of runs at ``speeds_rpm`` with the same window."""
    return xr.Dataset(
        {"amplitude": (("speed_rpm", "frequency"), np.stack([p.amplitude for p in points]))},
        coords={"speed_rpm": np.asarray(speeds_rpm, dtype=float),
                "frequency": points[0].frequency_hz})
