"""Ingestion: analyse recordings (on every core, or on a dask cluster) and store each one,
whole, in one transaction.

:func:`analyse_file` runs in a worker process and returns a plain dict (a *record*): the
file's identity (SHA-256 of its bytes, path, time), the speeds, the indicators, the ISO
velocity, each component's grade, every harmonic searched with its amplitude and SNR, the
envelope spectrum reduced to :data:`SPECTRUM_POINTS` points, and with ``size`` the fit of
``identify``. :func:`store` writes a record and re-judges its position (limits, verdicts,
confirmed state, events, the per-position summary ``status`` reads) in the same transaction.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import warnings
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import sqlalchemy as sa
from sqlalchemy.engine import Connection, Engine

from millvib.errors import MillvibError
from millvib.monitor import alarms
from millvib.monitor import db as schema

#: The envelope spectrum kept for the report: at most this many points (maxima of equal
#: groups of bins), up to :data:`SPECTRUM_LINES` times the highest fundamental searched.
SPECTRUM_POINTS = 4000
SPECTRUM_LINES = 6.0
#: Most recordings one ingest call takes (``--max-recordings`` overrides it).
MAX_RECORDINGS = 10_000
#: Longest machine or position name.
MAX_NAME = 200

#: Called with a label after each step of a write transaction and with "begin" just before
#: it starts; None in normal use. The fault-injection tests set it to stop a transaction
#: part way (an exception) or to report progress to a parent that kills the process.
CHECKPOINT: Callable[[str], None] | None = None


def _checkpoint(label: str) -> None:
    if CHECKPOINT is not None:
        CHECKPOINT(label)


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

def _finite(v: Any) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def find(conn: Connection, digest: str) -> dict[str, Any] | None:
    """The stored recording with this SHA-256 (with its machine and position), or None."""
    r, p = schema.recordings, schema.positions
    row = conn.execute(
        sa.select(r.c.id, r.c.path, r.c.time, p.c.machine, p.c.position)
        .join(p, p.c.id == r.c.position_id).where(r.c.sha256 == digest)).first()
    return None if row is None else dict(row._mapping)


def position_id(conn: Connection, machine: str, position: str, create: bool = True
                ) -> int | None:
    """The id of (machine, position), created when missing; its row is locked for the rest
    of the transaction on PostgreSQL (SQLite's BEGIN IMMEDIATE already serialises writers)."""
    p = schema.positions
    if create:
        dialect = conn.dialect.name
        ins: Any
        if dialect == "postgresql":
            from sqlalchemy.dialects.postgresql import insert as pg_insert

            ins = pg_insert(p)
        else:
            from sqlalchemy.dialects.sqlite import insert as sqlite_insert

            ins = sqlite_insert(p)
        conn.execute(ins.values(machine=machine, position=position, recordings=0,
                                components_json="{}", features_json="{}",
                                limits_json="null").on_conflict_do_nothing())
    q = sa.select(p.c.id).where(p.c.machine == machine, p.c.position == position)
    if conn.dialect.name == "postgresql":
        q = q.with_for_update()
    return conn.execute(q).scalar()


@dataclass(frozen=True)
class Stored:
    """What :func:`store` did with one record."""

    path: str
    sha256: str
    duplicate: bool
    recording_id: int
    machine: str
    position: str
    time: datetime
    state: str | None = None


def store(engine: Engine, record: dict[str, Any], machine: str, position: str) -> Stored:
    """Write ``record`` for (machine, position) and judge it, in one transaction; a file
    already stored (same SHA-256) stores nothing, also when another process stores it at
    the same moment (on PostgreSQL the unique SHA-256 then refuses the second)."""
    try:
        return _store(engine, record, machine, position)
    except sa.exc.IntegrityError:
        with engine.connect() as conn:
            old = find(conn, record["sha256"])
        if old is None:
            raise
        return Stored(record["path"], record["sha256"], True, old["id"], old["machine"],
                      old["position"], old["time"])


def _store(engine: Engine, record: dict[str, Any], machine: str, position: str) -> Stored:
    _checkpoint("begin")
    with schema.write(engine) as conn:
        old = find(conn, record["sha256"])
        if old is not None:
            return Stored(record["path"], record["sha256"], True, old["id"], old["machine"],
                          old["position"], old["time"])
        pid = position_id(conn, machine, position)
        _checkpoint("position")
        f = record["features"]
        g = record["grades"]
        inserted = conn.execute(schema.recordings.insert().values(
            position_id=pid, sha256=record["sha256"], path=record["path"],
            time=record["time"], time_source=record["time_source"],
            ingested_at=datetime.now(UTC).replace(tzinfo=None),
            speed_rpm=record["speed_rpm"], speed_rpm_given=record["speed_rpm_given"],
            speed_rpm_estimated=_finite(record["speed_rpm_estimated"]),
            fs_hz=record["fs_hz"], duration_s=record["duration_s"],
            quantity=record["quantity"],
            **{k: _finite(f.get(k)) for k in alarms.FEATURES},
            iso_zone=alarms.iso_zone(_finite(f.get("velocity_rms_mm_s"))),
            **{col: g.get(c) for c, col in alarms.COMPONENT_COLUMNS.items()},
            baseline=False,
            size_json=None if record["size"] is None else json.dumps(record["size"]),
            analysis_json=json.dumps(record["analysis"], default=float),
        )).inserted_primary_key
        assert inserted is not None
        rid = inserted[0]
        _checkpoint("recording")
        insert_line = schema.lines.insert()  # one compiled statement for every row
        for i, ln in enumerate(record["lines"]):
            conn.execute(insert_line, {
                "recording_id": rid, "name": ln["name"], "harmonic": ln["harmonic"],
                "sideband": int(ln.get("order", 0)), "spectrum": ln["spectrum"],
                "expected_hz": _finite(ln.get("expected_hz")),
                "frequency_hz": _finite(ln.get("frequency_hz")),
                "amplitude": _finite(ln.get("amplitude")), "snr_db": _finite(ln.get("snr_db")),
                "threshold_db": _finite(ln.get("threshold_db")),
                "detected": bool(ln["detected"])})
            _checkpoint(f"line {i + 1}")
        spec_f, spec_a = record["spectrum"]
        latest = conn.execute(sa.select(sa.func.max(schema.recordings.c.time))
                              .where(schema.recordings.c.position_id == pid)).scalar()
        if latest is None or record["time"] >= latest:
            conn.execute(schema.spectra.delete().where(schema.spectra.c.position_id == pid))
            conn.execute(schema.spectra.insert().values(
                recording_id=rid, position_id=pid, frequency=spec_f, amplitude=spec_a,
                units=f"({record['units']})^2"))
            _checkpoint("spectrum")
        state = judge_latest(conn, int(pid), int(rid))  # type: ignore[arg-type]
        if state is None:
            state = rejudge(conn, int(pid))  # type: ignore[arg-type]
        _checkpoint("commit")
    return Stored(record["path"], record["sha256"], False, int(rid), machine, position,
                  record["time"], state)


_JUDGED = ["id", "time", "baseline", "verdict", "reasons", *alarms.FEATURES,
           *alarms.COMPONENT_COLUMNS.values()]


def _limits_members(pos: Any, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    lo, hi = pos["baseline_from"], pos["baseline_to"]
    if lo is not None and hi is not None:
        return [x for x in rows if lo <= x["time"] <= hi]
    if len(rows) >= alarms.DEFAULT_BASELINE:
        return rows[:alarms.DEFAULT_BASELINE]
    return []


def rejudge(conn: Connection, pid: int) -> str | None:
    """Judge a position's whole history again (inside the caller's transaction): baseline
    membership, limits, every recording's verdict, the events and the summary row."""
    r, p = schema.recordings, schema.positions
    pos = conn.execute(sa.select(p).where(p.c.id == pid)).one()._mapping
    rows = [dict(x._mapping) for x in conn.execute(
        sa.select(*[r.c[c] for c in _JUDGED]).where(r.c.position_id == pid)
        .order_by(r.c.time, r.c.id))]
    members = _limits_members(pos, rows)
    ids = {x["id"] for x in members}
    limits = alarms.limits_from({f: [x[f] for x in members] for f in alarms.FEATURES}) \
        if members else None
    result = alarms.replay(rows, limits or None)
    changed_base = [x["id"] for x in rows if bool(x["baseline"]) != (x["id"] in ids)]
    for rid in changed_base:
        conn.execute(r.update().where(r.c.id == rid).values(baseline=rid in ids))
    for x, (v, why) in zip(rows, result.verdicts, strict=True):
        text = "; ".join(why)
        if x["verdict"] != v or (x["reasons"] or "") != text:
            conn.execute(r.update().where(r.c.id == x["id"]).values(verdict=v, reasons=text))
    _checkpoint("verdicts")
    conn.execute(schema.events.delete().where(schema.events.c.position_id == pid))
    if result.events:
        conn.execute(schema.events.insert(), [{**e, "position_id": pid}
                                              for e in result.events])
    _checkpoint("events")
    _summarise(conn, pid, len(rows), rows[-1] if rows else None, limits or None,
               result.judge)
    return result.judge.state.value


def judge_latest(conn: Connection, pid: int, rid: int) -> str | None:
    """Judge recording ``rid`` alone when it is the latest of its position and changes
    neither the baseline nor the limits (the common case of an ingest): continue the stored
    confirmation with it. None when that does not apply (then :func:`rejudge`)."""
    r, p = schema.recordings, schema.positions
    pos = conn.execute(sa.select(p).where(p.c.id == pid)).one()._mapping
    if pos["judge_json"] is None or pos["latest_time"] is None:
        return None
    row = dict(conn.execute(sa.select(*[r.c[c] for c in _JUDGED])
                            .where(r.c.id == rid)).one()._mapping)
    if row["time"] < pos["latest_time"]:
        return None
    lo, hi = pos["baseline_from"], pos["baseline_to"]
    if lo is not None and hi is not None:
        if lo <= row["time"] <= hi:
            return None
    elif pos["recordings"] < alarms.DEFAULT_BASELINE:
        return None  # the default baseline is still filling
    limits = json.loads(pos["limits_json"])
    judge = alarms.Judge.from_json(json.loads(pos["judge_json"]))
    v, why, events = judge.feed(row, limits or None)
    conn.execute(r.update().where(r.c.id == rid).values(verdict=v, reasons="; ".join(why)))
    _checkpoint("verdicts")
    if events:
        conn.execute(schema.events.insert(), [{**e, "position_id": pid} for e in events])
    _checkpoint("events")
    _summarise(conn, pid, pos["recordings"] + 1, row, limits or None, judge)
    return judge.state.value


def _summarise(conn: Connection, pid: int, count: int, last: dict[str, Any] | None,
               limits: dict[str, Any] | None, judge: alarms.Judge) -> None:
    """Write the position's summary row: what ``status`` prints."""
    features: dict[str, Any] = {}
    if last is not None:
        for name in alarms.FEATURES:
            lim = (limits or {}).get(name)
            features[name] = {
                "value": last[name],
                "watch": None if lim is None else lim["watch"],
                "alarm": None if lim is None else lim["alarm"],
                "state": alarms.feature_level(last[name], lim)}
        features["velocity_rms_mm_s"]["iso_zone"] = alarms.iso_zone(last["velocity_rms_mm_s"])
    comps = {c: {"grade": t.value, "since": None if t.since is None else t.since.isoformat()}
             for c, t in judge.components.items()}
    st = judge.state
    conn.execute(schema.positions.update().where(schema.positions.c.id == pid).values(
        recordings=count, state=st.value, since=st.since,
        latest_time=None if last is None else last["time"],
        latest_recording_id=None if last is None else last["id"],
        components_json=json.dumps(comps), features_json=json.dumps(features),
        limits_json=json.dumps(limits), judge_json=json.dumps(judge.to_json())))
    _checkpoint("position summary")


# --- many files --------------------------------------------------------------------------

def expand(items: Sequence[str | os.PathLike[str]], suffixes: Iterable[str],
           limit: int = MAX_RECORDINGS, flag: str = "--max-recordings") -> list[Path]:
    """Files of ``items``, a folder standing for the recordings in it (recursively, sorted);
    more than ``limit`` is refused."""
    sfx = tuple(s.lower() for s in suffixes)
    out: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir() and p.suffix.lower() != ".zarr":
            found = sorted(q for q in p.rglob("*") if q.suffix.lower() in sfx
                           and (q.is_file() or q.suffix.lower() == ".zarr")
                           and ".zarr" not in {a.suffix for a in q.parents})
            if not found:
                raise MillvibError(f"{p}: a folder with no recordings ({', '.join(sfx)})")
            out.extend(found)
        else:
            out.append(p)
        if len(out) > limit:
            raise MillvibError(f"{flag} = {limit}: the recordings given are more than that; "
                               "allowed: raise it or ingest in parts")
    return out


@dataclass(frozen=True)
class Refused:
    path: str
    error: str


def ingest_files(engine: Engine, paths: Sequence[Path], machine: str, position: str,
           options: Options, *, workers: int = 1, client: Any = None,
           progress: Callable[[int, int], None] | None = None,
           on_done: Callable[[Stored | Refused], None] | None = None,
           ) -> list[Stored | Refused]:
    """Analyse ``paths`` (in ``workers`` processes, or on the dask ``client``) and store each
    as its analysis ends. Files already stored are found by their SHA-256 before any
    analysis. Returns what happened to each file, in the order they finished."""
    done: list[Stored | Refused] = []

    def finish(item: Stored | Refused) -> None:
        done.append(item)
        if on_done is not None:
            on_done(item)
        if progress is not None:
            progress(len(done), len(paths))

    todo: list[str] = []
    with engine.connect() as conn:
        for p in paths:
            try:
                digest = sha256_of(p)
            except OSError as exc:
                finish(Refused(str(p), f"{p}: {exc.strerror or exc}"))
                continue
            old = find(conn, digest)
            if old is not None:
                finish(Stored(str(p), digest, True, old["id"], old["machine"],
                              old["position"], old["time"]))
            else:
                todo.append(str(p))

    def keep(path: str, record: dict[str, Any] | None, error: BaseException | None) -> None:
        if error is not None:
            if not isinstance(error, MillvibError):
                raise error
            finish(Refused(path, str(error)))
            return
        assert record is not None
        finish(store(engine, record, machine, position))

    if client is not None:
        from distributed import as_completed as dask_completed

        futures = {client.submit(analyse_file, q, options, pure=False): q for q in todo}
        for fut in dask_completed(futures):
            err = fut.exception()
            keep(futures[fut], None if err else fut.result(), err)
    elif workers <= 1 or len(todo) <= 1:
        for q in todo:
            try:
                record = analyse_file(q, options)
            except MillvibError as exc:
                keep(q, None, exc)
                continue
            keep(q, record, None)
    else:
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx)
        try:
            futs = {pool.submit(analyse_file, q, options): q for q in todo}
            for fut in as_completed(futs):
                err = fut.exception()
                keep(futs[fut], None if err else fut.result(), err)
        finally:
            # On Ctrl-C or an error: what is stored stays; the analyses not begun are dropped.
            pool.shutdown(wait=True, cancel_futures=True)
    return done
