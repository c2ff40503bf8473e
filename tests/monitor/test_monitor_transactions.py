"""Writes are whole or absent: an exception at any step of an ingest's transaction leaves
the database as it was; a file already stored is not stored again; a bad recording is
refused with one line and stores nothing; the latest recording judged alone gives what the
whole history judged again gives."""

from __future__ import annotations

import json
import sqlite3

import pytest
import sqlalchemy as sa
from monitor_history import make_history, snapshot, write_week

from millvib.monitor import db, ingest


class StopError(Exception):
    pass


@pytest.fixture(params=[2, 5], ids=["history judged whole", "latest judged alone"])
def history(tmp_path, request):
    """2 (or 5) stored weeks and the next one analysed: with 2 the store judges the whole
    history again (the baseline is not complete), with 5 the new recording alone."""
    url, engine, record, path = make_history(tmp_path, request.param)
    yield url, engine, record, path
    engine.dispose()


def _labels(engine, record):
    """The checkpoints one store of ``record`` passes (stored in a scratch copy)."""
    seen: list[str] = []
    ingest.CHECKPOINT = seen.append
    try:
        ingest.store(engine, record, "F1", "A")
    finally:
        ingest.CHECKPOINT = None
    return seen


def test_an_exception_at_any_step_leaves_the_database_as_it_was(history, tmp_path):
    url, engine, record, _ = history
    # The labels of a full store, found on a copy of the database.
    copy = tmp_path / "copy.db"
    with sqlite3.connect(url) as src, sqlite3.connect(copy) as dst:
        src.backup(dst)
    scratch = db.connect(str(copy))
    labels = _labels(scratch, record)
    scratch.dispose()
    assert labels[0] == "begin" and labels[-1] == "commit"
    assert sum(label.startswith("line ") for label in labels) == len(record["lines"]) > 20
    before = snapshot(engine)
    for label in labels:
        def fail(at, label=label):
            if at == label:
                raise StopError(label)
        ingest.CHECKPOINT = fail
        try:
            with pytest.raises(StopError):
                ingest.store(engine, record, "F1", "A")
        finally:
            ingest.CHECKPOINT = None
        assert snapshot(engine) == before, f"changed after a failure at {label!r}"
    stored = ingest.store(engine, record, "F1", "A")
    assert not stored.duplicate
    after = snapshot(engine)
    assert len(after["recordings"]) == len(before["recordings"]) + 1
    assert len(after["lines"]) == len(before["lines"]) + len(record["lines"])


def test_the_same_file_again_stores_nothing_and_says_so(tmp_path, millvib_main):
    path = write_week(tmp_path, 0, None, 1200.0)
    dbfile = tmp_path / "m.db"
    args = ["monitor", "ingest", path, "--machine", "F1", "--position", "A", "--fs", 25600,
            "--speed", 1200, "--db", dbfile]
    first = millvib_main(args)
    assert first.code == 0, first.stderr
    engine = db.connect(str(dbfile))
    before = snapshot(engine)
    again = millvib_main(args)
    assert again.code == 0, again.stderr
    assert "already stored" in again.stderr and "nothing stored" in again.stderr
    assert "0 stored, 1 already stored" in again.stdout
    # A copy under another name is the same recording (the identity is its SHA-256).
    copy = tmp_path / "copy.npy"
    copy.write_bytes(path.read_bytes())
    j = millvib_main([*args[:2], copy, *args[3:], "--json"])
    assert j.code == 0, j.stderr
    d = json.loads(j.stdout)
    assert d["stored"] == [] and d["duplicates"][0]["position"] == "A"
    assert snapshot(engine) == before
    engine.dispose()


def test_a_bad_recording_is_refused_with_one_line_and_stores_nothing(tmp_path, millvib_main):
    import numpy as np

    good = write_week(tmp_path, 0, None, 1200.0)
    bad = tmp_path / "bad.npy"
    x = np.load(good)
    x[100] = np.nan
    np.save(bad, x)
    dbfile = tmp_path / "m.db"
    r = millvib_main(["monitor", "ingest", bad, "--machine", "F1", "--position", "A",
                      "--fs", 25600, "--speed", 1200, "--db", dbfile])
    assert r.code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "bad.npy" in lines[0]
    assert "Traceback" not in r.stderr
    engine = db.connect(str(dbfile))
    assert all(rows == [] for name, rows in snapshot(engine).items()
               if name != "schema_version")
    # With a good one beside it, the good one is stored and the bad one refused (status 2).
    r = millvib_main(["monitor", "ingest", good, bad, "--machine", "F1", "--position", "A",
                      "--fs", 25600, "--speed", 1200, "--db", dbfile, "--workers", "1"])
    assert r.code == 2
    assert "1 stored, 0 already stored, 1 refused" in r.stdout
    assert len(snapshot(engine)["recordings"]) == 1
    engine.dispose()


def _judged(engine):
    """The position's summary, verdicts and events, by time (not by row id)."""
    with engine.connect() as conn:
        pos = conn.execute(sa.select(db.positions)).one()._mapping
        times = dict(conn.execute(sa.select(db.recordings.c.id, db.recordings.c.time)).all())
        verdicts = sorted(conn.execute(sa.select(db.recordings.c.time, db.recordings.c.verdict,
                                                 db.recordings.c.reasons,
                                                 db.recordings.c.baseline)).all())
        events = sorted((e.time, e.subject, e.old, e.new, e.reason, times[e.recording_id])
                        for e in conn.execute(sa.select(db.events)).all())
    judge = json.loads(pos["judge_json"])
    summary = {k: pos[k] for k in ("recordings", "state", "since", "latest_time",
                                   "components_json", "features_json", "limits_json")}
    return summary, judge, verdicts, events


def test_the_latest_recording_judged_alone_equals_the_whole_history_judged(tmp_path,
                                                                          monkeypatch):
    opts = ingest.Options(fs_hz=25600.0, speed_rpm=1200.0)
    snr = [None] * 7 + [-4.0, -1.0, 2.0]
    records = [ingest.analyse_file(str(write_week(tmp_path, w, s, 1200.0)), opts)
               for w, s in enumerate(snr)]
    in_order = db.connect(str(tmp_path / "in-order.db"))
    whole = []
    full = ingest.rejudge
    monkeypatch.setattr(ingest, "rejudge", lambda conn, pid: whole.append(pid) or full(conn, pid))
    for rec in records:
        ingest.store(in_order, rec, "F1", "A")
    # The history is judged whole while the default baseline fills (5 recordings); every
    # later recording, being the latest, alone.
    assert len(whole) == 5
    incremental = _judged(in_order)
    # The whole history judged again gives the same.
    with db.write(in_order) as conn:
        pid = conn.execute(sa.select(db.positions.c.id)).scalar_one()
        ingest.rejudge(conn, pid)
    assert _judged(in_order) == incremental
    # Stored out of time order (the later ones first), the history is judged the same.
    shuffled = db.connect(str(tmp_path / "shuffled.db"))
    for i in (9, 2, 0, 5, 1, 3, 4, 8, 6, 7):
        ingest.store(shuffled, records[i], "F1", "A")
    assert _judged(shuffled) == incremental
    assert incremental[0]["state"] == "alarm"
    in_order.dispose()
    shuffled.dispose()
