"""Fixtures of the monitoring tests (the helpers are in ``monitor_history``)."""

from __future__ import annotations

import pytest
from monitor_history import find_postgres, run_main


@pytest.fixture
def millvib_main():
    return run_main


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """Run in an empty working folder (the default database lands there)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture(scope="session")
def postgres_url():
    """A PostgreSQL database emptied of the monitoring tables (skips, saying why, when no
    server can be had)."""
    url, why = find_postgres()
    if url is None:
        pytest.skip(why)
    import sqlalchemy as sa

    from millvib.monitor import db

    engine = sa.create_engine(db.normalise_url(url))
    try:
        with engine.begin() as conn:
            db.metadata.drop_all(conn)
    except sa.exc.OperationalError as exc:
        pytest.skip(f"no PostgreSQL server at {url}: {str(exc.orig).strip()}")
    finally:
        engine.dispose()
    return url


@pytest.fixture
def empty_postgres(postgres_url):
    import sqlalchemy as sa

    from millvib.monitor import db

    engine = sa.create_engine(db.normalise_url(postgres_url))
    with engine.begin() as conn:
        db.metadata.drop_all(conn)
    engine.dispose()
    return postgres_url


@pytest.fixture(params=["sqlite", "postgresql"])
def database(request, tmp_path):
    """An empty database URL: an SQLite file, then the PostgreSQL server."""
    if request.param == "sqlite":
        return str(tmp_path / "m.db")
    return request.getfixturevalue("empty_postgres")
