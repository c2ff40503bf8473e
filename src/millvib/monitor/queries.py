"""What the monitoring commands read: status (one row per position), trends, events, the
latest envelope spectrum, and the baseline's definition (which re-judges the position)."""

from __future__ import annotations

import json
from datetime import datetime
from typing import Any

import sqlalchemy as sa
from sqlalchemy.engine import Engine

from millvib.errors import MillvibError
from millvib.monitor import alarms
from millvib.monitor import db as schema
from millvib.monitor.ingest import position_id, rejudge

#: Series ``trend`` gives besides :data:`~millvib.monitor.alarms.FEATURES`.
EXTRA_SERIES = ("speed_rpm", "speed_rpm_estimated")
TREND_FEATURES = (*alarms.FEATURES, *EXTRA_SERIES, "size")


def _iso(t: datetime | None) -> str | None:
    return None if t is None else t.isoformat()


def status(engine: Engine, machine: str | None = None) -> dict[str, Any]:
    """``{"positions": [{"machine", "position", "recordings", "state", "since",
    "components", "features", "latest"}]}``, read from the per-position summary rows and
    the latest recording's own verdict (``latest``: its time and verdict, which the state
    follows only once the next recording agrees)."""
    p = schema.positions
    r = schema.recordings
    q = (sa.select(p.c.machine, p.c.position, p.c.recordings, p.c.state, p.c.since,
                   p.c.components_json, p.c.features_json, r.c.time.label("latest_time"),
                   r.c.verdict.label("latest_verdict"))
         .select_from(p.outerjoin(r, r.c.id == p.c.latest_recording_id))
         .order_by(p.c.machine, p.c.position))
    if machine is not None:
        q = q.where(p.c.machine == machine)
    with engine.connect() as conn:
        rows = conn.execute(q).all()
    return {"positions": [{
        "machine": x.machine, "position": x.position, "recordings": x.recordings,
        "state": x.state, "since": _iso(x.since),
        "components": json.loads(x.components_json), "features": json.loads(x.features_json),
        "latest": {"time": _iso(x.latest_time), "verdict": x.latest_verdict},
    } for x in rows]}


def _position(conn: Any, machine: str, position: str) -> Any:
    p = schema.positions
    row = conn.execute(sa.select(p).where(p.c.machine == machine,
                                          p.c.position == position)).first()
    if row is None:
        known = conn.execute(sa.select(p.c.machine, p.c.position)
                             .order_by(p.c.machine, p.c.position).limit(20)).all()
        names = ", ".join(f"{m}/{q}" for m, q in known) or "none stored yet"
        raise MillvibError(f"--machine {machine!r} --position {position!r}: no such position; "
                           f"known: {names}")
    return row._mapping


def trend(engine: Engine, machine: str, position: str, feature: str | None = None
          ) -> dict[str, Any]:
    """Every recording of a position in time order with its features (or only ``feature``),
    verdict and size estimate; the limits and the events."""
    if feature is not None and feature not in TREND_FEATURES:
        raise MillvibError(f"--feature = {feature!r}: allowed one of "
                           f"{', '.join(TREND_FEATURES)}")
    names = TREND_FEATURES if feature is None else (feature,)
    r = schema.recordings
    with engine.connect() as conn:
        pos = _position(conn, machine, position)
        rows = conn.execute(sa.select(r).where(r.c.position_id == pos["id"])
                            .order_by(r.c.time, r.c.id)).all()
        evs = events_of(conn, pos["id"])
    out = []
    for x in rows:
        m = x._mapping
        item: dict[str, Any] = {"id": m["id"], "time": _iso(m["time"]), "path": m["path"],
                                "sha256": m["sha256"], "baseline": bool(m["baseline"]),
                                "verdict": m["verdict"], "reasons": m["reasons"] or ""}
        for n in names:
            if n == "size":
                item["size"] = None if m["size_json"] is None else json.loads(
                    m["size_json"])["estimate"]
            else:
                item[n] = m[n]
        item["grades"] = {c: m[col] for c, col in alarms.COMPONENT_COLUMNS.items()}
        out.append(item)
    limits = json.loads(pos["limits_json"])
    return {"machine": machine, "position": position, "features": list(names),
            "limits": {k: v for k, v in (limits or {}).items() if k in names},
            "recordings": out, "events": evs}


def events_of(conn: Any, pid: int) -> list[dict[str, Any]]:
    e = schema.events
    rows = conn.execute(sa.select(e).where(e.c.position_id == pid)
                        .order_by(e.c.time, e.c.id)).all()
    return [{"time": _iso(x.time), "subject": x.subject, "old": x.old, "new": x.new,
             "reason": x.reason, "recording_id": x.recording_id} for x in rows]


def latest_spectrum(engine: Engine, machine: str, position: str) -> dict[str, Any] | None:
    """The envelope spectrum of the position's latest recording with its line frequencies."""
    import numpy as np

    s, r = schema.spectra, schema.recordings
    with engine.connect() as conn:
        pos = _position(conn, machine, position)
        row = conn.execute(sa.select(s, r.c.analysis_json, r.c.path, r.c.time)
                           .join(r, r.c.id == s.c.recording_id)
                           .where(s.c.position_id == pos["id"])).first()
    if row is None:
        return None
    analysis = json.loads(row.analysis_json)
    return {"frequency": np.frombuffer(row.frequency, "<f4").astype(float),
            "amplitude": np.frombuffer(row.amplitude, "<f4").astype(float),
            "units": row.units, "path": row.path, "time": _iso(row.time),
            "line_frequencies_hz": analysis["line_frequencies_hz"],
            "components": analysis.get("components", [])}


def set_baseline(engine: Engine, machine: str, position: str, start: datetime | None,
                 end: datetime | None) -> dict[str, Any]:
    """Mark the recordings of [start, end] as the position's baseline (both None: back to the
    first :data:`~millvib.monitor.alarms.DEFAULT_BASELINE`) and re-judge the position."""
    if (start is None) != (end is None):
        raise MillvibError("--from and --to: give both, or neither for the default baseline "
                           f"(the first {alarms.DEFAULT_BASELINE} recordings)")
    if start is not None and end is not None and end < start:
        raise MillvibError(f"--from = {start.isoformat()} --to = {end.isoformat()}: --to "
                           "must not be before --from")
    r, p = schema.recordings, schema.positions
    with schema.write(engine) as conn:
        _position(conn, machine, position)
        pid = position_id(conn, machine, position, create=False)
        if start is not None and end is not None:
            count = conn.execute(sa.select(sa.func.count()).select_from(r).where(
                r.c.position_id == pid, r.c.time >= start, r.c.time <= end)).scalar_one()
            if count < alarms.MIN_BASELINE:
                raise MillvibError(
                    f"--from = {start.isoformat()} --to = {end.isoformat()}: holds {count} "
                    f"recording{'' if count == 1 else 's'} of {machine}/{position}; allowed a "
                    f"range with at least {alarms.MIN_BASELINE}")
        conn.execute(p.update().where(p.c.id == pid).values(baseline_from=start,
                                                            baseline_to=end))
        state = rejudge(conn, int(pid))  # type: ignore[arg-type]
        members = conn.execute(sa.select(sa.func.count()).select_from(r).where(
            r.c.position_id == pid, r.c.baseline.is_(True))).scalar_one()
        limits = json.loads(conn.execute(sa.select(p.c.limits_json)
                                         .where(p.c.id == pid)).scalar_one())
    return {"machine": machine, "position": position, "from": _iso(start), "to": _iso(end),
            "recordings": members, "limits": limits, "state": state}
