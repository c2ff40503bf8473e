"""Reading a recording: CSV/TSV text, WAV, MATLAB ``.mat``, NetCDF/zarr (millvib's result
files, or a series of another file) and ``.npy``.

Every reader returns a :class:`Recording` (samples in SI units, sampling rate and where each
came from) or raises :class:`~millvib.errors.MillvibError` with one line that names the file,
the column or flag, the value and what is allowed. Before any samples are read, a reader
checks that the path is a regular file and estimates the number of samples from the header
(or the file size) against ``max_samples`` (:data:`MAX_SAMPLES` by default). The samples are
then checked (:func:`check_samples`: finite, one channel, enough of them; a dead channel is
refused), scaled (``scale``, then ``units``) and checked again for overflow.

Modules: :mod:`.core` (the checks), :mod:`.units`, :mod:`.text`, :mod:`.wav`, :mod:`.mat`,
:mod:`.arrays` (``.npy``), :mod:`.datasets` (NetCDF, zarr), :mod:`.formats` (the one table
of formats: suffix -> reader).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from millvib.diagnosis.readers.core import (
    MAX_SAMPLES,
    MIN_SAMPLES,
    QUANTITIES,
    TIME_GRID_TOLERANCE,
    Array,
    Recording,
    check_fs,
    check_live,
    check_max_samples,
    check_samples,
    check_scaled,
    fs_from_time,
)
from millvib.diagnosis.readers.formats import READERS, Request
from millvib.diagnosis.readers.text import (
    check_channel_format,
    read_text_column,
)
from millvib.diagnosis.readers.units import UNITS, check_quantity, resolve_units
from millvib.errors import MillvibError, Names, ParameterError

#: Suffixes of every input format (the keys of :data:`.formats.READERS`, in its order).
ALL_SUFFIXES = tuple(READERS)

__all__ = ["ALL_SUFFIXES", "MAX_SAMPLES", "MIN_SAMPLES",
           "QUANTITIES", "TIME_GRID_TOLERANCE", "UNITS", "Array", "Recording",
           "array_recording", "check_channel_format", "check_fs", "check_live",
           "check_samples", "fs_from_time", "read_recording", "read_text_column",
           "resolve_units"]


def _check_scale(scale: Any, flag: str) -> float | None:
    if scale is None:
        return None
    if isinstance(scale, bool) or not isinstance(scale, int | float | np.integer | np.floating):
        raise ParameterError(f"{flag} = {scale!r}: must be a number (the factor from file "
                             "values to the units)", "scale")
    s = float(scale)
    if not math.isfinite(s) or s == 0:
        raise ParameterError(f"{flag} = {s:g}: must be a finite non-zero factor", "scale")
    return s


def _scaled(rec: Recording, raw: Array, scale: float | None, units: str | None,
            quantity: str | None, nm: Names) -> Recording:
    """The checked samples times ``scale`` and the SI factor of ``units``."""
    check_live(raw, rec.source)
    factor, notes = 1.0, list(rec.notes)
    q = rec.quantity
    given = []
    if scale is not None:
        factor *= scale
        given.append(f"{nm['scale']} = {scale:g}")
    if units is not None:
        q, to_si = resolve_units(units, nm["units"])
        factor *= to_si
        given.append(f"{nm['units']} = {units}")
        if to_si != 1.0:
            notes.append(f"values in {units} converted to {QUANTITIES[q]} (x {to_si:.6g})")
    x = check_scaled(raw, factor, rec.source, " with ".join(given)) if given else raw
    return Recording(x, rec.fs_hz, rec.source, rec.column, rec.fs_source,
                     q if q is not None else quantity, rec.speed_rpm, rec.parameters,
                     rec.start_s, tuple(notes))


def _counts(p: Path, what: str, nm: Names) -> MillvibError:
    cli = nm["scale"].startswith("-")
    example = (f"{nm['scale']} 0.0001 {nm['units']} g" if cli
               else f"{nm['scale']}=0.0001, {nm['units']}='g'")
    return MillvibError(
        f"{p}: holds {what}, not physical values; give {nm['scale']} FACTOR (counts x "
        f"FACTOR, in m/s^2 or in the {nm['units']} given; e.g. {example}: 0.1 mg per count) "
        f"or {nm['units']} UNIT alone (when one count is one UNIT)")


def read_recording(path: str | os.PathLike[str], column: str | None = None,
                   fs_hz: float | None = None, scale: float | None = None,
                   skip_columns: tuple[str, ...] = (), *, units: str | None = None,
                   quantity: str | None = None, max_samples: float | None = None,
                   names: Mapping[str, str] | None = None) -> Recording:
    """Read a recording of any supported format (chosen by the suffix) and check it.

    ``fs_hz`` [Hz] is needed where the file has no time base (text without a time column,
    ``.npy``, ``.mat`` without an ``fs`` variable). ``scale`` multiplies the file's values
    (counts -> units); ``units`` (a key of :data:`~millvib.diagnosis.readers.units.UNITS`:
    ``g``, ``m/s2``, ``mm/s``, ``in/s``, ``um``, ``mil``, ...) says what the scaled values are
    and so the quantity; the recording's values are in SI units. A ``quantity`` given beside
    ``units`` must agree with them. Integer samples (WAV PCM, integer ``.npy`` or ``.mat``)
    are counts and need ``scale`` or ``units``. ``skip_columns`` are text columns never taken
    as the default signal column (a speed or tacho channel; they also let a ``millvib runup``
    file be read). ``max_samples`` bounds the channel's length (:data:`MAX_SAMPLES`).
    ``names`` maps an argument's key (``fs``, ``column``, ``scale``, ``units``,
    ``quantity``, ``max_samples``) to the name its errors give it (default: the key).
    """
    nm = Names(names)
    p = Path(path)
    if fs_hz is not None:
        fs_hz = check_fs(fs_hz, nm["fs"])
    s = _check_scale(scale, nm["scale"])
    if units is not None:
        resolve_units(units, nm["units"])
    check_quantity(quantity, units, nm)
    limit = MAX_SAMPLES if max_samples is None else check_max_samples(max_samples,
                                                                        nm["max_samples"])
    if isinstance(column, int | np.integer) and not isinstance(column, bool):
        column = str(int(column))  # a channel or column number given as a number
    if column is not None and not isinstance(column, str):
        raise ParameterError(f"{nm['column']} = {column!r}: must be a name, or a channel or "
                             "column number", "column")
    suffix = p.suffix.lower()
    if suffix not in ALL_SUFFIXES:
        raise MillvibError(f"{p}: unknown format {suffix or '(no suffix)'!r}; allowed: "
                           f"{', '.join(ALL_SUFFIXES)}")
    if suffix != ".zarr" and not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    request = Request(p, column, fs_hz, skip_columns, limit, nm, units)
    rec, counts = READERS[suffix].read(request)
    if counts and s is None and units is None:
        raise _counts(p, counts, nm)
    raw = check_samples(rec.values, rec.source)
    return _scaled(rec, raw, s, units, quantity, nm)


def array_recording(signal: ArrayLike, fs: Any, *, scale: float | None = None,
                    units: str | None = None, quantity: str | None = None,
                    names: Mapping[str, str] | None = None) -> Recording:
    """A :class:`Recording` of samples given as an array (the Python API), checked, scaled
    and converted as :func:`read_recording` does for a file."""
    nm = Names(names)
    s = _check_scale(scale, nm["scale"])
    if units is not None:
        resolve_units(units, nm["units"])
    check_quantity(quantity, units, nm)
    kind = np.asarray(signal).dtype.kind if not isinstance(signal, list | tuple) else "f"
    raw = check_samples(signal, "signal")
    rec = Recording(raw, check_fs(fs, nm["fs"]), "signal", "signal", nm["fs"])
    if kind in "iu" and s is None and units is None:
        raise MillvibError(f"signal: holds integer counts ({np.asarray(signal).dtype}); give "
                           f"{nm['units']}=UNIT (what one count is) or {nm['scale']}=FACTOR")
    return _scaled(rec, raw, s, units, quantity, nm)
