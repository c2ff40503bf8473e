"""The kinds of result file millvib writes, in one table (:data:`KINDS`).

Every file names its kind in the global attribute ``millvib_kind`` (:data:`KIND_ATTR`).
Files written before that attribute existed are recognised by the markers they carry
(``sweep_kind``, ``kind``, a ``time`` dimension; :func:`file_kind`). The table is what
:func:`millvib.io.read_dataset` stamps on what it reads, what names the command that writes a
file in messages, and the keys of the figures of :mod:`millvib.plotting.dataset`, which
``--plot``, ``millvib plot FILE`` and each result's ``plot()`` draw.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

#: Version of the layout of millvib's result files; bumped on incompatible changes.
SCHEMA_VERSION = 3
#: Value of the ``millvib_file`` attribute that marks a file millvib wrote.
MARKER = "millvib result file"
#: The global attribute that names a file's kind (a key of :data:`KINDS`).
KIND_ATTR = "millvib_kind"


@dataclass(frozen=True)
class FileKind:
    """One kind of result file: its ``millvib_kind`` value, what it holds, the command that
    writes it, and whether files written before the kind attribute may lack the schema
    version (identification files carried none, run-up analyses only ``schema_version``)."""

    name: str
    holds: str
    command: str
    versionless: bool = False


#: Every kind of file millvib writes, by its ``millvib_kind`` value.
KINDS: dict[str, FileKind] = {k.name: k for k in (
    FileKind("run", "one run", "simulate"),
    FileKind("waterfall", "a speed sweep (waterfall)", "waterfall"),
    FileKind("indicators", "a severity sweep (indicators)", "indicators"),
    FileKind("design", "a design map (rollers x contact angle)", "design"),
    FileKind("runup", "a run-up", "runup"),
    FileKind("analysis", "the analysis of a recording", "analyze"),
    FileKind("runup_analysis", "the analysis of a run-up recording", "analyze",
             versionless=True),
    FileKind("identification", "a fit of the fault sizes to a recording", "identify",
             versionless=True),
    FileKind("calibration", "the candidates of a calibration", "reproduce --calibrate"),
)}


def sweep_file_kind(sweep_kind: Any, amplitude_dims: tuple[Any, ...] | None) -> str:
    """The file kind of a sweep whose spec has ``kind`` ``sweep_kind`` ("waterfall",
    "indicators", "design", or another name) and whose ``amplitude`` has these dims: a
    waterfall when it is one or its spectra run over speed, a design map when it is one, the
    indicators otherwise."""
    if sweep_kind == "waterfall" or (amplitude_dims is not None
                                     and "speed_rpm" in amplitude_dims):
        return "waterfall"
    return "design" if sweep_kind == "design" else "indicators"


def file_kind(ds: Any) -> str | None:
    """The kind of a result Dataset (its ``millvib_kind``, or the one its older markers
    say), None when neither says one. A ``millvib_kind`` not in :data:`KINDS` (of a newer
    millvib) is returned as it is."""
    attrs = ds.attrs
    kind = attrs.get(KIND_ATTR)
    if kind is not None:
        return str(kind)
    if attrs.get("kind") in ("analysis", "identification"):
        return str(attrs["kind"])
    if "sweep_kind" in attrs:
        dims = tuple(ds["amplitude"].dims) if "amplitude" in ds else None
        return sweep_file_kind(attrs["sweep_kind"], dims)
    if "time" in ds.dims:
        return "run"
    return None


def maker(ds: Any) -> str:
    """The millvib command that writes a file like ``ds`` (``simulate`` when unknown)."""
    kind = KINDS.get(file_kind(ds) or "")
    return "simulate" if kind is None else kind.command
