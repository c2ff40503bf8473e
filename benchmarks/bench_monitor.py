"""Monitoring benchmark: ``millvib monitor status`` on a database of 100 000 recordings.

    python benchmarks/bench_monitor.py [--recordings 100000] [--positions 1000]
                                       [--db URL] [--repeat 7] [--history 10000]

Fills a fresh database (an SQLite file in a temporary folder, or the PostgreSQL URL of
``--db``, whose monitoring tables are dropped first) by bulk inserts: ``--positions``
positions (machines of 10 positions each) with their summary rows, and ``--recordings``
synthetic recordings spread evenly over them, with features, grades and times, and their
state events. No analysis runs: the figure is the read side. Then times, best of
``--repeat``:

- ``status``: :func:`millvib.monitor.queries.status` (what ``millvib monitor status --json``
  prints), which reads the per-position summary rows only;
- ``status --machine``: the same for one machine;
- ``trend``: one position's whole history (its index on position and time);
- the whole command ``millvib monitor status --json`` run in this process (opening the
  database, checking its schema version, printing the JSON), without the interpreter's
  start;
- the baseline, in the same process: a scan of every recording that derives each position's
  count and latest time by GROUP BY (what a status without the summary rows would need).

It prints absolute times, the ratio of ``status`` to the scan and (SQLite) the ratio of
``status`` on this database to ``status`` on one with a tenth of the recordings over the
same positions (about 1: the summary rows make it independent of the history's length);
the goal is ``status`` within 100 ms at 100 000 recordings. Last (SQLite), the cost of
storing one recording (no analysis) into a position of 1000 and of ``--history``
recordings: the latest one, judged alone from the position's stored confirmation state,
and one older than all, which judges the whole history again.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import tempfile
import time
from collections.abc import Callable
from datetime import datetime, timedelta
from typing import Any

import sqlalchemy as sa

from millvib.monitor import alarms, db, queries

COMPONENTS = list(alarms.COMPONENT_COLUMNS)


def _timed(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def fill(engine: sa.Engine, recordings: int, positions: int, seed: int = 0) -> None:
    rng = random.Random(seed)
    start = datetime(2025, 1, 1)
    per = max(1, recordings // positions)
    with db.write(engine) as conn:
        pos_rows = []
        for i in range(positions):
            comps = {c: {"grade": "not found", "since": start.isoformat()} for c in COMPONENTS}
            feats = {f: {"value": 1.0, "watch": 1.3, "alarm": 1.8, "state": "ok"}
                     for f in alarms.FEATURES}
            pos_rows.append({"id": i + 1, "machine": f"stand-{i // 10:03d}",
                             "position": f"chock-{i % 10}", "recordings": per, "state": "ok",
                             "since": start, "latest_time": start + timedelta(hours=per - 1),
                             "components_json": json.dumps(comps),
                             "features_json": json.dumps(feats), "limits_json": "null"})
        conn.execute(db.positions.insert(), pos_rows)
        batch: list[dict[str, Any]] = []
        events = []
        for k in range(recordings):
            pid = k % positions + 1
            t = start + timedelta(hours=k // positions)
            batch.append({
                "position_id": pid, "sha256": f"{k:064x}", "path": f"rec{k:07d}.wav",
                "time": t, "time_source": "given", "ingested_at": t, "speed_rpm": 600.0,
                "speed_rpm_given": 600.0, "speed_rpm_estimated": None, "fs_hz": 25600.0,
                "duration_s": 10.0, "quantity": "acceleration",
                "rms": rng.lognormvariate(0, 0.05), "peak": rng.lognormvariate(1.4, 0.05),
                "crest": rng.lognormvariate(1.4, 0.05), "kurtosis": rng.lognormvariate(1.1, .05),
                "velocity_rms_mm_s": rng.lognormvariate(0, 0.05), "iso_zone": "A",
                "grade_outer": "not found", "grade_inner": "not found",
                "grade_roller": "not found", "grade_cage": "not found", "baseline": False,
                "verdict": "ok", "reasons": "", "size_json": None, "analysis_json": "{}"})
            if k < positions:
                events.append({"position_id": pid, "recording_id": k + 1, "time": t,
                               "subject": "state", "old": None, "new": "ok",
                               "reason": "nothing raised"})
            if len(batch) == 10_000:
                conn.execute(db.recordings.insert(), batch)
                batch = []
        if batch:
            conn.execute(db.recordings.insert(), batch)
        conn.execute(db.events.insert(), events)


def synthetic_record(k: int, t: datetime) -> dict[str, Any]:
    """What :func:`millvib.monitor.records.analyse_file` returns, without an analysis: 50
    lines and a 4000-point spectrum."""
    import numpy as np

    f = np.linspace(0, 2000, 4000, dtype="<f4")
    return {
        "sha256": f"new{k:061x}", "path": f"new{k}.wav", "time": t, "time_source": "given",
        "speed_rpm": 600.0, "speed_rpm_given": 600.0, "speed_rpm_estimated": None,
        "fs_hz": 25600.0, "duration_s": 10.0, "quantity": "acceleration", "units": "m/s^2",
        "features": {"rms": 1.0, "peak": 4.0, "crest": 4.0, "kurtosis": 3.0,
                     "velocity_rms_mm_s": 1.0},
        "grades": {c: "not found" for c in COMPONENTS},
        "lines": [{"name": "BPFO", "harmonic": h % 5 + 1, "spectrum": "envelope",
                   "expected_hz": 100.0, "frequency_hz": 100.0, "amplitude": 1.0,
                   "snr_db": 3.0, "threshold_db": 12.0, "detected": False}
                  for h in range(50)],
        "spectrum": (f.tobytes(), f.tobytes()), "size": None,
        "analysis": {"line_frequencies_hz": {}, "components": []}, "notes": []}


def store_costs(url: str, history: int, repeat: int) -> tuple[float, float]:
    """Seconds to store one recording into a position holding ``history`` recordings: the
    latest (judged alone) and one older than all (the whole history judged again)."""
    from millvib.monitor import ingest

    engine = db.connect(url)
    fill(engine, history, 1)
    first = datetime(2025, 1, 1)
    ingest.store(engine, synthetic_record(0, first + timedelta(hours=history)), "stand-000",
                 "chock-0")  # the summary's confirmation state, as an ingest leaves it
    late = [first + timedelta(hours=history + 1 + k) for k in range(repeat)]
    t_latest = min(_timed(lambda t=t, k=k: ingest.store(
        engine, synthetic_record(1 + k, t), "stand-000", "chock-0"), 1)[0]
        for k, t in enumerate(late))
    t_old = min(_timed(lambda k=k: ingest.store(
        engine, synthetic_record(100 + k, first - timedelta(hours=1 + k)), "stand-000",
        "chock-0"), 1)[0] for k in range(repeat))
    engine.dispose()
    return t_latest, t_old


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--recordings", type=int, default=100_000)
    ap.add_argument("--positions", type=int, default=1000)
    ap.add_argument("--db", default=None, help="PostgreSQL URL (default: a temporary SQLite)")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--history", type=int, default=10_000,
                    help="recordings of the one position the store cost is measured on")
    args = ap.parse_args()
    print(f"load average at start: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    with tempfile.TemporaryDirectory() as tmp:
        url = args.db or os.path.join(tmp, "bench.db")
        if args.db:
            e = sa.create_engine(db.normalise_url(args.db))
            with e.begin() as conn:
                db.metadata.drop_all(conn)
            e.dispose()
        engine = db.connect(url)
        t0 = time.perf_counter()
        fill(engine, args.recordings, args.positions)
        print(f"{engine.url.get_backend_name()}: {args.recordings} recordings over "
              f"{args.positions} positions inserted in {time.perf_counter() - t0:.1f} s")
        engine.dispose()
        engine = db.connect(url)  # a fresh engine, as a new command would open

        def scan() -> Any:
            r = db.recordings
            with engine.connect() as conn:
                return conn.execute(sa.select(r.c.position_id, sa.func.count(),
                                              sa.func.max(r.c.time))
                                    .group_by(r.c.position_id)).all()

        t_scan, rows = _timed(scan, args.repeat)
        t_status, st = _timed(lambda: queries.status(engine), args.repeat)
        t_machine, sm = _timed(lambda: queries.status(engine, "stand-042"), args.repeat)
        t_trend, tr = _timed(lambda: queries.trend(engine, "stand-042", "chock-3"),
                             args.repeat)
        def command() -> int:
            import contextlib
            import io

            from millvib.cli import main as cli_main

            with contextlib.redirect_stdout(io.StringIO()) as buf:
                code = cli_main(["monitor", "status", "--json", "--db", url])
            assert code == 0 and len(json.loads(buf.getvalue())["positions"]) == args.positions
            return code

        command()  # loads the command-line modules once
        t_cli, _ = _timed(command, args.repeat)
        assert len(rows) == len(st["positions"]) == args.positions
        assert sum(p["recordings"] for p in st["positions"]) == \
            args.positions * (args.recordings // args.positions)
        print(f"status (all {len(st['positions'])} positions): {1e3 * t_status:.1f} ms "
              f"(goal: 100 ms)")
        print(f"'millvib monitor status --json' in this process (open the database, read, "
              f"print): {1e3 * t_cli:.1f} ms")
        print(f"status --machine ({len(sm['positions'])} positions): {1e3 * t_machine:.2f} ms")
        print(f"trend of one position ({len(tr['recordings'])} recordings): "
              f"{1e3 * t_trend:.1f} ms")
        print(f"baseline: scan of all recordings by position: {1e3 * t_scan:.1f} ms")
        print(f"ratio status / scan: {t_status / t_scan:.3f}")
        engine.dispose()
        if not args.db:
            small_url = os.path.join(tmp, "small.db")
            small = db.connect(small_url)
            fill(small, args.recordings // 10, args.positions)
            t_small, _ = _timed(lambda: queries.status(small), args.repeat)
            small.dispose()
            print(f"status with {args.recordings // 10} recordings over the same positions: "
                  f"{1e3 * t_small:.1f} ms; ratio {args.recordings} / "
                  f"{args.recordings // 10} recordings: {t_status / t_small:.2f} "
                  "(1: independent of the history's length)")
            for n in (1000, args.history):
                t_latest, t_old = store_costs(os.path.join(tmp, f"history{n}.db"), n,
                                              min(args.repeat, 3))
                print(f"store into a position of {n} recordings: the latest {1e3 * t_latest:.1f}"
                      f" ms (judged alone), an older one {1e3 * t_old:.1f} ms (the history "
                      "judged again)")


if __name__ == "__main__":
    main()
