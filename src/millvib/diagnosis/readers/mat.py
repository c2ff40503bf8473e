"""MATLAB ``.mat`` files: levels 4 and 5 (up to v7) through :func:`scipy.io.loadmat`, v7.3
(HDF5) through h5py. Only the variables' names, shapes and classes are read before the one
signal is chosen and its size checked.

- ``--column`` names the variable; by default the one whose name ends in ``_DE_time`` (the
  drive-end channel of the Case Western Reserve University bearing data), else the only
  numeric vector. Several candidates are refused, naming them.
- A numeric scalar whose name ends in ``RPM`` gives the speed [r/min] when none is given.
- A MAT file has no sampling rate of its own: ``--fs``, or a numeric scalar named ``fs``,
  ``Fs``, ``sr``, ``fs_hz``, ``sampling_rate`` or ``sample_rate`` [Hz].
- MATLAB stores arrays column-major; a v7.3 dataset's shape is the reverse of MATLAB's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from millvib.diagnosis.readers.core import Recording, check_count, check_file, check_fs_agrees
from millvib.errors import MillvibError, ParameterError

MAT_SUFFIXES = (".mat",)
#: Names of a scalar sampling rate [Hz], compared without case.
FS_NAMES = ("fs", "sr", "fs_hz", "sampling_rate", "sample_rate", "samplerate", "srate")
_NUMERIC = {"double", "single", "int8", "uint8", "int16", "uint16", "int32", "uint32",
            "int64", "uint64"}
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


@dataclass(frozen=True)
class Variable:
    name: str
    shape: tuple[int, ...]  #: MATLAB's shape
    mclass: str

    @property
    def numeric(self) -> bool:
        return self.mclass in _NUMERIC

    @property
    def vector(self) -> bool:
        return self.numeric and len(self.shape) <= 2 and sum(d > 1 for d in self.shape) == 1

    @property
    def scalar(self) -> bool:
        return self.numeric and int(np.prod(self.shape)) == 1

    def describe(self) -> str:
        return f"{self.name} ({'x'.join(str(d) for d in self.shape)} {self.mclass})"


def _is_v73(path: Path) -> bool:
    with path.open("rb") as fh:
        head = fh.read(1032)
    return any(head[k:k + 8] == _HDF5_SIGNATURE for k in (0, 512, 1024))


def _bad(path: Path, why: str) -> MillvibError:
    return MillvibError(f"{path}: not a readable MATLAB file ({why}); allowed: a .mat file "
                        "saved by MATLAB or scipy.io.savemat (v4, v5/v7 or v7.3)")


class _V5:
    def __init__(self, path: Path) -> None:
        import scipy.io

        self.path = path
        try:
            listing = scipy.io.whosmat(path)
        except Exception as exc:  # scipy raises many kinds on a file that is not MAT
            raise _bad(path, str(exc).split("\n")[0][:120] or type(exc).__name__) from None
        self.variables = [Variable(n, tuple(int(d) for d in s), c) for n, s, c in listing]

    def load(self, names: list[str]) -> dict[str, np.ndarray]:
        import scipy.io

        try:
            got = scipy.io.loadmat(self.path, variable_names=names)
        except Exception as exc:  # a damaged or cut file
            raise _bad(self.path, str(exc).split("\n")[0][:120] or type(exc).__name__) \
                from None
        return {k: np.asarray(got[k]) for k in names if k in got}

    def close(self) -> None:
        pass


class _V73:
    def __init__(self, path: Path) -> None:
        import h5py

        self.path = path
        try:
            self.file = h5py.File(path, "r")
        except OSError as exc:
            raise _bad(path, f"HDF5 that cannot be opened: {exc}") from None
        self.variables: list[Variable] = []
        for name, obj in self.file.items():
            if not isinstance(obj, h5py.Dataset) or name.startswith("#"):
                continue
            mclass = obj.attrs.get("MATLAB_class", b"")
            mclass = mclass.decode() if isinstance(mclass, bytes) else str(mclass)
            if not mclass:
                kind = obj.dtype.kind
                mclass = (("double" if obj.dtype.itemsize == 8 else "single") if kind == "f"
                          else f"{'u' if kind == 'u' else ''}int{8 * obj.dtype.itemsize}"
                          if kind in "iu" else str(obj.dtype))
            if obj.dtype.names and set(obj.dtype.names) >= {"real", "imag"}:
                mclass = f"complex {mclass}"
            self.variables.append(Variable(name, tuple(reversed(obj.shape)), mclass))

    def load(self, names: list[str]) -> dict[str, np.ndarray]:
        try:
            return {n: np.asarray(self.file[n][()]).T for n in names}
        except (OSError, KeyError) as exc:
            raise _bad(self.path, f"cannot read {names}: {exc}") from None

    def close(self) -> None:
        self.file.close()


def _pick(path: Path, variables: list[Variable], column: str | None, flag: str) -> Variable:
    by_name = {v.name: v for v in variables}
    listing = ", ".join(v.describe() for v in variables) or "none"
    if column is not None:
        if column not in by_name:
            raise ParameterError(f"{flag} = {column!r}: no such variable in {path}; variables: "
                                 f"{listing}", "column")
        v = by_name[column]
        if v.mclass.startswith("complex"):
            raise ParameterError(f"{flag} = {column!r}: holds complex numbers; a vibration "
                                 "signal is real", "column")
        if not v.vector:
            raise ParameterError(f"{flag} = {column!r}: {v.describe()} is not a numeric "
                                 f"vector (one channel); variables: {listing}", "column")
        return v
    de = [v for v in variables if v.name.endswith("_DE_time") and v.vector]
    if len(de) == 1:
        return de[0]
    candidates = de or [v for v in variables if v.vector]
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        raise MillvibError(f"{path}: holds no numeric vector (one channel of samples); "
                           f"variables: {listing}")
    raise MillvibError(f"{path}: holds several signals: "
                       f"{', '.join(v.describe() for v in candidates)}; pick one with {flag} "
                       "NAME")


def _speed_variable(variables: list[Variable], signal: Variable) -> Variable | None:
    rpm = [v for v in variables if v.name.lower().endswith("rpm") and v.scalar]
    if len(rpm) == 1:
        return rpm[0]
    prefix = signal.name.split("_")[0]
    same = [v for v in rpm if v.name.startswith(prefix)]
    return same[0] if len(same) == 1 else None


def read_mat(path: Path, column: str | None, fs_hz: float | None, max_samples: int,
             names: dict[str, str]) -> tuple[Recording, bool]:
    """One variable of a MAT file, with the speed and sampling rate it carries. Returns the
    recording and whether its values are integers (counts)."""
    from millvib.diagnosis.readers.core import check_fs

    check_file(path)
    fs_flag, col_flag = names.get("fs", "fs"), names.get("column", "column")
    reader: Any = _V73(path) if _is_v73(path) else _V5(path)
    try:
        v = _pick(path, reader.variables, column, col_flag)
        check_count(int(np.prod(v.shape)), max_samples, f"{path}, variable {v.name!r}",
                    names.get("max_samples", "max_samples"))
        speed_var = _speed_variable(reader.variables, v)
        fs_vars = [w for w in reader.variables if w.name.lower() in FS_NAMES and w.scalar]
        wanted = [v.name] + ([speed_var.name] if speed_var else []) + \
            [w.name for w in fs_vars[:1]]
        loaded = reader.load(wanted)
    finally:
        reader.close()
    data = loaded[v.name]
    if np.iscomplexobj(data) or data.dtype.names:
        raise MillvibError(f"{path}, variable {v.name!r}: holds complex numbers; a vibration "
                           "signal is real")
    integer = data.dtype.kind in "iu"
    values = np.asarray(data, dtype=float).reshape(-1)
    notes: list[str] = []
    speed = None
    if speed_var is not None and speed_var.name in loaded:
        s = float(np.asarray(loaded[speed_var.name], dtype=float).reshape(-1)[0])
        if np.isfinite(s) and s > 0:
            speed = s
            notes.append(f"speed {s:g} r/min from variable {speed_var.name!r} of {path} "
                         "(where no speed is given)")
    fs_source = fs_flag
    if fs_vars:
        fv = fs_vars[0]
        fs_file = check_fs(np.asarray(loaded[fv.name], dtype=float).reshape(-1)[0],
                           f"{path}, variable {fv.name!r}")
        check_fs_agrees(fs_hz, fs_file, fs_flag, f"variable {fv.name!r} of {path}")
        fs_hz, fs_source = fs_file, f"variable {fv.name!r} of {path}"
    if fs_hz is None:
        raise MillvibError(f"{path}: a MAT file carries no sampling rate (no scalar variable "
                           f"fs, Fs or sr); give {fs_flag} HZ (CWRU drive-end data: 12000 or "
                           "48000)")
    rec = Recording(values, fs_hz, f"{path}, variable {v.name!r}", v.name, fs_source,
                    speed_rpm=speed, notes=tuple(notes))
    return rec, integer
