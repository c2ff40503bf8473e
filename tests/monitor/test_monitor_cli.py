"""The ``millvib monitor`` commands as a user types them: a folder on several processes with
its progress line, times, baselines, trends, errors of one line, the schema version and its
migration; and the alarm rules on hand-made sequences."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sqlalchemy as sa
from monitor_history import write_week

from millvib.monitor import alarms, db


def _ingest(main, path, dbfile, *extra):
    return main(["monitor", "ingest", path, "--machine", "F1", "--position", "A", "--fs",
                 25600, "--speed", 1200, "--db", dbfile, *extra])


def test_a_folder_on_two_processes_with_a_progress_line(tmp_path, millvib_main):
    folder = tmp_path / "rec"
    for w in range(3):
        write_week(folder, w, None, 1200.0)
    r = _ingest(millvib_main, folder, tmp_path / "m.db", "--workers", "2")
    assert r.code == 0, r.stderr
    assert "F1/A: 3 stored, 0 already stored, 0 refused; state ok" in r.stdout
    progress = [ln for ln in r.stderr.splitlines() if ln.startswith("analysing:")]
    assert progress and progress[-1].startswith("analysing: 100%")
    t = json.loads(millvib_main(["monitor", "trend", "--machine", "F1", "--position", "A",
                                 "--db", tmp_path / "m.db", "--json"]).stdout)
    assert [r["path"].rsplit("/", 1)[1] for r in t["recordings"]] == [
        "week00.npy", "week01.npy", "week02.npy"]


def test_the_time_option(tmp_path, millvib_main):
    a, b = write_week(tmp_path, 0, None, 1200.0), write_week(tmp_path, 1, None, 1200.0)
    dbfile = tmp_path / "m.db"
    r = _ingest(millvib_main, a, dbfile, "--time", "2026-03-01T07:30:00+01:00")
    assert r.code == 0, r.stderr
    t = json.loads(millvib_main(["monitor", "trend", "--machine", "F1", "--position", "A",
                                 "--db", dbfile, "--json"]).stdout)
    assert t["recordings"][0]["time"] == "2026-03-01T06:30:00"
    bad = _ingest(millvib_main, b, dbfile, "--time", "yesterday")
    assert bad.code == 2
    assert bad.stderr.strip() == ("error: --time = 'yesterday': not an ISO 8601 time; allowed "
                                  "e.g. 2026-03-01T06:00:00 or 2026-03-01T06:00:00+01:00")
    two = millvib_main(["monitor", "ingest", a, b, "--machine", "F1", "--position", "A",
                        "--time", "2026-03-01T06:00:00", "--db", dbfile])
    assert two.code == 2 and "--time = '2026-03-01T06:00:00': allowed only with one" in \
        two.stderr


def test_an_explicit_baseline_sets_the_limits(tmp_path, millvib_main):
    dbfile = tmp_path / "m.db"
    for w in range(6):
        r = _ingest(millvib_main, write_week(tmp_path, w, None, 1200.0), dbfile, "--time",
                    f"2026-01-{w + 1:02d}T00:00:00")
        assert r.code == 0, r.stderr
    common = ["--machine", "F1", "--position", "A", "--db", dbfile]
    few = millvib_main(["monitor", "baseline", *common, "--from", "2026-01-02", "--to",
                        "2026-01-03"])
    assert few.code == 2
    assert "holds 2 recordings of F1/A; allowed a range with at least 3" in few.stderr
    ok = millvib_main(["monitor", "baseline", *common, "--from", "2026-01-03", "--to",
                       "2026-01-05T12:00", "--json"])
    assert ok.code == 0, ok.stderr
    assert json.loads(ok.stdout)["recordings"] == 3
    t = json.loads(millvib_main(["monitor", "trend", *common, "--json"]).stdout)
    assert [r["baseline"] for r in t["recordings"]] == [False, False, True, True, True, False]
    # The documented rule by hand: exp(mean + k max(std, floor)) of the log feature.
    for name in alarms.FEATURES:
        logs = np.log([r[name] for r in t["recordings"][2:5]])
        s = max(np.std(logs, ddof=1), 0.1)
        assert t["limits"][name]["watch"] == pytest.approx(math.exp(logs.mean() + 3 * s))
        assert t["limits"][name]["alarm"] == pytest.approx(math.exp(logs.mean() + 6 * s))
    # Without --from/--to: back to the first five.
    back = millvib_main(["monitor", "baseline", *common, "--json"])
    assert json.loads(back.stdout)["recordings"] == alarms.DEFAULT_BASELINE


def test_errors_are_one_line(tmp_path, millvib_main):
    dbfile = tmp_path / "m.db"
    missing = millvib_main(["monitor", "status", "--db", dbfile])
    assert missing.code == 2 and "no such database file" in missing.stderr
    assert not dbfile.exists()
    assert _ingest(millvib_main, write_week(tmp_path, 0, None, 1200.0), dbfile).code == 0
    cases = {
        ("trend", "--machine", "F1", "--position", "Z"):
            "--machine 'F1' --position 'Z': no such position; known: F1/A",
        ("trend", "--machine", "F1", "--position", "A", "--feature", "loudness"):
            "--feature = 'loudness': allowed one of rms, peak",
        ("ingest", tmp_path / "week00.npy", "--machine", " ", "--position", "A"):
            "--machine = ' ': allowed a non-empty name",
        ("report", "--out", tmp_path / "r.pdf"): "--out = ",
        ("ingest", tmp_path / "week00.npy", "--machine", "F1", "--position", "A",
         "--budget", "20"): "--budget = 20: allowed only with --size",
        ("ingest", tmp_path / "week00.npy", "--machine", "F1", "--position", "A",
         "--size", "--budget", "2"): "--budget = 2: allowed an integer 8..100000",
        ("ingest", tmp_path / "nothing.npy", "--machine", "F1", "--position", "A",
         "--fs", "25600", "--speed", "1200"): "does not exist",
    }
    for args, text in cases.items():
        r = millvib_main(["monitor", *args, "--db", dbfile])
        assert r.code == 2, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and text in r.stderr, r.stderr
    s = millvib_main(["monitor", "status", "--db", dbfile])
    assert s.code == 0 and "F1" in s.stdout and "ok" in s.stdout


def test_the_schema_version_and_its_migration(tmp_path, millvib_main, monkeypatch):
    dbfile = tmp_path / "m.db"
    assert _ingest(millvib_main, write_week(tmp_path, 0, None, 1200.0), dbfile).code == 0

    def add_note(conn):
        conn.exec_driver_sql("ALTER TABLE recordings ADD COLUMN note TEXT")

    monkeypatch.setattr(db, "SCHEMA_VERSION", 2)
    monkeypatch.setitem(db.MIGRATIONS, 1, add_note)
    old = millvib_main(["monitor", "status", "--db", dbfile])
    assert old.code == 2 and "schema version 1, this millvib reads version 2; run " \
        "'millvib monitor migrate" in old.stderr
    m = millvib_main(["monitor", "migrate", "--db", dbfile, "--json"])
    assert m.code == 0, m.stderr
    assert json.loads(m.stdout) == {"from_version": 1, "to_version": 2}
    engine = sa.create_engine(f"sqlite:///{dbfile}")
    with engine.connect() as conn:
        cols = [c["name"] for c in sa.inspect(conn).get_columns("recordings")]
        assert "note" in cols
        assert conn.execute(sa.text("select version from schema_version")).scalar() == 2
        conn.execute(sa.text("update schema_version set version = 99"))
        conn.commit()
    engine.dispose()
    new = millvib_main(["monitor", "status", "--db", dbfile])
    assert new.code == 2 and "schema version 99" in new.stderr and "newer" in new.stderr


def _rows(levels):
    from datetime import datetime, timedelta

    t0 = datetime(2026, 1, 1)
    rows = []
    for i, grade in enumerate(levels):
        rows.append({"id": i + 1, "time": t0 + timedelta(days=i), "rms": 1.0, "peak": 3.0,
                     "crest": 3.0, "kurtosis": 3.0, "velocity_rms_mm_s": 1.0,
                     "grade_outer": grade, "grade_inner": "not found",
                     "grade_roller": "not found", "grade_cage": "not found"})
    return rows


def test_one_noisy_recording_does_not_change_the_state():
    seq = ["not found", "clear", "not found", "probable", "not found", "clear", "clear",
           "not found", "not found"]
    r = alarms.replay(_rows(seq), None)
    assert [v for v, _ in r.verdicts] == ["ok", "alarm", "ok", "watch", "ok", "alarm", "alarm",
                                          "ok", "ok"]
    states = [(e["old"], e["new"], e["recording_id"]) for e in r.events
              if e["subject"] == "state"]
    # Confirmed by the second of two agreeing recordings, dated by the first of them.
    assert states == [(None, "ok", 1), ("ok", "alarm", 7), ("alarm", "ok", 9)]
    alarm = next(e for e in r.events if e["new"] == "alarm")
    assert alarm["time"].day == 6
    assert r.state.value == "ok" and r.components["outer race"].value == "not found"


def test_features_and_zones_raise_their_levels():
    lim = alarms.limits_from({"rms": [1.0, 1.0, 1.0]})
    # A spread of zero is taken as 0.1 in log units: limits e^0.3 and e^0.6 above the mean.
    assert lim["rms"]["watch"] == pytest.approx(math.exp(0.3))
    assert lim["rms"]["alarm"] == pytest.approx(math.exp(0.6))
    grades = {c: "not found" for c in alarms.COMPONENT_COLUMNS}
    base = {"rms": 1.0, "velocity_rms_mm_s": 1.0}
    assert alarms.verdict(base, grades, lim) == ("ok", [])
    assert alarms.verdict({**base, "rms": 1.4}, grades, lim)[0] == "watch"
    assert alarms.verdict({**base, "rms": 1.9}, grades, lim)[0] == "alarm"
    # ISO 10816-3, group 1 rigid: C above 4.5 mm/s, D above 7.1 mm/s.
    assert alarms.verdict({**base, "velocity_rms_mm_s": 5.0}, grades, lim) == (
        "watch", ["ISO 10816-3 zone C"])
    assert alarms.verdict({**base, "velocity_rms_mm_s": 7.2}, grades, lim)[0] == "alarm"
    assert alarms.verdict(base, {**grades, "inner race": "probable"}, lim) == (
        "watch", ["inner race probable"])


def test_the_time_a_file_carries(tmp_path):
    from datetime import datetime

    from millvib.monitor.records import file_time

    mat = tmp_path / "rec.mat"
    header = b"MATLAB 5.0 MAT-file, Platform: GLNXA64, Created on: Mon Mar  2 06:00:00 2026"
    mat.write_bytes(header.ljust(116, b" ") + b"\0" * 12)
    assert file_time(mat) == (datetime(2026, 3, 2, 6, 0, 0), "file")
    other = tmp_path / "rec.npy"
    other.write_bytes(b"x")
    import os

    os.utime(other, (1767225600, 1767225600))  # 2026-01-01T00:00:00Z
    assert file_time(other) == (datetime(2026, 1, 1), "mtime")
