"""A process killed while it waits inside its ingest's transaction (at a checkpoint it
reports on stdout) leaves the database as it was; the same recording is then stored whole."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from monitor_history import make_history, snapshot

from millvib.monitor import ingest

WORKER = Path(__file__).with_name("ingest_worker.py")


@pytest.mark.parametrize(("label", "weeks"), [("line 7", 2), ("events", 5)])
def test_a_process_killed_inside_its_transaction_leaves_the_database_as_it_was(
        tmp_path, label, weeks):
    url, engine, record, third = make_history(tmp_path, weeks)
    before = snapshot(engine)
    with subprocess.Popen([sys.executable, str(WORKER), url, str(third), "A", label],
                          stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True) as proc:
        paused = any(line.startswith("PAUSED") for line in proc.stdout)
        proc.kill()
    assert paused, f"the worker ended without reaching {label!r}"
    assert proc.returncode != 0
    assert snapshot(engine) == before
    # The database is usable, and the same recording is stored whole afterwards.
    assert not ingest.store(engine, record, "F1", "A").duplicate
    after = snapshot(engine)
    assert len(after["recordings"]) == len(before["recordings"]) + 1
    assert len(after["lines"]) == len(before["lines"]) + len(record["lines"])
    engine.dispose()
