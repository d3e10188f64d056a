"""The :class:`Store`: a site's GeoPackage (default) or its schema in a shared PostGIS database,
opened, migrated and written in transactions."""

from __future__ import annotations

import datetime as dt
import sqlite3
from contextlib import contextmanager, nullcontext
from pathlib import Path

from ..errors import ConfigError, InputError
from ._dialect import has_table, is_postgis, srs_id_for, table_names
from ._gpkg import GPKG_APPLICATION_ID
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
    """A site's store: a GeoPackage read and written through ``sqlite3``, or a schema of a
    PostgreSQL + PostGIS database read and written through ``psycopg2`` (the same tables).

    Open it with :meth:`open` or :meth:`open_postgis` (or :func:`open_site_store`); it is
    created and brought to the latest schema on open. Write only inside :meth:`transaction`: a
    step's rows are committed together or not at all, so a run killed at any moment leaves the
    store consistent.

    Attributes
    ----------
    path : Path or None
        The ``.gpkg`` file (None for a PostGIS store).
    location : str
        The store in messages: the file, or the URL and schema.
    backend : str
        ``"gpkg"`` or ``"postgis"``.
    crs : str or None
        The site CRS the store was created with (``diphorm_meta`` key ``crs``).
    srs_id : int or None
        Its spatial reference id (``gpkg_spatial_ref_sys`` or PostGIS's ``spatial_ref_sys``).
    migrated_from : int
        The schema version the store had before this opening migrated it.
    """

    def __init__(self, path: Path | None, conn, crs: str | None, srs_id: int | None):
        self.path = path
        self._conn = conn
        self.crs = crs
        self.srs_id = srs_id
        self._depth = 0
        self.migrated_from = 0
        self.backend = "postgis" if is_postgis(conn) else "gpkg"
        self.location = conn.location if self.backend == "postgis" else str(path)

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
        return cls._opened(path, conn, crs, migrations)

    @classmethod
    def open_postgis(cls, url: str, schema: str, crs: str | None = None, migrations=None,
                     create: bool = True) -> Store:
        """Open (and create, and migrate) the store in ``schema`` of the PostGIS database at
        ``url`` (``postgresql:///?service=NAME``; see :mod:`~diphorm.core.store._postgis`).

        Raises
        ------
        ConfigError
            A password in ``url``; the server cannot be reached; the database has no PostGIS;
            the schema holds tables that are not a DIPHORM store; a newer schema; another CRS.
        InputError
            ``create=False`` and the schema does not exist.
        DependencyError
            ``psycopg2`` is not installed.
        """
        from ._postgis import connect

        migrations = sorted(migrations or MIGRATIONS, key=lambda m: m.version)
        conn = connect(url, schema, create=create)
        names = table_names(conn)
        if names and "diphorm_migrations" not in names:
            conn.close()
            raise ConfigError(f"the schema of {conn.location} holds tables that are not a "
                              "DIPHORM store: give the site another [store] schema")
        return cls._opened(None, conn, crs, migrations)

    @classmethod
    def _opened(cls, path, conn, crs, migrations) -> Store:
        store = cls(path, conn, None, None)
        try:
            lock = conn.migration_lock() if store.backend == "postgis" else nullcontext()
            with lock:
                store._migrate(migrations, crs)
            store._bind_crs(crs)
        except BaseException:
            conn.close()
            raise
        return store

    def _migrate(self, migrations, crs: str | None = None) -> None:
        known = latest_version(migrations)
        have = self._applied_version()
        self.migrated_from = have
        if have > known:
            raise ConfigError(
                f"{self.location} was written by a newer DIPHORM (schema {have}; this one knows "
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
        return has_table(self._conn, name)

    def has_table(self, name: str) -> bool:
        """Whether the store has the table ``name`` (a migration's tables, an older store)."""
        return has_table(self._conn, name)

    def _bind_crs(self, crs: str | None) -> None:
        stored = self.meta("crs")
        if stored is None and crs is not None:
            with self.transaction() as conn:
                sid = srs_id_for(conn, crs)
                self.set_meta("crs", crs, conn)
                self.set_meta("srs_id", str(sid), conn)
            stored = crs
        elif stored is not None and crs is not None and not _same_crs(stored, crs):
            raise ConfigError(f"{self.location} holds coordinates in {stored}, not in {crs}: "
                              "the site's crs changed; use a new store (move this one away)")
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

        ``BEGIN IMMEDIATE`` takes the GeoPackage's write lock at once (another writer waits up
        to a minute; PostgreSQL locks rows as they are written); the block's statements are
        committed when it ends and rolled back if it raises. Nested calls join the outer
        transaction.
        """
        if self._depth:
            self._depth += 1
            try:
                yield self._conn
            finally:
                self._depth -= 1
            return
        self._conn.execute("BEGIN" if self.backend == "postgis" else "BEGIN IMMEDIATE")
        self._depth = 1
        try:
            yield self._conn
        except BaseException:
            if self.backend == "postgis":
                self._conn.rollback()
            else:
                self._conn.execute("ROLLBACK")
            raise
        else:
            self._conn.execute("COMMIT")
        finally:
            self._depth = 0

    def query(self, sql: str, params=()) -> list:
        """Rows of a ``SELECT`` (each by name or index: :class:`sqlite3.Row`, or psycopg2's
        ``DictRow``)."""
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
        """Names of the store's tables (the back end's internal ones left out)."""
        return table_names(self._conn)

    def columns(self, table: str) -> list[str]:
        """Column names of ``table`` in their order."""
        if self.backend == "postgis":
            return [r[0] for r in self.query(
                "SELECT column_name FROM information_schema.columns WHERE table_schema = "
                "current_schema() AND table_name = ? ORDER BY ordinal_position", (table,))]
        return [r[1] for r in self.query(f"PRAGMA table_info({table})")]

    @contextmanager
    def exclusive(self, what: str = "a run"):
        """``with store.exclusive("a run of SITE"):`` — one writer of a PostGIS store at a time.

        A session advisory lock on the site's schema (``pg_try_advisory_lock``), held until the
        block ends or the connection closes (a killed run releases it). A second holder is
        refused at once with a :class:`ConfigError` that names who holds it. A GeoPackage
        needs none here: ``diphorm run`` holds its file lock.
        """
        if self.backend != "postgis":
            yield self
            return
        if not self._conn.try_lock():
            raise ConfigError(f"{what} cannot start: another diphorm run writes the PostGIS "
                              f"store {self.location} ({self._conn.lock_holder()}): wait for "
                              "it to finish")
        try:
            yield self
        finally:
            self._conn.unlock()

    def close(self) -> None:
        self._conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Store({self.location!r}, schema {self.schema_version})"


def _same_crs(a: str, b: str) -> bool:
    from ..crs import same_crs

    return same_crs(a, b)


def site_store_location(site) -> str:
    """Where a site's store is, for messages: ``SITE/diphorm.gpkg``, or the PostGIS URL and
    schema of its ``[store]`` table."""
    url = (getattr(site, "store", None) or {}).get("url")
    if url:
        from ._postgis import describe, schema_for

        return describe(url, schema_for(site))
    return str(Path(site.root) / STORE_NAME)


def open_site_store(site, create: bool = True) -> Store:
    """The store of a loaded :class:`~diphorm.core.site.Site`: ``site.root / "diphorm.gpkg"``,
    or the site's schema in the PostGIS database of ``[store] url``."""
    url = (getattr(site, "store", None) or {}).get("url")
    if url:
        from ._postgis import schema_for

        return Store.open_postgis(url, schema_for(site), crs=site.crs, create=create)
    return Store.open(Path(site.root) / STORE_NAME, crs=site.crs, create=create)
