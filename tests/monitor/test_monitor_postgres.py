"""The same ingest, duplicate, refusal, fault injection and status against a real
PostgreSQL server (the one ``.ci/start-postgres`` starts, or MILLVIB_TEST_PG_URL)."""

from __future__ import annotations

import json
import sqlite3

import pytest
from monitor_history import snapshot, write_week
from test_monitor_transactions import StopError

from millvib.monitor import db, ingest


def test_ingest_status_and_duplicates_on_postgresql(empty_postgres, tmp_path, millvib_main):
    files = [write_week(tmp_path, w, None, 1200.0 + 3 * w) for w in range(3)]
    common = ["--machine", "F1", "--position", "A", "--fs", 25600, "--db", empty_postgres]
    for f, w in zip(files, range(3), strict=True):
        r = millvib_main(["monitor", "ingest", f, "--speed", 1200.0 + 3 * w, *common])
        assert r.code == 0, r.stderr
    again = millvib_main(["monitor", "ingest", files[1], "--speed", 1203, *common])
    assert again.code == 0 and "already stored" in again.stderr
    s = millvib_main(["monitor", "status", "--db", empty_postgres, "--json"])
    assert s.code == 0, s.stderr
    (pos,) = json.loads(s.stdout)["positions"]
    assert pos["recordings"] == 3 and pos["state"] == "ok"
    assert pos["components"]["outer race"]["grade"] == "not found"

    # The same history in SQLite gives the same status.
    lite = tmp_path / "m.db"
    for f, w in zip(files, range(3), strict=True):
        millvib_main(["monitor", "ingest", f, "--speed", 1200.0 + 3 * w, *common[:-2],
                      "--db", lite])
    s2 = millvib_main(["monitor", "status", "--db", lite, "--json"])
    assert json.loads(s2.stdout) == json.loads(s.stdout)
    assert sqlite3.connect(lite).execute("select count(*) from lines").fetchone()[0] > 0


@pytest.mark.parametrize("label", ["recording", "line 12", "events", "position summary"])
def test_a_failure_inside_the_transaction_leaves_postgresql_as_it_was(empty_postgres,
                                                                      tmp_path, label):
    engine = db.connect(empty_postgres)
    opts = ingest.Options(fs_hz=25600.0, speed_rpm=1200.0)
    ingest.store(engine, ingest.analyse_file(str(write_week(tmp_path, 0, None, 1200.0)),
                                             opts), "F1", "A")
    record = ingest.analyse_file(str(write_week(tmp_path, 1, -4.0, 1200.0)), opts)
    before = snapshot(engine)

    def fail(at):
        if at == label:
            raise StopError(at)
    ingest.CHECKPOINT = fail
    try:
        with pytest.raises(StopError):
            ingest.store(engine, record, "F1", "A")
    finally:
        ingest.CHECKPOINT = None
    assert snapshot(engine) == before
    assert not ingest.store(engine, record, "F1", "A").duplicate
    assert len(snapshot(engine)["recordings"]) == 2
    engine.dispose()


def test_a_bad_url_is_one_line(millvib_main):
    r = millvib_main(["monitor", "status", "--db", "postgresql://nobody@127.0.0.1:1/none"])
    assert r.code == 2
    assert r.stderr.startswith("error: --db = 'postgresql://nobody@127.0.0.1:1/none': cannot "
                               "open the database")
    assert len(r.stderr.strip().splitlines()) == 1
