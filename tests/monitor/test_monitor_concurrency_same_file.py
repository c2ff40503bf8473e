"""The same file stored by two processes at once (for two positions) is stored once: the
second waits for the first's transaction and then finds it (SQLite), or, having looked
before the first committed, is refused by the unique SHA-256 and reports the file as
already stored (PostgreSQL)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import sqlalchemy as sa
from monitor_history import until, write_week

from millvib.monitor import db

WORKER = Path(__file__).with_name("ingest_worker.py")


def test_the_same_file_from_two_processes_is_stored_once(tmp_path, database):
    db.connect(database).dispose()
    path = write_week(tmp_path, 0, None, 1200.0)
    cmd = [sys.executable, str(WORKER), database, str(path)]
    with subprocess.Popen([*cmd, "A", "line 3"], stdin=subprocess.PIPE,
                          stdout=subprocess.PIPE, text=True) as a:
        until(a, "PAUSED")
        with subprocess.Popen([*cmd, "B"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              text=True) as b:
            # SQLite: B waits at BEGIN for A's lock. PostgreSQL: B gets as far as its own
            # position's row, having found no such file, and its insert of the recording
            # then waits for A's uncommitted one.
            until(b, "CHECK begin" if database.endswith(".db") else "CHECK position")
            a.stdin.write("\n")
            a.stdin.flush()
            done_a = until(a, "DONE")
            done_b = until(b, "DONE")
    assert a.returncode == 0 and b.returncode == 0
    assert "duplicate=False" in done_a and "duplicate=True" in done_b
    engine = db.connect(database)
    with engine.connect() as conn:
        rows = conn.execute(sa.select(db.recordings.c.position_id)).all()
        positions = conn.execute(sa.select(db.positions.c.position,
                                           db.positions.c.recordings)).all()
    engine.dispose()
    assert len(rows) == 1
    assert dict(positions).get("A") == 1 and dict(positions).get("B", 0) == 0
