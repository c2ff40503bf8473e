"""The monitoring database: one schema for SQLite and PostgreSQL (SQLAlchemy Core), its
version and the migration step.

Tables:

- ``schema_version``: one row, the version of this schema the database holds.
- ``positions``: one row per (machine, position) with everything ``status`` prints, kept up
  to date by every ingest inside the same transaction (so ``status`` reads one row per
  position and never scans the recordings): count, state and since when, each component's
  grade and since when, the latest features against their limits, the baseline's definition.
- ``recordings``: one row per ingested file (SHA-256 identity, path, time, speeds, the
  features, the grades, the ISO velocity zone, the fit of ``identify`` when asked), indexed
  by (position, time).
- ``lines``: every harmonic and sideband searched in a recording, with amplitude and SNR.
- ``spectra``: the squared envelope spectrum of each position's latest recording.
- ``events``: every change of a position's state or of a component's grade.

Writes go through :func:`write` (one transaction; on SQLite ``BEGIN IMMEDIATE`` in WAL mode
with a busy timeout, so that two processes ingesting at once wait for each other instead of
failing; on PostgreSQL the position's row is locked for the update).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import sqlalchemy as sa
from sqlalchemy.engine import Connection, Engine

from millvib.errors import MillvibError

#: Version of the schema this code writes; :data:`MIGRATIONS` takes older ones to it.
SCHEMA_VERSION = 1
#: The database used when ``--db`` is not given: an SQLite file in the working folder.
DEFAULT_DB = "millvib-monitor.db"
#: How long a writer waits for another one's transaction on SQLite [ms].
SQLITE_BUSY_TIMEOUT_MS = 60_000

metadata = sa.MetaData()

schema_version = sa.Table(
    "schema_version", metadata,
    sa.Column("version", sa.Integer, nullable=False),
)

positions = sa.Table(
    "positions", metadata,
    sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("machine", sa.String(200), nullable=False),
    sa.Column("position", sa.String(200), nullable=False),
    sa.Column("recordings", sa.Integer, nullable=False, default=0),
    sa.Column("state", sa.String(16)),
    sa.Column("since", sa.DateTime),
    sa.Column("latest_time", sa.DateTime),
    sa.Column("latest_recording_id", sa.Integer),
    #: JSON: {component: {"grade", "since"}}
    sa.Column("components_json", sa.Text, nullable=False, default="{}"),
    #: JSON: {feature: {"value", "watch", "alarm", "state", ...}} of the latest recording
    sa.Column("features_json", sa.Text, nullable=False, default="{}"),
    #: JSON: {feature: {"mean", "std", "watch", "alarm"}} or "null" before a baseline exists
    sa.Column("limits_json", sa.Text, nullable=False, default="null"),
    sa.Column("baseline_from", sa.DateTime),
    sa.Column("baseline_to", sa.DateTime),
    #: JSON of the confirmation's state (:class:`millvib.monitor.alarms.Judge`), so that a
    #: recording later than all others is judged without reading the history again
    sa.Column("judge_json", sa.Text),
    sa.UniqueConstraint("machine", "position", name="uq_positions_machine_position"),
)

recordings = sa.Table(
    "recordings", metadata,
    sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("position_id", sa.Integer, sa.ForeignKey("positions.id"), nullable=False),
    sa.Column("sha256", sa.String(64), nullable=False),
    sa.Column("path", sa.Text, nullable=False),
    sa.Column("time", sa.DateTime, nullable=False),
    sa.Column("time_source", sa.String(16), nullable=False),
    sa.Column("ingested_at", sa.DateTime, nullable=False),
    sa.Column("speed_rpm", sa.Float, nullable=False),
    sa.Column("speed_rpm_given", sa.Float),
    sa.Column("speed_rpm_estimated", sa.Float),
    sa.Column("fs_hz", sa.Float, nullable=False),
    sa.Column("duration_s", sa.Float, nullable=False),
    sa.Column("quantity", sa.String(16), nullable=False),
    sa.Column("rms", sa.Float),
    sa.Column("peak", sa.Float),
    sa.Column("crest", sa.Float),
    sa.Column("kurtosis", sa.Float),
    sa.Column("velocity_rms_mm_s", sa.Float),
    sa.Column("iso_zone", sa.String(1)),
    sa.Column("grade_outer", sa.String(16)),
    sa.Column("grade_inner", sa.String(16)),
    sa.Column("grade_roller", sa.String(16)),
    sa.Column("grade_cage", sa.String(16)),
    sa.Column("baseline", sa.Boolean, nullable=False, default=False),
    #: the recording's own verdict before confirmation: ok, watch, alarm
    sa.Column("verdict", sa.String(16)),
    sa.Column("reasons", sa.Text),
    #: JSON of identify's estimate {key: {"value", "low", "high"}}, or NULL
    sa.Column("size_json", sa.Text),
    #: JSON of the rest of the analysis (band, detected, notes, line frequencies)
    sa.Column("analysis_json", sa.Text, nullable=False),
    sa.UniqueConstraint("sha256", name="uq_recordings_sha256"),
    sa.Index("ix_recordings_position_time", "position_id", "time"),
)

lines = sa.Table(
    "lines", metadata,
    sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("recording_id", sa.Integer, sa.ForeignKey("recordings.id"), nullable=False),
    sa.Column("name", sa.String(16), nullable=False),
    sa.Column("harmonic", sa.Integer, nullable=False),
    sa.Column("sideband", sa.Integer, nullable=False),
    sa.Column("spectrum", sa.String(16), nullable=False),
    sa.Column("expected_hz", sa.Float),
    sa.Column("frequency_hz", sa.Float),
    sa.Column("amplitude", sa.Float),
    sa.Column("snr_db", sa.Float),
    sa.Column("threshold_db", sa.Float),
    sa.Column("detected", sa.Boolean, nullable=False),
    sa.Index("ix_lines_recording", "recording_id"),
)

spectra = sa.Table(
    "spectra", metadata,
    sa.Column("recording_id", sa.Integer, sa.ForeignKey("recordings.id"), primary_key=True),
    sa.Column("position_id", sa.Integer, sa.ForeignKey("positions.id"), nullable=False),
    #: float32 little-endian bytes of the frequencies [Hz] and the amplitudes
    sa.Column("frequency", sa.LargeBinary, nullable=False),
    sa.Column("amplitude", sa.LargeBinary, nullable=False),
    sa.Column("units", sa.String(32), nullable=False),
    sa.Index("ix_spectra_position", "position_id"),
)

events = sa.Table(
    "events", metadata,
    sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
    sa.Column("position_id", sa.Integer, sa.ForeignKey("positions.id"), nullable=False),
    sa.Column("recording_id", sa.Integer, sa.ForeignKey("recordings.id"), nullable=False),
    sa.Column("time", sa.DateTime, nullable=False),
    #: "state" or a component name
    sa.Column("subject", sa.String(32), nullable=False),
    sa.Column("old", sa.String(16)),
    sa.Column("new", sa.String(16), nullable=False),
    sa.Column("reason", sa.Text, nullable=False),
    sa.Index("ix_events_position_time", "position_id", "time"),
)

#: version -> step that takes a database of that version to the next one (on a connection
#: inside the migration's transaction). Empty while the schema is at its first version.
MIGRATIONS: dict[int, Callable[[Connection], None]] = {}


def normalise_url(url: str) -> str:
    """A database URL for SQLAlchemy: a plain path is an SQLite file; ``postgresql://`` uses
    psycopg 3."""
    if "://" not in url:
        return "sqlite:///" + os.path.abspath(url)
    if url.startswith("postgresql://") or url.startswith("postgres://"):
        return "postgresql+psycopg://" + url.split("://", 1)[1]
    return url


def _sqlite_pragmas(dbapi_connection: Any, _record: Any) -> None:
    # The driver's own transaction handling is off; ``_sqlite_begin`` issues BEGIN IMMEDIATE,
    # so a writer takes the lock when it starts, and a second writer waits (busy timeout).
    dbapi_connection.isolation_level = None
    cur = dbapi_connection.cursor()
    cur.execute(f"PRAGMA busy_timeout = {SQLITE_BUSY_TIMEOUT_MS}")
    cur.execute("PRAGMA journal_mode = WAL")
    cur.execute("PRAGMA synchronous = NORMAL")
    cur.execute("PRAGMA foreign_keys = ON")
    cur.close()


def _sqlite_begin(conn: Connection) -> None:
    # A writer takes the write lock at BEGIN; a reader's BEGIN takes none (WAL snapshot).
    write = conn.get_execution_options().get("millvib_write", False)
    conn.exec_driver_sql("BEGIN IMMEDIATE" if write else "BEGIN")


def connect(url: str | None, *, flag: str = "--db", create: bool = True) -> Engine:
    """An engine on ``url`` (default :data:`DEFAULT_DB`), with the schema created in an empty
    database and its version checked. An unreachable database, an unknown scheme or a schema
    of another version raises MillvibError naming ``flag``."""
    given = DEFAULT_DB if url is None else url
    full = normalise_url(given)
    try:
        u = sa.engine.make_url(full)
    except sa.exc.ArgumentError:
        raise MillvibError(f"{flag} = {given!r}: not a database URL; allowed an SQLite file "
                           "path, sqlite:///PATH or postgresql://USER@HOST/DB") from None
    if u.get_backend_name() not in ("sqlite", "postgresql"):
        raise MillvibError(f"{flag} = {given!r}: allowed an SQLite file or a PostgreSQL URL")
    if u.get_backend_name() == "sqlite":
        path = u.database or ""
        if path and path != ":memory:":
            if not create and not os.path.exists(path):
                raise MillvibError(f"{flag} = {given!r}: no such database file (ingest "
                                   "recordings first)")
            folder = os.path.dirname(os.path.abspath(path))
            if not os.path.isdir(folder):
                raise MillvibError(f"{flag} = {given!r}: folder {folder} does not exist")
        engine = sa.create_engine(full, connect_args={"timeout": SQLITE_BUSY_TIMEOUT_MS / 1e3})
        sa.event.listen(engine, "connect", _sqlite_pragmas)
        sa.event.listen(engine, "begin", _sqlite_begin)
    else:
        try:
            engine = sa.create_engine(full, pool_pre_ping=True)
        except Exception as exc:  # a missing driver, a bad option
            raise MillvibError(f"{flag} = {given!r}: {exc}") from None
    try:
        ensure_schema(engine, flag=flag, given=given)
    except sa.exc.OperationalError as exc:
        engine.dispose()
        reason = str(exc.orig).strip().splitlines()[0] if exc.orig else str(exc)
        raise MillvibError(f"{flag} = {given!r}: cannot open the database ({reason})") from None
    return engine


def ensure_schema(engine: Engine, *, flag: str = "--db", given: str = "") -> None:
    """Create the schema in an empty database; refuse one of another version. Reads first,
    so that opening a database another process is writing to does not wait for it."""
    with engine.connect() as conn:
        names = set(sa.inspect(conn).get_table_names())
        version = (conn.execute(sa.select(schema_version.c.version)).scalar()
                   if "schema_version" in names else None)
    if "schema_version" not in names:
        with write(engine) as conn:
            names = set(sa.inspect(conn).get_table_names())
            if "schema_version" not in names:
                if names & set(metadata.tables):
                    raise MillvibError(f"{flag} = {given!r}: holds tables of a monitoring "
                                       "database but no schema_version; not a millvib "
                                       "database")
                metadata.create_all(conn)
                conn.execute(schema_version.insert().values(version=SCHEMA_VERSION))
                return
            version = conn.execute(sa.select(schema_version.c.version)).scalar()
    if version is None or version > SCHEMA_VERSION:
        raise MillvibError(f"{flag} = {given!r}: schema version {version}, this millvib reads "
                           f"version {SCHEMA_VERSION}; use a newer millvib")
    if version < SCHEMA_VERSION:
        raise MillvibError(f"{flag} = {given!r}: schema version {version}, this millvib reads "
                           f"version {SCHEMA_VERSION}; run 'millvib monitor migrate --db "
                           f"{given}' first (back the database up before)")


def stored_version(engine: Engine) -> int:
    with engine.connect() as conn:
        return int(conn.execute(sa.select(schema_version.c.version)).scalar_one())


def migrate(url: str | None, *, flag: str = "--db") -> tuple[int, int]:
    """Take the database to :data:`SCHEMA_VERSION` by the steps of :data:`MIGRATIONS`, all in
    one transaction; returns (version before, version after)."""
    given = DEFAULT_DB if url is None else url
    full = normalise_url(given)
    engine = sa.create_engine(full)
    if engine.url.get_backend_name() == "sqlite":
        sa.event.listen(engine, "connect", _sqlite_pragmas)
        sa.event.listen(engine, "begin", _sqlite_begin)
    try:
        with write(engine) as conn:
            if "schema_version" not in sa.inspect(conn).get_table_names():
                raise MillvibError(f"{flag} = {given!r}: not a millvib monitoring database")
            before = int(conn.execute(sa.select(schema_version.c.version)).scalar_one())
            if before > SCHEMA_VERSION:
                raise MillvibError(f"{flag} = {given!r}: schema version {before} is newer "
                                   f"than this millvib's ({SCHEMA_VERSION})")
            version = before
            while version < SCHEMA_VERSION:
                step = MIGRATIONS.get(version)
                if step is None:
                    raise MillvibError(f"{flag} = {given!r}: no migration from schema "
                                       f"version {version}")
                step(conn)
                version += 1
            conn.execute(schema_version.update().values(version=version))
        return before, version
    finally:
        engine.dispose()


@contextmanager
def write(engine: Engine) -> Iterator[Connection]:
    """One write transaction (committed at the end, rolled back on any exception)."""
    with engine.connect() as conn:
        conn.execution_options(millvib_write=True)
        with conn.begin():
            yield conn
