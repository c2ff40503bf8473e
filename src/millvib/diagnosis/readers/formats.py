"""The recording formats in one table: suffix -> reader (:data:`READERS`).

Each reader takes a :class:`Request` and returns the recording as read (samples not yet
checked nor scaled) and, when its samples are integer counts, what they are (``""``
otherwise); :func:`millvib.diagnosis.readers.read_recording` does the rest. A new format is
one row of :data:`FORMATS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from millvib.diagnosis.readers.arrays import NPY_SUFFIXES, read_npy
from millvib.diagnosis.readers.core import QUANTITIES, Recording, check_fs_agrees
from millvib.diagnosis.readers.datasets import RESULT_SUFFIXES, read_result
from millvib.diagnosis.readers.mat import MAT_SUFFIXES, read_mat
from millvib.diagnosis.readers.text import TEXT_SUFFIXES, read_text
from millvib.diagnosis.readers.wav import WAV_SUFFIXES, read_wav
from millvib.errors import Names, ParameterError


@dataclass(frozen=True)
class Request:
    """What :func:`~millvib.diagnosis.readers.read_recording` was asked, checked."""

    path: Path
    column: str | None
    fs_hz: float | None
    skip_columns: tuple[str, ...]
    max_samples: int
    names: Names
    units: str | None


#: A reader: the recording as read, and what its samples are if integer counts ("" if not).
Reader = Callable[[Request], tuple[Recording, str]]


@dataclass(frozen=True)
class Format:
    """One recording format: its name, its suffixes (lower case) and its reader."""

    name: str
    suffixes: tuple[str, ...]
    read: Reader


def _text(r: Request) -> tuple[Recording, str]:
    return read_text(r.path, r.column, r.fs_hz, r.skip_columns, r.max_samples, r.names), ""


def _wav(r: Request) -> tuple[Recording, str]:
    rec, hdr = read_wav(r.path, r.column, r.max_samples, r.names)
    check_fs_agrees(r.fs_hz, rec.fs_hz, r.names["fs"], f"the WAV header of {r.path}")
    return rec, f"{hdr.bits}-bit integer counts" if hdr.integer else ""


def _mat(r: Request) -> tuple[Recording, str]:
    rec, integer = read_mat(r.path, r.column, r.fs_hz, r.max_samples, r.names)
    return rec, f"integer counts in variable {rec.column!r}" if integer else ""


def _result(r: Request) -> tuple[Recording, str]:
    rec = read_result(r.path, r.column, r.fs_hz, r.skip_columns, r.max_samples, r.names)
    if r.units is not None and rec.parameters is not None:
        nm = r.names
        raise ParameterError(f"{nm['units']} = {r.units!r}: {r.path} is a millvib result "
                             f"file and carries its own units "
                             f"({QUANTITIES.get(rec.quantity or '', '?')}); leave "
                             f"{nm['units']} out", "units")
    return rec, ""


def _npy(r: Request) -> tuple[Recording, str]:
    rec, integer = read_npy(r.path, r.column, r.fs_hz, r.max_samples, r.names)
    return rec, "integer counts" if integer else ""


#: Every recording format, in the order messages list their suffixes.
FORMATS: tuple[Format, ...] = (
    Format("text (CSV, TSV)", TEXT_SUFFIXES, _text),
    Format("WAV", WAV_SUFFIXES, _wav),
    Format("MATLAB", MAT_SUFFIXES, _mat),
    Format("NetCDF or zarr (a millvib result file, or a series of another file)",
           RESULT_SUFFIXES, _result),
    Format("NumPy", NPY_SUFFIXES, _npy),
)
#: The reader of each suffix (lower case).
READERS: dict[str, Format] = {s: f for f in FORMATS for s in f.suffixes}
