"""Two processes ingesting into the same database (SQLite, PostgreSQL) at once lose
nothing: the second one's transaction starts while the first one's is open (the first
waits at a checkpoint until the second reports it is about to begin), waits for it, and
both recordings end up stored whole, with the position's summary counting both."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import sqlalchemy as sa
from monitor_history import until, write_week

from millvib.monitor import db, queries

WORKER = Path(__file__).with_name("ingest_worker.py")


def test_two_writers_at_once_lose_nothing(tmp_path, database):
    url = database
    db.connect(url).dispose()
    a_file = write_week(tmp_path, 0, None, 1200.0)
    b_file = write_week(tmp_path, 1, None, 1200.0)
    cmd = [sys.executable, str(WORKER), url]
    with subprocess.Popen([*cmd, str(a_file), "A", "line 3"], stdin=subprocess.PIPE,
                          stdout=subprocess.PIPE, text=True) as a:
        until(a, "PAUSED")            # A holds the write transaction
        with subprocess.Popen([*cmd, str(b_file), "A"], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True) as b:
            until(b, "CHECK begin")   # B is about to open its own
            a.stdin.write("\n")
            a.stdin.flush()
            done_a = until(a, "DONE")
            done_b = until(b, "DONE")
    assert a.returncode == 0 and b.returncode == 0
    assert "duplicate=False" in done_a and "duplicate=False" in done_b
    engine = db.connect(url)
    with engine.connect() as conn:
        n = conn.execute(sa.select(sa.func.count()).select_from(db.recordings)).scalar()
        lines = conn.execute(sa.select(sa.func.count()).select_from(db.lines)).scalar()
    st = queries.status(engine)
    engine.dispose()
    assert n == 2
    assert lines > 0 and lines % 2 == 0
    (pos,) = st["positions"]
    assert pos["recordings"] == 2 and pos["state"] == "ok"
