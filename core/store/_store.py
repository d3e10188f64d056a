"""The :class:`Store`: one GeoPackage per site, opened, migrated and written in transactions."""

from __future__ import annotations

import datetime as dt
import sqlite3
from contextlib import contextmanager
from pathlib import Path

from ..errors import ConfigError, InputError
from ._gpkg import GPKG_APPLICATION_ID, srs_id_for
from ._schema import MIGRATIONS, latest_version

__all__ = ["Store", "open_site_store", "utc_text", "STORE_NAME"]

#: The store's file name inside a site folder (DESIGN §4).
STORE_NAME = "diphorm.gpkg"


def utc_text(t: dt.datetime | None = None) -> str:
    """``t`` (tz-aware; default now) as the store's time text ``YYYY-MM-DDTHH:MM:SSZ`` (UTC).

    Sub-second parts are kept (``.ffffff``) only when non-zero.
    """
    if t is None:
        t = dt.datetime.now(dt.timezone.utc)
    if t.tzinfo is None:
        raise ValueError("utc_text needs a timezone-aware datetime")
    t = t.astimezone(dt.timezone.utc)
    fmt = "%Y-%m-%dT%H:%M:%S.%fZ" if t.microsecond else "%Y-%m-%dT%H:%M:%SZ"
    return t.strftime(fmt)


class Store:
    """A site's store: a GeoPackage read and written through ``sqlite3``.

    Open it with :meth:`open` (or :func:`open_site_store`); it is created and brought to the
    latest schema on open. Write only inside :meth:`transaction`: a step's rows are committed
    together or not at all, so a run killed at any moment leaves the store consistent.

    Attributes
    ----------
    path : Path
        The ``.gpkg`` file.
    crs : str or None
        The site CRS the store was created with (``diphorm_meta`` key ``crs``).
    srs_id : int or None
        Its ``gpkg_spatial_ref_sys`` id, for geometry blobs.
    """

    def __init__(self, path: Path, conn: sqlite3.Connection, crs: str | None,
                 srs_id: int | None):
        self.path = path
        self._conn = conn
        self.crs = crs
        self.srs_id = srs_id
        self._depth = 0

    # -- opening --------------------------------------------------------------------------
    @classmethod
    def open(cls, path, crs: str | None = None, migrations=None, create: bool = True) -> Store:
        """Open (and create, and migrate) the store at ``path``.

        Parameters
        ----------
        path : path-like
            The ``.gpkg`` file.
        crs : str, optional
            The site CRS (``EPSG:32633``, WKT…). Recorded when the store is created; an existing
            store with another CRS is refused (its coordinates would be misread).
        migrations : list of Migration, optional
            The schema (default: :data:`~diphorm.core.store.MIGRATIONS`); for tests.
        create : bool
            False: a missing file is an error instead of a new store.

        Raises
        ------
        InputError
            Missing file with ``create=False``; not a SQLite/GeoPackage file.
        ConfigError
            A store written by a newer DIPHORM, or with another CRS.
        """
        path = Path(path)
        migrations = sorted(migrations or MIGRATIONS, key=lambda m: m.version)
        if not path.exists():
            if not create:
                raise InputError(f"no DIPHORM store at {path}: run `diphorm run` on the site "
                                 "first (it creates the store)")
            path.parent.mkdir(parents=True, exist_ok=True)
        conn = sqlite3.connect(str(path), timeout=60.0, isolation_level=None)
        conn.row_factory = sqlite3.Row
        try:
            conn.execute("PRAGMA foreign_keys = ON")
            conn.execute("PRAGMA synchronous = FULL")
            app = conn.execute("PRAGMA application_id").fetchone()[0]
            n_tables = conn.execute("SELECT count(*) FROM sqlite_master").fetchone()[0]
        except sqlite3.DatabaseError as exc:
            conn.close()
            raise InputError(f"{path} is not a DIPHORM store (not an SQLite file: {exc}); "
                             "move it away or give another path") from exc
        if n_tables and app != GPKG_APPLICATION_ID:
            conn.close()
            raise InputError(f"{path} is an SQLite file but not a GeoPackage: move it away or "
                             "give another path")
        store = cls(path, conn, None, None)
        try:
            store._migrate(migrations, crs)
            store._bind_crs(crs)
        except BaseException:
            conn.close()
            raise
        return store

    def _migrate(self, migrations, crs: str | None = None) -> None:
        known = latest_version(migrations)
        have = self._applied_version()
        if have > known:
            raise ConfigError(
                f"{self.path} was written by a newer DIPHORM (schema {have}; this one knows "
                f"{known}): upgrade DIPHORM to read it")
        applied = self._applied_set()
        for m in migrations:
            if m.version in applied:
                continue
            with self.transaction() as conn:
                if m.version == 1 or not self._has_table("diphorm_migrations"):
                    conn.execute("CREATE TABLE IF NOT EXISTS diphorm_migrations (version "
                                 "INTEGER PRIMARY KEY, name TEXT NOT NULL, applied_utc TEXT "
                                 "NOT NULL)")
                m.apply(conn)
                conn.execute("INSERT INTO diphorm_migrations VALUES (?, ?, ?)",
                             (m.version, m.name, utc_text()))
            if m.version == 1:
                # later migrations register layers in the site CRS: bind it first
                self._bind_crs(crs)

    def _applied_version(self) -> int:
        if not self._has_table("diphorm_migrations"):
            return 0
        v = self._conn.execute("SELECT max(version) FROM diphorm_migrations").fetchone()[0]
        return int(v or 0)

    def _applied_set(self) -> set:
        if not self._has_table("diphorm_migrations"):
            return set()
        return {int(r[0]) for r in self._conn.execute("SELECT version FROM diphorm_migrations")}

    def _has_table(self, name: str) -> bool:
        return self._conn.execute("SELECT 1 FROM sqlite_master WHERE type IN ('table', 'view') "
                                  "AND name = ?", (name,)).fetchone() is not None

    def _bind_crs(self, crs: str | None) -> None:
        stored = self.meta("crs")
        if stored is None and crs is not None:
            with self.transaction() as conn:
                sid = srs_id_for(conn, crs)
                self.set_meta("crs", crs, conn)
                self.set_meta("srs_id", str(sid), conn)
            stored = crs
        elif stored is not None and crs is not None and not _same_crs(stored, crs):
            raise ConfigError(f"{self.path} holds coordinates in {stored}, not in {crs}: the "
                              "site's crs changed; use a new store (move this one away)")
        self.crs = stored
        sid = self.meta("srs_id")
        self.srs_id = int(sid) if sid is not None else None

    # -- reading and writing --------------------------------------------------------------
    @property
    def schema_version(self) -> int:
        """The highest migration applied to this store."""
        return self._applied_version()

    @contextmanager
    def transaction(self):
        """``with store.transaction() as conn:`` — all or nothing.

        ``BEGIN IMMEDIATE`` takes the write lock at once (another writer waits up to a minute);
        the block's statements are committed when it ends and rolled back if it raises.
        Nested calls join the outer transaction.
        """
        if self._depth:
            self._depth += 1
            try:
                yield self._conn
            finally:
                self._depth -= 1
            return
        self._conn.execute("BEGIN IMMEDIATE")
        self._depth = 1
        try:
            yield self._conn
        except BaseException:
            self._conn.execute("ROLLBACK")
            raise
        else:
            self._conn.execute("COMMIT")
        finally:
            self._depth = 0

    def query(self, sql: str, params=()) -> list[sqlite3.Row]:
        """Rows of a ``SELECT`` (each a :class:`sqlite3.Row`: by name or index)."""
        return self._conn.execute(sql, params).fetchall()

    def meta(self, key: str) -> str | None:
        """A value of ``diphorm_meta`` (None when unset or before the foundation exists)."""
        if not self._has_table("diphorm_meta"):
            return None
        row = self._conn.execute("SELECT value FROM diphorm_meta WHERE key = ?",
                                 (key,)).fetchone()
        return None if row is None else row[0]

    def set_meta(self, key: str, value: str, conn: sqlite3.Connection | None = None) -> None:
        """Set a ``diphorm_meta`` value (inside ``conn``'s transaction, or its own)."""
        sql = ("INSERT INTO diphorm_meta (key, value) VALUES (?, ?) "
               "ON CONFLICT(key) DO UPDATE SET value = excluded.value")
        if conn is not None:
            conn.execute(sql, (key, value))
        else:
            with self.transaction() as c:
                c.execute(sql, (key, value))

    def tables(self) -> list[str]:
        """Names of the store's tables (SQLite's internal ones left out)."""
        return [r[0] for r in self._conn.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%' "
            "ORDER BY name")]

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Store({str(self.path)!r}, schema {self.schema_version})"


def _same_crs(a: str, b: str) -> bool:
    from ..crs import same_crs

    return same_crs(a, b)


def open_site_store(site, create: bool = True) -> Store:
    """The store of a loaded :class:`~diphorm.core.site.Site`: ``site.root / "diphorm.gpkg"``."""
    return Store.open(Path(site.root) / STORE_NAME, crs=site.crs, create=create)
