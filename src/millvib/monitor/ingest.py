"""Ingestion: analyse recordings (on every core, or on a dask cluster, with
:func:`millvib.monitor.records.analyse_file`) and store each one, whole, in one transaction.

:func:`store` writes a record and re-judges its position (limits, verdicts, confirmed state,
events, the per-position summary ``status`` reads) in the same transaction."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import sqlalchemy as sa
from sqlalchemy.engine import Connection, Engine

from millvib.errors import MillvibError
from millvib.monitor import alarms
from millvib.monitor import db as schema
from millvib.monitor.records import (
    MAX_RECORDINGS,
    Options,
    analyse_file,
    finite,
    sha256_of,
)

#: Called with a label after each step of a write transaction and with "begin" just before
#: it starts; None in normal use. The fault-injection tests set it to stop a transaction
#: part way (an exception) or to report progress to a parent that kills the process.
CHECKPOINT: Callable[[str], None] | None = None


def _checkpoint(label: str) -> None:
    if CHECKPOINT is not None:
        CHECKPOINT(label)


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
            speed_rpm_estimated=finite(record["speed_rpm_estimated"]),
            fs_hz=record["fs_hz"], duration_s=record["duration_s"],
            quantity=record["quantity"],
            **{k: finite(f.get(k)) for k in alarms.FEATURES},
            iso_zone=alarms.iso_zone(finite(f.get("velocity_rms_mm_s"))),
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
                "expected_hz": finite(ln.get("expected_hz")),
                "frequency_hz": finite(ln.get("frequency_hz")),
                "amplitude": finite(ln.get("amplitude")), "snr_db": finite(ln.get("snr_db")),
                "threshold_db": finite(ln.get("threshold_db")),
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
