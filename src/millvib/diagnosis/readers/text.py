"""CSV/TSV text: one header line naming the columns, then one row of numbers per sample.

- Encoding: a byte-order mark decides (UTF-8, UTF-16, UTF-32); without one the text is
  UTF-8, or UTF-16 when every other byte is zero, or else Latin-1 (ISO 8859-1, as older
  spreadsheets write), which a note says. Binary data is refused as not text.
- Lines before the header that are empty or start with ``#`` or ``%`` are comments, and so
  are lines starting with ``#`` among the rows.
- Columns are separated by tabs (or the ``.tsv`` suffix), semicolons (a header with ``;``
  and no ``,``) or commas. With tabs or semicolons a decimal comma (``0,001;1,23``) is read
  as a decimal point. Every row must hold as many fields as the header names.
- A time column is one whose name starts with ``time`` (or is ``t``), in seconds unless its
  name ends in a unit (``time_ms``, ``time [ms]``, ``t (us)``). A time column without a unit
  whose steps give less than :data:`PLAUSIBLE_MIN_FS_HZ` is refused as probably not in
  seconds.
"""

from __future__ import annotations

import io
import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from millvib.diagnosis.readers.core import (
    Array,
    Recording,
    check_count,
    check_file,
    check_fs_agrees,
    fs_from_time,
    looks_numeric,
)
from millvib.errors import MillvibError, ParameterError

TEXT_SUFFIXES = (".csv", ".tsv", ".txt")
#: A time column without a unit in its name giving a slower rate is taken for one not in
#: seconds (e.g. milliseconds of a 25.6 kHz recording read as 25.6 Hz) [Hz].
PLAUSIBLE_MIN_FS_HZ = 250.0
#: Bytes read first to estimate the number of rows of a large file.
_PROBE_BYTES = 1 << 16
_TIME_UNITS = {"s": 1.0, "sec": 1.0, "secs": 1.0, "second": 1.0, "seconds": 1.0,
               "ms": 1e-3, "msec": 1e-3, "millisecond": 1e-3, "milliseconds": 1e-3,
               "us": 1e-6, "µs": 1e-6, "μs": 1e-6, "usec": 1e-6, "microseconds": 1e-6}
_UNIT_AT_END = re.compile(r"[\s_\-\[\(/]+\[?\(?\s*([a-zµμ]+)\s*[\]\)]?\s*$", re.IGNORECASE)
_COMMENTS = ("#", "%")


@dataclass(frozen=True)
class Table:
    """A text recording split into its header and the text of its rows."""

    path: Path
    names: list[str]
    delimiter: str
    body: str  #: the rows after the header (decimal commas already made points)
    first_row: int  #: line number (from 1) of the first row of ``body``
    notes: tuple[str, ...]


def _decode(raw: bytes, path: Path) -> tuple[str, str | None]:
    """The text of a file and a note on its encoding (None for UTF-8)."""
    boms = [(b"\xef\xbb\xbf", "utf-8-sig", None),
            (b"\xff\xfe\x00\x00", "utf-32", "UTF-32"), (b"\x00\x00\xfe\xff", "utf-32", "UTF-32"),
            (b"\xff\xfe", "utf-16", "UTF-16"), (b"\xfe\xff", "utf-16", "UTF-16")]
    bom: bytes
    codec: str
    name: str | None
    for bom, codec, name in boms:
        if raw.startswith(bom):
            try:
                return raw.decode(codec), (None if name is None else f"text read as {name}")
            except UnicodeDecodeError as exc:
                raise MillvibError(f"{path}: starts with a {name or 'UTF-8'} byte-order mark "
                                   f"but is not valid {name or 'UTF-8'} at byte {exc.start}; "
                                   f"save it again as UTF-8") from None
    head = raw[:4096]
    if head and b"\x00" in head:
        even, odd = head[0::2], head[1::2]
        guess = ("utf-16-le" if odd.count(0) > 0.9 * len(odd) and even.count(0) < len(even) // 4
                 else "utf-16-be" if even.count(0) > 0.9 * len(even)
                 and odd.count(0) < len(odd) // 4 else None)
        if guess is not None:
            try:
                return raw.decode(guess), "text read as UTF-16 (no byte-order mark)"
            except UnicodeDecodeError:
                pass
        raise MillvibError(f"{path}: not a text file (binary data: zero bytes at byte "
                           f"{head.index(0)}); allowed: CSV/TSV text in UTF-8, UTF-16 or "
                           "Latin-1")
    try:
        return raw.decode("utf-8"), None
    except UnicodeDecodeError as exc:
        control = [i for i, b in enumerate(head) if b < 32 and b not in (9, 10, 13)]
        if control:
            raise MillvibError(f"{path}: not a text file (control bytes, e.g. at byte "
                               f"{control[0]}); allowed: CSV/TSV text in UTF-8, UTF-16 or "
                               "Latin-1") from None
        return raw.decode("latin-1"), (f"text is not UTF-8 (byte 0x{raw[exc.start]:02x} at "
                                       f"{exc.start}): read as Latin-1 (ISO 8859-1)")


def _split_header(text: str, path: Path) -> tuple[str, str, int]:
    """(header line, rest of the text, line number of the header) after leading comments."""
    pos, number = 0, 0
    while pos < len(text):
        end = text.find("\n", pos)
        end = len(text) if end < 0 else end
        line = text[pos:end].strip()
        number += 1
        if line and not line.startswith(_COMMENTS):
            return line, text[end + 1:], number
        pos = end + 1
    raise MillvibError(f"{path}: empty; needs a header naming the columns, then one row of "
                       "numbers per sample")


def _delimiter(header: str, path: Path) -> str:
    if "\t" in header or path.suffix.lower() == ".tsv":
        return "\t"
    return ";" if ";" in header and "," not in header else ","


def _check_fields(body: str, delim: str, n: int, first_row: int, path: Path) -> None:
    """Every row (blank lines and comments aside) holds ``n`` fields."""
    b = np.frombuffer(body.encode("utf-8", errors="replace"), dtype=np.uint8)
    if b.size == 0:
        return
    nl = np.flatnonzero(b == 10)
    starts = np.concatenate(([0], nl + 1))
    ends = np.concatenate((nl, [b.size]))
    seps = np.flatnonzero(b == ord(delim))
    counts = np.searchsorted(seps, ends) - np.searchsorted(seps, starts)
    length = ends - starts
    has = length > 0
    last = np.where(has, b[np.maximum(ends - 1, 0)], 0)
    length = length - (has & (last == 13))
    first = np.where(length > 0, b[np.minimum(starts, b.size - 1)], 0)
    rows = (length > 0) & (first != ord("#"))
    wrong = np.flatnonzero(rows & (counts != n - 1))
    if wrong.size:
        i = int(wrong[0])
        got = int(counts[i]) + 1
        hint = (" (decimal commas need columns separated by ';' or tabs)"
                if delim == "," and got > n else "")
        sep = {"\t": "tab", ";": "';'", ",": "','"}[delim]
        raise MillvibError(f"{path}: line {first_row + i} holds {got} {sep}-separated fields "
                           f"but the header names {n} column(s){hint}; allowed: one value per "
                           f"column in every row")


def read_table(path: Path, max_samples: int, flag: str) -> Table:
    """The header and rows of a text file, its size checked against ``max_samples`` rows
    before it is read whole."""
    check_file(path)
    size = path.stat().st_size
    with path.open("rb") as fh:
        probe = fh.read(_PROBE_BYTES)
    if size > _PROBE_BYTES:
        rows = probe.count(b"\n")
        per_row = len(probe) / max(rows, 1)
        check_count(size / per_row, max_samples, f"{path} (estimated from its size)", flag)
    raw = path.read_bytes() if size > _PROBE_BYTES else probe
    text, note = _decode(raw, path)
    header, body, number = _split_header(text, path)
    delim = _delimiter(header, path)
    names = [n.strip().strip('"').strip("'").strip() for n in header.split(delim)]
    if not any(names) or all(looks_numeric(n) for n in names if n):
        raise MillvibError(f"{path}: line {number} must be a header naming the columns "
                           f"(e.g. time_s{delim}acceleration); it holds numbers")
    notes = [note] if note else []
    sample = body[:_PROBE_BYTES]
    if delim != "," and "," in sample:
        body = body.replace(",", ".")
        notes.append(f"decimal commas in {path.name} read as decimal points")
    _check_fields(body, delim, len(names), number + 1, path)
    return Table(path, names, delim, body, number + 1, tuple(notes))


def load_columns(table: Table, columns: list[int], what: str) -> np.ndarray:
    """The numbers of the given columns (one row per sample) as an (n, len(columns)) array."""
    try:
        with warnings.catch_warnings():
            # An empty data part warns ("input contained no data"); callers refuse it.
            warnings.simplefilter("ignore", UserWarning)
            data = np.loadtxt(io.StringIO(table.body), delimiter=table.delimiter,
                              usecols=columns, ndmin=2, dtype=float, comments="#",
                              quotechar='"')
    except ValueError as exc:
        detail = str(exc).split("\n")[0]
        detail = re.sub(r"at row (\d+)", lambda m: f"at line {int(m.group(1)) + table.first_row}",
                        detail)
        raise MillvibError(f"{what}: cannot read the numbers ({detail}); allowed: one number "
                           "per row, NaN for none") from None
    return data


def is_time(name: str) -> bool:
    low = name.strip().lower()
    return low.startswith("time") or low == "t" or bool(re.match(r"^t[\s_\-\[\(]", low))


def time_factor(name: str) -> float | None:
    """Seconds per unit of a time column named ``name``, None when the name gives no unit."""
    low = name.strip().lower()
    if low in ("time", "t", "times"):
        return None
    m = _UNIT_AT_END.search(low)
    if m is None:
        return None
    return _TIME_UNITS.get(m.group(1))


def check_channel_format(path: str | os.PathLike[str], name: str, flag: str) -> None:
    """A speed or tacho channel (``flag`` = ``name``) can come only from a CSV/TSV recording
    or a ``millvib runup`` file: refuse other formats before anything is read."""
    p = Path(path)
    if p.suffix.lower() not in (*TEXT_SUFFIXES, ".nc", ".zarr"):
        raise MillvibError(f"{flag} = {name!r}: allowed only with a CSV/TSV recording "
                           f"({', '.join(TEXT_SUFFIXES)}) or a 'millvib runup' file, not "
                           f"{p.suffix or p.name!r}")


def read_text_column(path: str | os.PathLike[str], name: str, flag: str,
                     max_samples: int | None = None) -> Array:
    """The values of column ``name`` of a CSV/TSV file (e.g. a speed or tacho channel), or
    of variable ``name`` of a ``millvib runup`` result file; ``flag`` names the option in
    error messages. Values are not checked here."""
    from millvib.diagnosis.readers.core import MAX_SAMPLES

    p = Path(path)
    limit = MAX_SAMPLES if max_samples is None else max_samples
    check_channel_format(p, name, flag)
    if p.suffix.lower() in (".nc", ".zarr"):
        from millvib.diagnosis.readers.datasets import read_runup_channel

        return read_runup_channel(p, name, flag)
    table = read_table(p, limit, "max_samples")
    if name not in table.names:
        raise MillvibError(f"{flag} = {name!r}: no such column in {p}; allowed: one of "
                           f"{', '.join(table.names)}")
    data = load_columns(table, [table.names.index(name)], f"{flag} = {name!r}, column of {p}")
    return np.asarray(data[:, 0], dtype=float)


def read_text(path: Path, column: str | None, fs_hz: float | None,
              skip: tuple[str, ...] = (), max_samples: int = 0,
              names_: dict[str, str] | None = None) -> Recording:
    """CSV (comma, or semicolon) or TSV (tab); the default column is the first that is
    neither a time column nor named in ``skip``."""
    nm = names_ or {}
    fs_flag, col_flag = nm.get("fs", "fs"), nm.get("column", "column")
    table = read_table(path, max_samples, nm.get("max_samples", "max_samples"))
    names = table.names
    time_cols = [i for i, n in enumerate(names) if is_time(n)]
    values_cols = [i for i, n in enumerate(names) if not is_time(n) and n not in skip]
    if column is None:
        if not values_cols:
            raise MillvibError(f"{path}: no value column (only {', '.join(names)})")
        pick = values_cols[0]
    elif column in names:
        pick = names.index(column)
    else:
        raise ParameterError(f"{col_flag} = {column!r}: no such column in {path}; columns: "
                             f"{', '.join(names)}", "column")
    wanted = [pick] + ([time_cols[0]] if time_cols and time_cols[0] != pick else [])
    what = f"{path}, column {names[pick]!r}"
    data = load_columns(table, wanted, what)
    x = data[:, 0]
    if len(wanted) == 1:
        if fs_hz is None:
            raise MillvibError(f"{path}: no time column (a column whose name starts with "
                               f"'time'); give the sampling rate with {fs_flag} HZ")
        return Recording(x, fs_hz, what, names[pick], fs_flag, notes=table.notes)
    tname = names[time_cols[0]]
    factor = time_factor(tname)
    where = f"{path}, time column {tname!r}"
    fs_file = fs_from_time(data[:, 1] * (1.0 if factor is None else factor), where)
    if factor is None and fs_file < PLAUSIBLE_MIN_FS_HZ:
        raise MillvibError(
            f"{where}: its steps give {fs_file:.4g} Hz if they are seconds, slower than a "
            f"vibration recording is sampled (below {PLAUSIBLE_MIN_FS_HZ:g} Hz); if the times "
            f"are milliseconds name the column 'time_ms' ({1e3 * fs_file:.6g} Hz), if they are "
            f"seconds name it 'time_s'")
    check_fs_agrees(fs_hz, fs_file, fs_flag, f"the time column of {path}")
    return Recording(x, fs_file, what, names[pick],
                     f"sampling rate of the time column of {path}", notes=table.notes)
