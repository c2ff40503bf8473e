"""Condition monitoring: a database of recordings per machine and position, baselines,
alarms, trends and a report for the browser.

Modules: ``db`` (the schema for SQLite and PostgreSQL, its version and migration),
``alarms`` (limits from a baseline, each recording's verdict, the confirmed state and its
events), ``ingest`` (analysis on every core and the one-transaction store), ``queries``
(status, trend, baseline) and ``report`` (the self-contained HTML page).
"""

from millvib.monitor.db import DEFAULT_DB, SCHEMA_VERSION, connect, migrate
from millvib.monitor.ingest import Refused, Stored, ingest_files, store
from millvib.monitor.queries import set_baseline, status, trend
from millvib.monitor.records import Options, analyse_file
from millvib.monitor.report import write_report

__all__ = ["DEFAULT_DB", "SCHEMA_VERSION", "Options", "Refused", "Stored", "analyse_file",
           "connect", "ingest_files", "migrate", "set_baseline", "status", "store", "trend",
           "write_report"]
