"""What every reader shares: the :class:`Recording`, the checks on samples and sampling
rates, the size limit, and the file checks made before anything is read."""

from __future__ import annotations

import math
import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from millvib.errors import MillvibError, ParameterError

Array = NDArray[np.float64]

#: Physical quantities a recording may hold and their SI units.
QUANTITIES = {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m"}
#: Largest deviation of a time column from a uniform grid, as a fraction of the step.
TIME_GRID_TOLERANCE = 0.1
#: Fewest samples any analysis accepts.
MIN_SAMPLES = 64
#: Default largest number of samples of one channel a reader accepts (about 16 minutes at
#: 51.2 kHz; the analysis then needs a few GiB). ``max_samples`` / ``--max-samples`` raises it.
MAX_SAMPLES = 50_000_000
#: A constant channel: the spread of the samples below this fraction of their magnitude.
DEAD_RELATIVE = 1e-12


@dataclass(frozen=True)
class Recording:
    """One signal ready for analysis.

    ``values`` are in the SI units of ``quantity`` (after ``--scale`` and ``--units``);
    ``fs_source`` and ``source`` say where the sampling rate and the samples came from, for
    error messages. ``quantity`` is known from the file (result files) or from the units
    given, else None. ``speed_rpm`` [r/min] comes from the file where it carries one (a
    simulate file, a MATLAB variable ending in ``RPM``); ``bandwidth_hz`` [Hz] where it states
    its faithful band (a millvib file). Result files of ``millvib simulate``
    also carry their parameters, and only their steady window (from ``start_s`` on) is kept.
    """

    values: Array
    fs_hz: float
    source: str
    column: str
    fs_source: str
    quantity: str | None = None
    speed_rpm: float | None = None
    parameters: dict[str, Any] | None = None
    start_s: float = 0.0
    notes: tuple[str, ...] = field(default=())
    #: the faithful band [Hz] the file states (a millvib file's ``bandwidth_hz``), else None
    bandwidth_hz: float | None = None


def check_fs(fs_hz: Any, what: str = "fs") -> float:
    """A sampling rate must be a positive finite number [Hz]."""
    if isinstance(fs_hz, bool | str | bytes):
        raise ParameterError(f"{what} = {fs_hz!r}: must be a sampling rate in Hz (a number)",
                             "fs")
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError):
        raise ParameterError(f"{what} = {fs_hz!r}: must be a sampling rate in Hz",
                             "fs") from None
    if not math.isfinite(fs) or fs <= 0:
        raise ParameterError(f"{what} = {fs_hz!r}: must be a positive finite sampling rate "
                             "[Hz]", "fs")
    return fs


def check_max_samples(max_samples: Any, what: str = "max_samples") -> int:
    """The size limit: a whole number >= :data:`MIN_SAMPLES`."""
    if isinstance(max_samples, bool) or not isinstance(max_samples, int | np.integer):
        if not (isinstance(max_samples, float | np.floating) and float(max_samples).is_integer()):
            raise ParameterError(f"{what} = {max_samples!r}: allowed a whole number of samples "
                               f">= {MIN_SAMPLES}", "max_samples")
    n = int(max_samples)
    if n < MIN_SAMPLES:
        raise ParameterError(f"{what} = {max_samples!r}: allowed a whole number of samples "
                           f">= {MIN_SAMPLES}", "max_samples")
    return n


def check_samples(values: ArrayLike, what: str = "signal") -> Array:
    """The samples as a float array: one-dimensional, real, finite, at least
    :data:`MIN_SAMPLES`."""
    arr = np.asarray(values)
    if np.iscomplexobj(arr):
        raise MillvibError(f"{what}: holds complex numbers ({arr.dtype}); a vibration signal "
                           f"is real: give its real part (or magnitude) yourself")
    try:
        x = np.asarray(arr, dtype=float)
    except (TypeError, ValueError):
        raise MillvibError(f"{what}: samples must be numbers") from None
    if x.ndim == 2 and 1 in x.shape:
        x = x.ravel()
    if x.ndim != 1:
        raise MillvibError(f"{what}: has shape {x.shape}; allowed: one channel (a 1-D array)")
    bad = ~np.isfinite(x)
    if bad.any():
        first = int(np.argmax(bad))
        kind = "NaN" if np.isnan(x[first]) else "infinite"
        raise MillvibError(f"{what}: {int(bad.sum())} {kind} or missing samples (first at sample "
                           f"{first}); allowed: finite numbers only")
    if x.size < MIN_SAMPLES:
        raise MillvibError(f"{what}: {x.size} samples; at least {MIN_SAMPLES} needed")
    return x


def check_live(x: Array, what: str) -> None:
    """Refuse a dead channel: every sample equal (or within :data:`DEAD_RELATIVE` of their
    magnitude), as a disconnected sensor or an unused channel gives. There is no signal to
    diagnose in it, which is not the same as a healthy bearing."""
    lo, hi = float(np.min(x)), float(np.max(x))
    if hi - lo <= DEAD_RELATIVE * max(abs(lo), abs(hi)) or hi == lo:
        level = f"{lo:g}" if hi == lo else f"{lo:g} to {hi:g}"
        raise MillvibError(f"{what}: no signal: all {x.size} samples are {level} (a dead or "
                           f"disconnected channel?); a constant holds no vibration to diagnose")


def check_scaled(raw: Array, factor: float, what: str, flag: str) -> Array:
    """``raw * factor``, refusing a factor that makes samples overflow to infinity or
    underflow to zero."""
    with np.errstate(over="ignore", under="ignore"):
        x = raw * factor
    if not np.all(np.isfinite(x)):
        top = float(np.max(np.abs(raw)))
        raise MillvibError(f"{flag}: makes samples of {what} infinite (largest |value| "
                           f"{top:g} x {factor:g} overflows a double); allowed: a factor that "
                           f"keeps them below {np.finfo(float).max:.3g}")
    if np.any(raw != 0) and not np.any(x != 0):
        raise MillvibError(f"{flag}: makes every sample of {what} zero (x {factor:g} "
                           f"underflows a double); allowed: a larger factor")
    return x


def fs_from_time(t: Array, what: str) -> float:
    """Sampling rate of a time column [Hz] (times in s), refusing one that is not a
    uniform grid."""
    if t.size < 2:
        raise MillvibError(f"{what}: fewer than 2 time values")
    if not np.all(np.isfinite(t)):
        raise MillvibError(f"{what}: holds missing or non-finite times")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise MillvibError(f"{what}: time does not increase at row {i + 1} ({t[i]:g} -> "
                           f"{t[i + 1]:g}); allowed: strictly increasing, uniform times")
    dt = (t[-1] - t[0]) / (t.size - 1)
    deviation = np.abs(t - (t[0] + dt * np.arange(t.size)))
    worst = int(np.argmax(deviation))
    if deviation[worst] > TIME_GRID_TOLERANCE * dt:
        raise MillvibError(
            f"{what}: not uniformly sampled (time {t[worst]:.9g} s is {deviation[worst] / dt:.2g}"
            f" steps off the uniform grid of step {dt:.6g} s); allowed: a uniform time column "
            f"(within {TIME_GRID_TOLERANCE:g} step; resample, or write times with more digits)")
    return 1.0 / dt


#: A sampling rate given beside the file's own may differ from it by this fraction.
FS_AGREEMENT = 1e-3


def check_fs_agrees(fs_hz: float | None, fs_file: float, flag: str, where: str) -> None:
    """Refuse a sampling rate given as ``flag`` that contradicts the one the file carries in
    ``where`` (its time base, header or variable) [Hz]; None (not given) passes."""
    if fs_hz is not None and abs(fs_hz - fs_file) > FS_AGREEMENT * fs_file:
        raise ParameterError(f"{flag} = {fs_hz:g}: contradicts {where} ({fs_file:.6g} Hz); "
                             f"leave {flag} out", "fs")


def check_file(p: Path) -> None:
    """The path names an existing regular file (not a device such as /dev/zero, a pipe or
    a folder, which could be read without end)."""
    if not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    try:
        mode = p.stat().st_mode
    except OSError as exc:
        raise MillvibError(f"{p}: cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else (
            "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
            "a pipe" if stat.S_ISFIFO(mode) else "not a regular file")
        raise MillvibError(f"{p}: is {kind}, not a recording file; allowed: a regular file")
    if not os.access(p, os.R_OK):
        raise MillvibError(f"{p}: is not readable (permission denied)")


def check_count(n: float, max_samples: int, what: str, flag: str = "max_samples") -> None:
    """Refuse, before reading it, a channel of about ``n`` samples beyond the limit."""
    if n > max_samples:
        shown = f"{n:.0f}" if n < 1e6 else f"{n:.3g}"
        raise MillvibError(f"{what}: about {shown} samples, more than the limit of "
                           f"{max_samples:.3g} ({flag}; each sample costs tens of bytes in the "
                           f"analysis); cut the recording, or raise {flag} if the memory is "
                           f"there")


def looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
