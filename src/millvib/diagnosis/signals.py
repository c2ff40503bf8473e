"""Reading a recording: CSV/TSV text, WAV, millvib NetCDF/zarr result files and ``.npy``.

Every reader returns a :class:`Recording` (samples, sampling rate and where each came from)
or raises :class:`~millvib.errors.MillvibError` with one line that names the file, the
column or flag, the value and what is allowed. The checks on the samples themselves (finite,
one-dimensional, enough of them) live in :func:`check_samples`, which the Python API uses too.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from millvib.errors import MillvibError

Array = NDArray[np.float64]

#: Physical quantities a recording may hold and their SI units.
QUANTITIES = {"acceleration": "m/s^2", "velocity": "m/s", "displacement": "m"}
#: Suffixes of each input format.
TEXT_SUFFIXES = (".csv", ".tsv", ".txt")
WAV_SUFFIXES = (".wav",)
RESULT_SUFFIXES = (".nc", ".zarr")
NPY_SUFFIXES = (".npy",)
ALL_SUFFIXES = TEXT_SUFFIXES + WAV_SUFFIXES + RESULT_SUFFIXES + NPY_SUFFIXES
#: Largest deviation of a time column from a uniform grid, as a fraction of the step.
TIME_GRID_TOLERANCE = 0.1
#: Fewest samples any analysis accepts.
MIN_SAMPLES = 64
_UNIT_QUANTITY = {"m/s^2": "acceleration", "m/s": "velocity", "m": "displacement"}


@dataclass(frozen=True)
class Recording:
    """One signal ready for analysis.

    ``values`` are in the units of ``quantity`` (after any ``--scale``); ``fs_source`` and
    ``source`` say where the sampling rate and the samples came from, for error messages.
    Result files of ``millvib simulate`` also carry their speed [r/min] and parameters, and
    only their steady window (from ``start_s`` on) is kept.
    """

    values: Array
    fs_hz: float
    source: str
    column: str
    fs_source: str
    quantity: str | None = None  #: known from the file (result files), else None
    speed_rpm: float | None = None
    parameters: dict[str, Any] | None = None
    start_s: float = 0.0
    notes: tuple[str, ...] = field(default=())


def check_fs(fs_hz: Any, what: str = "fs") -> float:
    """A sampling rate must be a positive finite number [Hz]."""
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError):
        raise MillvibError(f"{what} = {fs_hz!r}: must be a sampling rate in Hz") from None
    if not math.isfinite(fs) or fs <= 0:
        raise MillvibError(f"{what} = {fs_hz!r}: must be a positive finite sampling rate [Hz]")
    return fs


def check_samples(values: ArrayLike, what: str = "signal") -> Array:
    """The samples as a float array: one-dimensional, finite, at least :data:`MIN_SAMPLES`."""
    try:
        x = np.asarray(values, dtype=float)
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


def fs_from_time(t: Array, what: str) -> float:
    """Sampling rate of a time column [Hz], refusing one that is not a uniform grid."""
    if t.size < 2:
        raise MillvibError(f"{what}: fewer than 2 time values")
    if not np.all(np.isfinite(t)):
        raise MillvibError(f"{what}: holds missing or non-finite times")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0))
        raise MillvibError(f"{what}: time does not increase at row {i + 1} ({t[i]:g} -> "
                           f"{t[i + 1]:g} s); allowed: strictly increasing, uniform times")
    dt = (t[-1] - t[0]) / (t.size - 1)
    deviation = np.abs(t - (t[0] + dt * np.arange(t.size)))
    worst = int(np.argmax(deviation))
    if deviation[worst] > TIME_GRID_TOLERANCE * dt:
        raise MillvibError(
            f"{what}: not uniformly sampled (time {t[worst]:.9g} s is {deviation[worst] / dt:.2g}"
            f" steps off the uniform grid of step {dt:.6g} s); allowed: a uniform time column "
            f"(within {TIME_GRID_TOLERANCE:g} step; resample, or write times with more digits)")
    return 1.0 / dt


def _is_time(name: str) -> bool:
    return name.strip().lower().startswith("time")


def _text_header(path: Path) -> tuple[str, list[str]]:
    """Delimiter and column names of a CSV/TSV file."""
    try:
        with path.open(encoding="utf-8") as fh:
            header = fh.readline()
    except UnicodeDecodeError:
        raise MillvibError(f"{path}: not a text file (expected CSV/TSV)") from None
    delim = "\t" if ("\t" in header or path.suffix.lower() == ".tsv") else (
        ";" if ";" in header and "," not in header else ",")
    names = [n.strip().strip('"') for n in header.rstrip("\r\n").split(delim)]
    if not names or not any(names) or all(_looks_numeric(n) for n in names):
        raise MillvibError(f"{path}: first line must be a header naming the columns "
                           f"(e.g. time_s{delim}acceleration)")
    return delim, names


def read_text_column(path: str | os.PathLike[str], name: str, flag: str) -> Array:
    """The values of column ``name`` of a CSV/TSV file (e.g. a speed or tacho channel);
    ``flag`` names the option in error messages. Values are not checked here."""
    p = Path(path)
    if p.suffix.lower() not in TEXT_SUFFIXES:
        raise MillvibError(f"{flag} = {name!r}: allowed only with a CSV/TSV recording "
                           f"({', '.join(TEXT_SUFFIXES)}), not {p.suffix or p.name!r}")
    if not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    delim, names = _text_header(p)
    if name not in names:
        raise MillvibError(f"{flag} = {name!r}: no such column in {p}; allowed: one of "
                           f"{', '.join(names)}")
    try:
        with warnings.catch_warnings():
            # An empty data part warns ("input contained no data"); callers refuse it.
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(p, delimiter=delim, skiprows=1, usecols=[names.index(name)],
                              ndmin=1, dtype=float, encoding="utf-8")
    except ValueError as exc:
        detail = str(exc).split("\n")[0]
        raise MillvibError(f"{flag} = {name!r}: cannot read the numbers of that column of {p} "
                           f"({detail}); allowed: one number per row") from None
    return np.asarray(data, dtype=float)


def read_text(path: Path, column: str | None, fs_hz: float | None,
              skip: tuple[str, ...] = ()) -> Recording:
    """CSV (comma, or semicolon) or TSV (tab) with one header line; the default column is
    the first that is neither a time column nor named in ``skip``."""
    delim, names = _text_header(path)
    time_cols = [i for i, n in enumerate(names) if _is_time(n)]
    values_cols = [i for i, n in enumerate(names) if not _is_time(n) and n not in skip]
    if column is None:
        if not values_cols:
            raise MillvibError(f"{path}: no value column (only {', '.join(names)})")
        pick = values_cols[0]
    elif column in names:
        pick = names.index(column)
    else:
        raise MillvibError(f"--column = {column!r}: no such column in {path}; columns: "
                           f"{', '.join(names)}")
    wanted = [pick] + ([time_cols[0]] if time_cols and time_cols[0] != pick else [])
    try:
        with warnings.catch_warnings():
            # An empty data part warns ("input contained no data"); it is refused below.
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(path, delimiter=delim, skiprows=1, usecols=wanted, ndmin=2,
                              dtype=float, encoding="utf-8")
    except ValueError as exc:
        detail = str(exc).split("\n")[0]
        raise MillvibError(f"{path}: cannot read the numbers of column {names[pick]!r} "
                           f"({detail}); allowed: one number per row, NaN for none") from None
    x = data[:, 0]
    what = f"{path}, column {names[pick]!r}"
    if len(wanted) == 2:
        fs_file = fs_from_time(data[:, 1], f"{path}, time column {names[time_cols[0]]!r}")
        if fs_hz is not None and abs(fs_hz - fs_file) > 1e-3 * fs_file:
            raise MillvibError(f"--fs = {fs_hz:g}: contradicts the time column of {path} "
                               f"({fs_file:.6g} Hz); leave --fs out")
        return Recording(x, fs_file, what, names[pick],
                         f"sampling rate of the time column of {path}")
    if fs_hz is None:
        raise MillvibError(f"{path}: no time column (a column whose name starts with 'time'); "
                           f"give the sampling rate with --fs HZ")
    return Recording(x, fs_hz, what, names[pick], "--fs")


def _looks_numeric(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_wav(path: Path, column: str | None, scale: float) -> Recording:
    """A WAV file; integer samples are counts, multiplied by ``scale``. ``column`` is a
    channel number counted from 0."""
    import scipy.io.wavfile

    try:
        with warnings.catch_warnings():
            # Unknown metadata chunks only warn; the samples are read all the same.
            warnings.simplefilter("ignore", scipy.io.wavfile.WavFileWarning)
            rate, data = scipy.io.wavfile.read(path)
    except (ValueError, EOFError) as exc:
        raise MillvibError(f"{path}: not a readable WAV file ({exc})") from None
    channels = 1 if data.ndim == 1 else data.shape[1]
    channel = 0
    if column is not None:
        if not column.isdigit() or int(column) >= channels:
            raise MillvibError(f"--column = {column!r}: {path} has {channels} channel(s); "
                               f"allowed: 0..{channels - 1}")
        channel = int(column)
    x = (data if data.ndim == 1 else data[:, channel]).astype(float) * scale
    return Recording(x, float(rate), f"{path}, channel {channel}", f"channel {channel}",
                     f"sampling rate in the header of {path}")


def read_result(path: Path, column: str | None) -> Recording:
    """A ``millvib simulate`` result file: ``a2`` (or ``column``) over its steady window."""
    from millvib.io import read_dataset

    try:
        ds = read_dataset(path)
    except MillvibError:
        raise
    except (OSError, ValueError) as exc:
        raise MillvibError(f"{path}: not a millvib result file ({exc})") from None
    try:
        if "time" not in ds.dims:
            raise MillvibError(f"{path}: holds no time series (a sweep or an analysis?); "
                               f"allowed: a file written by 'millvib simulate --out'")
        name = "a2" if column is None else column
        series = [str(v) for v in ds.data_vars if ds[v].dims == ("time",)]
        if name not in series:
            raise MillvibError(f"--column = {name!r}: no such time series in {path}; "
                               f"allowed: {', '.join(series)}")
        t = np.asarray(ds["time"].values, dtype=float)
        fs = fs_from_time(t, f"{path}, time coordinate")
        start = float(ds.attrs.get("settle_s", 0.0))
        keep = t >= start - 0.5 / fs
        x = np.asarray(ds[name].values, dtype=float)[keep]
        units = str(ds[name].attrs.get("units", ""))
        quantity = _UNIT_QUANTITY.get(units)
        params = json.loads(ds.attrs["parameters_json"]) if "parameters_json" in ds.attrs else None
        speed = float(ds.attrs["operation.speed_rpm"]) if "operation.speed_rpm" in ds.attrs \
            else None
    finally:
        ds.close()
    notes = (f"steady window from {start:.4g} s (the settling part of the run is left out)",)
    return Recording(x, fs, f"{path}, variable {name!r}", name, f"time coordinate of {path}",
                     quantity=quantity, speed_rpm=speed, parameters=params, start_s=start,
                     notes=notes)


def read_npy(path: Path, column: str | None, fs_hz: float | None) -> Recording:
    """A ``.npy`` array: 1-D, or 2-D with ``column`` the column number (from 0)."""
    try:
        data = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise MillvibError(f"{path}: not a readable .npy array ({exc})") from None
    if fs_hz is None:
        raise MillvibError(f"{path}: a .npy file carries no sampling rate; give --fs HZ")
    if data.ndim == 2 and data.shape[1] > 1:
        col = 0 if column is None else (int(column) if column.isdigit() else -1)
        if not 0 <= col < data.shape[1]:
            raise MillvibError(f"--column = {column!r}: {path} has {data.shape[1]} columns; "
                               f"allowed: 0..{data.shape[1] - 1}")
        data = data[:, col]
        name = f"column {col}"
    else:
        if column not in (None, "0"):
            raise MillvibError(f"--column = {column!r}: {path} holds one signal; leave it out")
        name = "array"
    if not np.issubdtype(data.dtype, np.number):
        raise MillvibError(f"{path}: holds {data.dtype} values; allowed: numbers")
    return Recording(np.asarray(data, dtype=float), fs_hz, f"{path}", name, "--fs")


def read_recording(path: str | os.PathLike[str], column: str | None = None,
                   fs_hz: float | None = None, scale: float = 1.0,
                   skip_columns: tuple[str, ...] = ()) -> Recording:
    """Read a recording of any supported format (chosen by the suffix) and check its samples.

    ``fs_hz`` [Hz] is needed where the file has no time base (text without a time column,
    ``.npy``); ``scale`` multiplies the samples (counts -> physical units). ``skip_columns``
    are text columns never taken as the default signal column (a speed or tacho channel).
    """
    p = Path(path)
    if fs_hz is not None:
        fs_hz = check_fs(fs_hz, "--fs")
    if not math.isfinite(scale) or scale == 0:
        raise MillvibError(f"--scale = {scale:g}: must be a finite non-zero factor")
    suffix = p.suffix.lower()
    if suffix not in ALL_SUFFIXES:
        raise MillvibError(f"{p}: unknown format {suffix or '(no suffix)'!r}; allowed: "
                           f"{', '.join(ALL_SUFFIXES)}")
    if not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    if suffix in TEXT_SUFFIXES:
        rec = read_text(p, column, fs_hz, skip_columns)
    elif suffix in WAV_SUFFIXES:
        rec = read_wav(p, column, 1.0)
        if fs_hz is not None and abs(fs_hz - rec.fs_hz) > 1e-3 * rec.fs_hz:
            raise MillvibError(f"--fs = {fs_hz:g}: contradicts the WAV header of {p} "
                               f"({rec.fs_hz:g} Hz); leave --fs out")
    elif suffix in RESULT_SUFFIXES:
        rec = read_result(p, column)
        if fs_hz is not None and abs(fs_hz - rec.fs_hz) > 1e-3 * rec.fs_hz:
            raise MillvibError(f"--fs = {fs_hz:g}: contradicts the time coordinate of {p} "
                               f"({rec.fs_hz:.6g} Hz); leave --fs out")
    else:
        rec = read_npy(p, column, fs_hz)
    values = check_samples(rec.values, rec.source) * scale
    return Recording(values, rec.fs_hz, rec.source, rec.column, rec.fs_source, rec.quantity,
                     rec.speed_rpm, rec.parameters, rec.start_s, rec.notes)
