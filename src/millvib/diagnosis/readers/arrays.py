"""NumPy ``.npy`` arrays, opened memory-mapped so that their size is known before any data
is read."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from millvib.diagnosis.readers.core import Recording, check_count, check_file
from millvib.errors import MillvibError, ParameterError

NPY_SUFFIXES = (".npy",)


def read_npy(path: Path, column: str | None, fs_hz: float | None, max_samples: int,
             names: dict[str, str]) -> tuple[Recording, bool]:
    """A ``.npy`` array: 1-D, or 2-D with ``column`` the column number (from 0). Returns the
    recording and whether its values are integers (counts)."""
    check_file(path)
    fs_flag, col_flag = names.get("fs", "fs"), names.get("column", "column")
    with path.open("rb") as fh:
        magic = fh.read(6)
    if magic[:4] == b"PK\x03\x04":
        import zipfile

        try:
            with zipfile.ZipFile(path) as z:
                inside = [n.removesuffix(".npy") for n in z.namelist()]
        except (zipfile.BadZipFile, OSError):
            inside = []
        listed = f" (arrays {', '.join(inside)})" if inside else ""
        raise MillvibError(f"{path}: is an .npz archive{listed} named .npy; save the one "
                           "signal with numpy.save, or rename it .npz and take its array out")
    if magic != b"\x93NUMPY":
        raise MillvibError(f"{path}: not a .npy array (no NumPy header)")
    try:
        data = np.load(path, mmap_mode="r", allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        detail = str(exc).split("\n")[0]
        if "allow_pickle" in detail or "Object arrays" in detail or "Python objects" in detail:
            detail = "it holds Python objects (pickled), not numbers"
        raise MillvibError(f"{path}: not a readable .npy array ({detail})") from None
    if fs_hz is None:
        raise MillvibError(f"{path}: a .npy file carries no sampling rate; give {fs_flag} HZ")
    if np.iscomplexobj(data):
        raise MillvibError(f"{path}: holds complex numbers ({data.dtype}); a vibration "
                           "signal is real: save its real part (or magnitude) instead")
    if data.dtype.kind not in "iuf":
        raise MillvibError(f"{path}: holds {data.dtype} values; allowed: numbers "
                           "(integer or float)")
    if data.ndim == 2 and 1 in data.shape:
        data = data.reshape(-1)
    if data.ndim == 2:
        col = 0 if column is None else (int(column) if column.isdigit() else -1)
        if not 0 <= col < data.shape[1]:
            raise ParameterError(f"{col_flag} = {column!r}: {path} has {data.shape[1]} columns; "
                                 f"allowed: 0..{data.shape[1] - 1}", "column")
        check_count(data.shape[0], max_samples, str(path), names.get("max_samples",
                                                                      "max_samples"))
        data = data[:, col]
        name = f"column {col}"
    elif data.ndim == 1:
        if column not in (None, "0"):
            raise ParameterError(f"{col_flag} = {column!r}: {path} holds one signal; leave it "
                                 "out", "column")
        check_count(data.shape[0], max_samples, str(path), names.get("max_samples",
                                                                      "max_samples"))
        name = "array"
    else:
        raise MillvibError(f"{path}: has shape {data.shape}; allowed: one signal (1-D) or "
                           "signals in columns (2-D)")
    values = np.array(data, dtype=float)
    return Recording(values, fs_hz, f"{path}", name, fs_flag), data.dtype.kind in "iu"
