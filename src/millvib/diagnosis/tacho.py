"""The roll speed of a run-up at every sample: a speed channel checked
(:func:`check_speed`), or derived from a tacho pulse channel (:func:`speed_from_tacho`),
whose pulses per revolution the vibration can contradict (:func:`tacho_speed_warning`)."""

from __future__ import annotations

import warnings

import numpy as np
import scipy.integrate
from numpy.typing import ArrayLike, NDArray

from millvib.analysis import orders as od
from millvib.diagnosis.signals import check_fs
from millvib.errors import MillvibError, MillvibWarning, ParameterError

Array = NDArray[np.float64]

#: Fewest tacho pulses from which a speed can be derived.
MIN_PULSES = 3


def check_speed(speed_rpm: ArrayLike, n_samples: int, what: str = "speed_rpm") -> Array:
    """A roll speed per sample [r/min]: finite, positive, one per signal sample."""
    try:
        s = np.asarray(speed_rpm, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"{what}: must be numbers (roll speed [r/min])", "speed_rpm") from None
    if s.size != n_samples:
        raise ParameterError(f"{what}: {s.size} values for {n_samples} samples; allowed: one "
                             "speed per sample", "speed_rpm")
    bad = ~np.isfinite(s) | (s <= 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise ParameterError(f"{what}: value {s[i]:g} at row {i + 1} ({int(bad.sum())} such); "
                             "allowed: positive finite roll speeds [r/min]", "speed_rpm")
    if s.size >= GLITCH_WINDOW:
        import scipy.ndimage

        local = scipy.ndimage.median_filter(s, size=GLITCH_WINDOW, mode="nearest")
        jump = np.abs(s - local) > GLITCH_FRACTION * local
        if jump.any():
            i = int(np.argmax(jump))
            raise ParameterError(
                  f"{what}: value {s[i]:g} at row {i + 1} stands apart from its neighbours "
                  f"(about {local[i]:.4g}; {int(jump.sum())} such rows): a glitch in the speed "
                  f"channel? allowed: a speed that changes by less than "
                  f"{100 * GLITCH_FRACTION:g} % from one sample to the next", "speed_rpm")
    return s


#: A speed sample further than this fraction from the median of the :data:`GLITCH_WINDOW`
#: samples around it is refused as a glitch of the speed channel.
GLITCH_FRACTION = 0.5
GLITCH_WINDOW = 5


#: A vibration line at order 1/m (m = 2..4) of the tacho's speed, stronger than the line at
#: order 1 and this many times the median of the order spectrum, makes
#: :func:`speed_from_tacho` warn that the tacho may give m pulses per revolution.
TACHO_SUBORDER_FLOOR_RATIO = 10.0


def tacho_speed_warning(signal: ArrayLike, fs_hz: float, speed_rpm: Array,
                        pulses_per_rev: int, what: str = "tacho") -> str | None:
    """A line (or None) when the vibration ``signal`` contradicts a tacho speed: its shaft
    line, resampled to the tacho's angle, sits at order 1/m (m = 2..4) rather than at 1 (the
    speed from the tacho is m times the shaft's: m times as many pulses per revolution as
    ``pulses_per_rev``), the line at 1/m being stronger than that at 1 and
    :data:`TACHO_SUBORDER_FLOOR_RATIO` times the spectrum's median."""
    x = np.asarray(signal, dtype=float).ravel()
    if x.size != speed_rpm.size or x.size < 16 or not np.all(np.isfinite(x)):
        return None
    t = np.arange(x.size) / float(fs_hz)
    angle = scipy.integrate.cumulative_trapezoid(2 * np.pi * speed_rpm / 60.0, t, initial=0.0)
    n_rev = float(angle[-1] / (2 * np.pi))
    if n_rev < 8.0 or 6.0 * float(speed_rpm.max()) / 60.0 > 0.45 * float(fs_hz):
        return None
    ax, amp = od.order_spectrum(od.resample_to_angle(x - x.mean(), t, angle, 5.0),
                                max_order=5.0)
    floor = float(np.median(amp[ax > 0.1]))
    cell = 2.0 / n_rev

    def line(order: float) -> float:
        near = (ax >= order - cell) & (ax <= order + cell)
        return float(amp[near].max()) if near.any() else 0.0

    one = line(1.0)
    for m in (2, 3, 4):
        sub = line(1.0 / m)
        if sub > one and sub > TACHO_SUBORDER_FLOOR_RATIO * floor:
            return (f"{what}: the vibration's shaft line is at order 1/{m} of the speed from "
                    f"the tacho ({sub / max(one, 1e-300):.3g} times the line at order 1): the "
                    f"tacho may give {m * pulses_per_rev} pulses per revolution, not "
                    f"{pulses_per_rev}, and the speed then is {m} times too high")
    return None


def speed_from_tacho(pulse: ArrayLike, fs_hz: float, pulses_per_rev: int = 1,
                     what: str = "tacho", signal: ArrayLike | None = None) -> Array:
    """Roll speed at every sample [r/min] from a pulse signal of ``pulses_per_rev`` pulses
    per revolution sampled at ``fs_hz`` [Hz]: rising crossings of half the pulse height
    (midway between the signal's minimum and maximum), located between samples by linear
    interpolation; the speed 60 / (pulses_per_rev * interval) is placed at the middle of each
    interval and interpolated linearly to every sample (the first and last segments extended
    linearly to the ends, held where that would not be positive). For a linear ramp the
    interval mean is the exact speed at its middle, so a ramp comes out exact. With the
    vibration ``signal`` (same samples), a :class:`~millvib.errors.MillvibWarning` says when
    its shaft line contradicts ``pulses_per_rev`` (:func:`tacho_speed_warning`)."""
    fs = check_fs(fs_hz, "fs")
    if isinstance(pulses_per_rev, bool) or not isinstance(pulses_per_rev, int) \
            or pulses_per_rev < 1:
        raise MillvibError(f"pulses_per_rev = {pulses_per_rev!r}: allowed a whole number >= 1")
    x = np.asarray(pulse, dtype=float).ravel()
    if x.size < 2 or not np.all(np.isfinite(x)):
        raise MillvibError(f"{what}: allowed finite pulse values only (at least 2 samples)")
    lo, hi = float(x.min()), float(x.max())
    level = 0.5 * (lo + hi)
    i = np.flatnonzero((x[:-1] < level) & (x[1:] >= level)) if hi > lo else np.array([], int)
    if i.size < MIN_PULSES:
        raise MillvibError(f"{what}: {i.size} pulse(s) found (rising crossings of half height "
                           f"{level:g}); allowed: a pulse signal with at least {MIN_PULSES} pulses")
    frac = (level - x[i]) / (x[i + 1] - x[i])
    t_edge = (i + frac) / fs
    interval = np.diff(t_edge)
    speed = 60.0 / (pulses_per_rev * interval)
    t_mid = 0.5 * (t_edge[1:] + t_edge[:-1])
    t = np.arange(x.size) / fs
    out = np.interp(t, t_mid, speed)
    if speed.size >= 2:  # beyond the first and last middles: the end segments extended
        for end, (a, b) in ((t < t_mid[0], (0, 1)), (t > t_mid[-1], (-2, -1))):
            slope = (speed[b] - speed[a]) / (t_mid[b] - t_mid[a])
            ref = 0 if a == 0 else -1
            ext = speed[ref] + slope * (t[end] - t_mid[ref])
            out[end] = np.where(ext > 0, ext, speed[ref])
    out = np.asarray(out, dtype=float)
    if signal is not None:
        text = tacho_speed_warning(signal, fs, out, pulses_per_rev, what)
        if text is not None:
            warnings.warn(text, MillvibWarning, stacklevel=2)
    return out


__all__ = ["GLITCH_FRACTION", "GLITCH_WINDOW", "MIN_PULSES", "TACHO_SUBORDER_FLOOR_RATIO",
           "check_speed", "speed_from_tacho", "tacho_speed_warning"]
