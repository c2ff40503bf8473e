"""Helpers of the monitoring tests: a synthetic history of one bearing written as files (the
diagnosis tests' generator), ``millvib`` run in this process, and where a PostgreSQL server
is."""

from __future__ import annotations

import importlib.util
import os
import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "diagnosis"))

from bearing_signals import bearing_signal  # noqa: E402


def _diagnosis_runner():
    # The diagnosis tests' in-process runner of ``millvib`` (one copy for both folders).
    spec = importlib.util.spec_from_file_location("diagnosis_conftest",
                                                  HERE.parent / "diagnosis" / "conftest.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod.run_main


run_main = _diagnosis_runner()

FS = 25600.0
NOMINAL_RPM = 1200.0
#: Monday of the first week of the synthetic history (UTC).
START = datetime(2026, 1, 5, 6, 0, 0)


def week_signal(week: int, snr_db: float | None, speed_rpm: float, seed: int = 0
                ) -> np.ndarray:
    """One weekly recording: shaft harmonics and unit white noise (the generator's healthy
    signal at 0 dB), plus, for a fault, the generator's outer-race part (unit RMS, noise
    removed) scaled to ``snr_db`` against that noise."""
    base = bearing_signal("healthy", fs=FS, speed_rpm=speed_rpm, snr_db=0.0,
                          seed=100 + week + 1000 * seed)
    if snr_db is None:
        return base
    fault = bearing_signal("outer", fs=FS, speed_rpm=speed_rpm, snr_db=300.0,
                           shaft_amplitude=0.0, seed=200 + week + 1000 * seed)
    return base + 10.0 ** (snr_db / 20.0) * fault


def write_week(folder: Path, week: int, snr_db: float | None, speed_rpm: float,
               seed: int = 0) -> Path:
    """The recording of ``week`` as .npy, its modification time that week's Monday;
    ``seed`` tells apart the recordings of different positions."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"week{week:02d}.npy"
    np.save(path, week_signal(week, snr_db, speed_rpm, seed))
    t = (START + timedelta(weeks=week)).replace(tzinfo=UTC).timestamp()
    os.utime(path, (t, t))
    return path


def find_postgres() -> tuple[str | None, str]:
    """A PostgreSQL URL for the tests and, without one, why."""
    url = os.environ.get("MILLVIB_TEST_PG_URL")
    if url:
        return url, ""
    script = HERE.parents[1] / ".ci" / "start-postgres"
    import shutil
    import subprocess

    if shutil.which("pg_ctlcluster") is None or os.geteuid() != 0:
        return None, ("no PostgreSQL server: MILLVIB_TEST_PG_URL is not set and none can be "
                      "started here (.ci/start-postgres needs root and Debian's postgresql)")
    found = subprocess.run([str(script)], capture_output=True, text=True).stdout.strip()
    if not found:
        return None, "no PostgreSQL server: .ci/start-postgres could not start one"
    return found, ""


def make_history(folder: Path, weeks: int):
    """A database in ``folder`` with ``weeks`` healthy weeks stored for F1/A, and the
    analysed record (an outer-race fault at -4 dB) and path of the next week."""
    from millvib.monitor import db, ingest

    url = str(folder / "m.db")
    engine = db.connect(url)
    opts = ingest.Options(fs_hz=25600.0, speed_rpm=1200.0)
    for w in range(weeks):
        rec = ingest.analyse_file(str(write_week(folder, w, None, 1200.0)), opts)
        ingest.store(engine, rec, "F1", "A")
    path = write_week(folder, weeks, -4.0, 1200.0)
    return url, engine, ingest.analyse_file(str(path), opts), path


def snapshot(engine):
    import sqlalchemy as sa

    from millvib.monitor import db

    """Every row of every table, sorted: equal snapshots are equal databases."""
    with engine.connect() as conn:
        return {name: sorted(map(tuple, conn.execute(sa.select(t)).all()), key=repr)
                for name, t in db.metadata.tables.items()}


def until(proc, prefix):
    """Read the process's stdout up to the first line starting with ``prefix``."""
    for line in proc.stdout:
        if line.startswith(prefix):
            return line
    raise AssertionError(f"process ended before printing {prefix!r}")
