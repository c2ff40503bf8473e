"""One recording read for the monitoring database: its identity (SHA-256 of its bytes,
path, time), and :func:`analyse_file`, which runs in a worker process and returns a plain dict
(a *record*): the speeds, the indicators, the ISO velocity, each component's grade, every
harmonic searched with its amplitude and SNR, the envelope spectrum reduced to
:data:`SPECTRUM_POINTS` points, and with ``size`` the fit of ``identify``."""

from __future__ import annotations

import hashlib
import math
import os
import re
import warnings
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from millvib.errors import MillvibError

#: The envelope spectrum kept for the report: at most this many points (maxima of equal
#: groups of bins), up to :data:`SPECTRUM_LINES` times the highest fundamental searched.
SPECTRUM_POINTS = 4000
SPECTRUM_LINES = 6.0
#: Most recordings one ingest call takes (``--max-recordings`` overrides it).
MAX_RECORDINGS = 10_000
#: Longest machine or position name.
MAX_NAME = 200


def sha256_of(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes (of a folder, such as a zarr store: of its files' relative
    paths and bytes, in sorted order)."""
    p = Path(path)
    h = hashlib.sha256()
    files = [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file())
    for q in files:
        if q is not p:
            h.update(str(q.relative_to(p)).encode() + b"\0")
        with open(q, "rb") as f:
            for block in iter(lambda f=f: f.read(1 << 20), b""):  # type: ignore[misc]
                h.update(block)
    return h.hexdigest()


_MAT_CREATED = re.compile(rb"Created on: ?(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})")


def file_time(path: str | os.PathLike[str]) -> tuple[datetime, str]:
    """The time a recording carries (a MATLAB v5 header's "Created on"), else its
    modification time; as naive UTC with where it came from ("file" or "mtime")."""
    p = Path(path)
    if p.suffix.lower() == ".mat" and p.is_file():
        with open(p, "rb") as f:
            head = f.read(116)
        m = _MAT_CREATED.search(head)
        if m:
            try:
                t = datetime.strptime(" ".join(m.group(1).decode().split()),
                                      "%a %b %d %H:%M:%S %Y")
                return t, "file"
            except ValueError:
                pass
    t = datetime.fromtimestamp(p.stat().st_mtime, UTC).replace(tzinfo=None)
    return t, "mtime"


def parse_time(text: str, flag: str = "--time") -> datetime:
    """An ISO 8601 time as naive UTC (a time without an offset is taken as UTC)."""
    try:
        t = datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        raise MillvibError(f"{flag} = {text!r}: not an ISO 8601 time; allowed e.g. "
                           "2026-03-01T06:00:00 or 2026-03-01T06:00:00+01:00") from None
    if t.tzinfo is not None:
        t = t.astimezone(UTC).replace(tzinfo=None)
    return t


def check_name(value: str, flag: str) -> str:
    v = value.strip()
    if not v or len(v) > MAX_NAME:
        raise MillvibError(f"{flag} = {value!r}: allowed a non-empty name of at most "
                           f"{MAX_NAME} characters")
    return v


@dataclass(frozen=True)
class Options:
    """How to read and analyse the recordings (the recording options of ``analyze``)."""

    speed_rpm: float | None = None
    column: str | None = None
    fs_hz: float | None = None
    scale: float | None = None
    units: str | None = None
    max_samples: float | None = None
    quantity: str | None = None
    band: tuple[float, float] | None = None
    bearing: dict[str, Any] | None = None
    mill: dict[str, Any] | None = None
    size: bool = False
    size_budget: int = 300
    time: datetime | None = None
    names: dict[str, str] = field(default_factory=dict)


def _reduce(freq: Any, amp: Any, top_hz: float, points: int = SPECTRUM_POINTS
            ) -> tuple[bytes, bytes]:
    import numpy as np

    keep = freq <= top_hz
    f, a = np.asarray(freq[keep]), np.asarray(amp[keep])
    group = max(1, math.ceil(f.size / points))
    n = (f.size // group) * group
    if group > 1 and n:
        fg = f[:n].reshape(-1, group)
        ag = a[:n].reshape(-1, group)
        idx = np.argmax(ag, axis=1)
        rows = np.arange(ag.shape[0])
        f, a = fg[rows, idx], ag[rows, idx]
    return (np.asarray(f, "<f4").tobytes(), np.asarray(a, "<f4").tobytes())


def analyse_file(path: str, options: Options) -> dict[str, Any]:
    """Read and analyse one recording (the pipeline of ``millvib analyze``); returns its
    record. Raises MillvibError (one line) for a bad recording."""
    from millvib.diagnosis.pipeline import analyze_recording
    from millvib.diagnosis.signals import read_recording
    from millvib.parameters import BearingGeometry, MillStructure

    p = Path(path)
    if not p.exists():
        raise MillvibError(f"file {str(p)!r} does not exist")
    digest = sha256_of(p)
    if options.time is not None:
        when, source = options.time, "given"
    else:
        when, source = file_time(p)
    bearing = BearingGeometry(**options.bearing) if options.bearing else None
    mill = MillStructure(**options.mill) if options.mill else None
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = read_recording(p, column=options.column, fs_hz=options.fs_hz,
                             scale=options.scale, units=options.units,
                             quantity=options.quantity, max_samples=options.max_samples,
                             names=options.names or None)
        result = analyze_recording(rec, options.speed_rpm, bearing=bearing, mill=mill,
                                   quantity=options.quantity, band=options.band,
                                   names=options.names or None)
        size = None
        if options.size:
            from millvib.identify import identify
            from millvib.parameters import Parameters

            params = Parameters()
            if bearing is not None and mill is not None:
                params = Parameters(bearing=bearing, mill=mill)
            fit = identify(rec, speed_rpm=options.speed_rpm, params=params,
                           quantity=options.quantity, band=options.band,
                           budget=options.size_budget, threads=1,
                           names=options.names or None)
            size = {"estimate": fit.estimate, "misfit": fit.misfit,
                    "identifiable": fit.identifiable}
    notes.extend(f"{p}: {w.message}" for w in caught)
    d = result.to_dict()
    fr = d["line_frequencies_hz"]
    top = SPECTRUM_LINES * max(fr["BPFO"], fr["BPFI"], fr["2xBSF"])
    fe, ae = result.envelope
    spec_f, spec_a = _reduce(fe, ae, top)
    ind = d["indicators"]
    sev = d["severity"]
    velocity = sev.get("velocity_rms_mm_s") if isinstance(sev, dict) else None
    grades = {c["component"]: c.get("grade", "clear" if c["detected"] else "not found")
              for c in d["components"]}
    return {
        "sha256": digest, "path": str(p.resolve()), "time": when, "time_source": source,
        "speed_rpm": d["speed_rpm"], "speed_rpm_given": options.speed_rpm,
        "speed_rpm_estimated": d.get("speed_rpm_estimated"), "fs_hz": d["fs_hz"],
        "duration_s": d["duration_s"], "quantity": d["quantity"], "units": d["units"],
        "features": {"rms": ind["rms"], "peak": ind["peak"], "crest": ind["crest"],
                     "kurtosis": ind["kurtosis"], "velocity_rms_mm_s": velocity},
        "grades": grades,
        "lines": [dict(ln) for ln in d["lines"]] + [dict(s) for s in d["sidebands"]],
        "spectrum": (spec_f, spec_a),
        "size": size,
        "analysis": {k: d[k] for k in ("source", "band_hz", "band_source", "detected",
                                       "line_frequencies_hz", "notes", "components")},
        "notes": notes,
    }


# --- storing ---------------------------------------------------------------------------

def finite(v: Any) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


