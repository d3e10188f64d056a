"""The store's schema, as an ordered list of migrations.

Each :class:`Migration` is applied once, in version order, in its own transaction, and recorded
in ``diphorm_migrations``; a store is never changed by anything else. Add a stage's tables as a
new migration at the end (never edit an applied one): version 1 is the foundation, 2 the
acquisition and quality tables (issue 8), 3 and later the monitoring run; 5 the node series as
a live layer of the GeoPackage.
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from typing import Callable

from ._dialect import is_postgis, register_attributes
from ._gpkg import ensure_gpkg

__all__ = ["Migration", "MIGRATIONS", "latest_version"]


@dataclass(frozen=True)
class Migration:
    """One schema step: ``apply(conn)`` runs inside a transaction the store opened."""

    version: int
    name: str
    apply: Callable[[sqlite3.Connection], None]


def _v1_foundation(conn: sqlite3.Connection) -> None:
    if not is_postgis(conn):
        ensure_gpkg(conn)
    conn.execute("""CREATE TABLE diphorm_meta (
        id INTEGER PRIMARY KEY, key TEXT NOT NULL UNIQUE, value TEXT)""")
    conn.execute("""CREATE TABLE runs (
        id INTEGER PRIMARY KEY,
        started_utc TEXT NOT NULL,
        ended_utc TEXT,
        version TEXT NOT NULL,
        settings_hash TEXT,
        command TEXT,
        outcome TEXT NOT NULL DEFAULT 'running',   -- running | ok | failed | interrupted
        summary TEXT)                              -- JSON""")
    register_attributes(conn, "runs", "DIPHORM runs: start, end, version, settings, outcome")


def _v2_acquisition(conn: sqlite3.Connection) -> None:
    from ._acquisition import apply_v2

    apply_v2(conn)


def _v3_monitoring(conn: sqlite3.Connection) -> None:
    from ._monitoring import migration_v3

    migration_v3(conn)


def _v4_warning(conn: sqlite3.Connection) -> None:
    from ._monitoring import migration_v4

    migration_v4(conn)


def _v5_series_layer(conn: sqlite3.Connection) -> None:
    from ._series_layer import migration_v5

    migration_v5(conn)


MIGRATIONS: list[Migration] = [
    Migration(1, "foundation: GeoPackage tables, meta, runs", _v1_foundation),
    Migration(2, "acquisition and quality: images, ratings, selections, gaps", _v2_acquisition),
    Migration(3, "monitoring run: pairs, node displacements, camera motion, nodes, series",
              _v3_monitoring),
    Migration(4, "early warning and collapse detection: alerts, collapses", _v4_warning),
    Migration(5, "the node series as a live layer: series_time index, series_dates, view "
              "node_series", _v5_series_layer),
]


def latest_version(migrations=None) -> int:
    """The highest schema version this program knows."""
    return max(m.version for m in (migrations or MIGRATIONS))
