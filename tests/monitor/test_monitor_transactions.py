"""Writes are whole or absent: an exception at any step of an ingest's transaction, or the
process killed while it waits at a step, leaves the database as it was; a file already
stored is not stored again; a bad recording is refused with one line and stores nothing."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
import sqlalchemy as sa
from monitor_history import write_week

from millvib.monitor import db, ingest

WORKER = Path(__file__).with_name("ingest_worker.py")


def snapshot(engine):
    """Every row of every table, sorted: equal snapshots are equal databases."""
    with engine.connect() as conn:
        return {name: sorted(map(tuple, conn.execute(sa.select(t)).all()), key=repr)
                for name, t in db.metadata.tables.items()}


class StopError(Exception):
    pass


@pytest.fixture
def history(tmp_path):
    """A database with two stored weeks and the analysed record of a third."""
    url = str(tmp_path / "m.db")
    engine = db.connect(url)
    opts = ingest.Options(fs_hz=25600.0, speed_rpm=1200.0)
    for w in (0, 1):
        rec = ingest.analyse_file(str(write_week(tmp_path, w, None, 1200.0)), opts)
        ingest.store(engine, rec, "F1", "A")
    third = write_week(tmp_path, 2, -4.0, 1200.0)
    yield url, engine, ingest.analyse_file(str(third), opts), third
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
    assert len(after["recordings"]) == 3
    assert len(after["lines"]) == len(before["lines"]) + len(record["lines"])


@pytest.mark.parametrize("label", ["line 7", "events"])
def test_a_process_killed_inside_its_transaction_leaves_the_database_as_it_was(
        history, label):
    url, engine, _, third = history
    before = snapshot(engine)
    with subprocess.Popen([sys.executable, str(WORKER), url, str(third), "A", label],
                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) as proc:
        paused = any(line.startswith("PAUSED") for line in proc.stdout)
        proc.kill()
    assert paused, f"the worker ended without reaching {label!r}"
    assert proc.returncode != 0
    assert snapshot(engine) == before
    # The database is usable, and the same recording is stored whole afterwards.
    proc = subprocess.run([sys.executable, str(WORKER), url, str(third), "A"],
                          capture_output=True, text=True, check=True)
    assert "duplicate=False" in proc.stdout
    assert len(snapshot(engine)["recordings"]) == 3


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
