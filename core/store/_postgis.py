"""The PostgreSQL + PostGIS back end of the store: one schema per site in a shared database.

The store's SQL is written once, in the SQLite dialect the GeoPackage speaks; a
:class:`PgConnection` runs it on PostgreSQL after :func:`translate` has rewritten the few
constructs that differ (DESIGN §8):

* placeholders ``?`` → ``%s`` (a literal ``%`` → ``%%``; so no ``?`` may stand inside a string
  literal of the store's SQL — none does);
* ``INSERT OR IGNORE INTO …`` → ``INSERT INTO … ON CONFLICT DO NOTHING``;
* a NaN parameter → NULL (what SQLite stores for it);
* in ``CREATE TABLE``: ``INTEGER PRIMARY KEY`` → an identity column (SQLite's rowid alias),
  ``REAL`` → ``DOUBLE PRECISION`` (SQLite's REAL is 8 bytes, PostgreSQL's 4) and a ``POINT``
  column → ``geometry`` (typed ``PointZ`` with the site SRID when it is registered).

``INSERT OR REPLACE`` has no PostgreSQL equivalent without naming the conflict: the store
writes it through :func:`~diphorm.core.store._dialect.upsert`. Geometries are EWKB (hex) with
the SRID; PostGIS reads NaN coordinates as the empty point, as the GeoPackage does.

The connection comes from a libpq URL (``postgresql:///?service=NAME``, or the ``PG*``
environment variables for what the URL leaves out). A URL that carries a password is refused
(:func:`check_url`): passwords go in ``~/.pgpass``, ``PGPASSFILE`` or ``PGPASSWORD``, or a
service file's entry. Error texts of the driver are scrubbed of anything that looks like one
before they reach a message or a log.
"""

from __future__ import annotations

import re
import struct
import zlib
from contextlib import contextmanager
from urllib.parse import parse_qsl, urlsplit

from ..errors import ConfigError, DependencyError, DiphormError

__all__ = ["PgConnection", "StoreLostError", "check_url", "connect", "is_postgis_url",
           "translate", "schema_for", "point_ewkb", "scrub"]

#: ``pg_try_advisory_lock(class, key)`` class of DIPHORM's locks ("DP"); the key is the schema's.
_LOCK_CLASS = 0x4450
_MIGRATE_CLASS = 0x4451


class StoreLostError(DiphormError):
    """The connection to the PostGIS store was lost (server restarted, network down)."""


def is_postgis_url(url) -> bool:
    """True for a ``postgresql://`` / ``postgres://`` URL (a GeoPackage path otherwise)."""
    return isinstance(url, str) and url.split(":", 1)[0].lower() in ("postgresql", "postgres")


def check_url(url: str, where: str) -> None:
    """Refuse a store URL that is not a PostgreSQL URL or that carries a password.

    ``where`` names the key or option in the message. The message never repeats the URL
    (it would repeat the password).
    """
    if not is_postgis_url(url):
        raise ConfigError(f"{where}: a PostGIS store is a URL 'postgresql:///?service=NAME' "
                          "(or 'postgresql://host:port/database'); a GeoPackage store needs no "
                          "[store] url")
    parts = urlsplit(url)
    query = {k.lower() for k, _ in parse_qsl(parts.query, keep_blank_values=True)}
    if parts.password is not None or "password" in query:
        raise ConfigError(f"{where}: the store URL contains a password: remove it and put the "
                          "password in a service file entry (~/.pg_service.conf with "
                          "~/.pgpass), in ~/.pgpass, or in the PGPASSWORD variable")


_SECRET = re.compile(r"(password\s*=\s*)('[^']*'|\S+)|(://[^:/@\s]*:)([^@\s]*)(@)", re.I)


def scrub(text: str) -> str:
    """``text`` with anything that looks like a password (``password=…``, ``user:…@``) hidden."""
    return _SECRET.sub(lambda m: (m.group(1) + "***") if m.group(1) else
                       (m.group(3) + "***" + m.group(5)), str(text))


def describe(url: str, schema: str) -> str:
    """The store's name in messages: its URL (no password: refused) and schema."""
    return f"{scrub(url)} (schema {schema})"


def schema_for(site) -> str:
    """The site's PostgreSQL schema: ``[store] schema``, else ``diphorm_`` + its name in
    lowercase letters, digits and ``_`` (at most 63 bytes, PostgreSQL's limit)."""
    given = (getattr(site, "store", None) or {}).get("schema")
    if given:
        return given
    slug = re.sub(r"[^a-z0-9]+", "_", site.name.lower()).strip("_") or "site"
    return ("diphorm_" + slug)[:63]


def _driver():
    try:
        import psycopg2
        import psycopg2.extras
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise DependencyError("a PostGIS store needs the 'psycopg2' package (Debian: apt "
                              "install python3-psycopg2; pip: pip install psycopg2-binary)"
                              ) from exc
    return psycopg2


def translate(sql: str) -> str:
    """The store's SQLite-dialect statement ``sql`` in PostgreSQL's dialect (see the module)."""
    s = sql.replace("%", "%%").replace("?", "%s")
    head = s.lstrip()[:40].upper()
    if head.startswith("INSERT OR IGNORE INTO"):
        s = re.sub(r"INSERT\s+OR\s+IGNORE\s+INTO", "INSERT INTO", s, count=1, flags=re.I)
        s = s.rstrip().rstrip(";") + " ON CONFLICT DO NOTHING"
    elif head.startswith("INSERT OR REPLACE"):
        raise ValueError("INSERT OR REPLACE has no PostgreSQL form: use _dialect.upsert")
    elif head.startswith("CREATE TABLE"):
        s = re.sub(r"\bINTEGER\s+PRIMARY\s+KEY\b",
                   "BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY", s, flags=re.I)
        s = re.sub(r"\bREAL\b", "DOUBLE PRECISION", s, flags=re.I)
        s = re.sub(r"\b(\w+)\s+POINT\b", r"\1 geometry", s, flags=re.I)
    return s


def point_ewkb(x: float, y: float, z: float | None, srid: int) -> str:
    """A point (Z) as hex EWKB with its SRID; non-finite coordinates give the empty point."""
    import math

    coords = (x, y) if z is None else (x, y, z)
    if not all(math.isfinite(float(c)) for c in coords):
        coords = tuple(float("nan") for _ in coords)
    wkb_type = 0x20000001 | (0x80000000 if z is not None else 0)   # SRID flag, Z flag
    return (struct.pack("<BIi", 1, wkb_type, srid)
            + struct.pack(f"<{len(coords)}d", *map(float, coords))).hex()


def point_from_ewkb(value) -> tuple | None:
    """``(x, y, z)`` (z None for 2D, NaN coordinates for the empty point) of an (E)WKB point
    as bytes or hex; None for NULL."""
    if value is None:
        return None
    b = bytes.fromhex(value) if isinstance(value, str) else bytes(value)
    order = "<" if b[0] == 1 else ">"
    wkb_type = struct.unpack(order + "I", b[1:5])[0]
    off = 5 + (4 if wkb_type & 0x20000000 else 0)
    has_z = bool(wkb_type & 0x80000000) or (wkb_type & 0xFFFF) == 1001
    n = 3 if has_z else 2
    c = struct.unpack(order + f"{n}d", b[off:off + 8 * n])
    return (c[0], c[1], c[2] if has_z else None)


def _values(params) -> tuple:
    """Statement parameters as SQLite binds them: NaN is NULL (PostgreSQL would keep NaN)."""
    return tuple(None if isinstance(v, float) and v != v else v for v in params)


#: ``VALUES (%s, %s, …)`` of a translated one-row INSERT.
_ONE_ROW = re.compile(r"\s+VALUES\s*\((?:\s*%s\s*,)*\s*%s\s*\)", re.I)


class _Cursor:
    """The part of a DB-API cursor the store uses, over a psycopg2 cursor."""

    def __init__(self, cur):
        self._cur = cur

    def fetchone(self):
        return self._cur.fetchone()

    def fetchall(self):
        return self._cur.fetchall()

    def __iter__(self):
        return iter(self._cur.fetchall() if self._cur.description else [])

    @property
    def rowcount(self) -> int:
        return self._cur.rowcount


class PgConnection:
    """A psycopg2 connection that speaks the store's SQLite-dialect SQL (see the module).

    In autocommit mode: :class:`~diphorm.core.store.Store` issues ``BEGIN``/``COMMIT`` itself,
    as on SQLite. A lost connection raises :class:`StoreLostError` now and on every later call
    (the run stops; what was committed is kept, the next run completes it).
    """

    dialect = "postgis"

    def __init__(self, raw, url: str, schema: str):
        self._raw = raw
        self.url = url
        self.schema = schema
        self.lost: str | None = None
        self._driver = _driver()

    @property
    def location(self) -> str:
        return describe(self.url, self.schema)

    def _lost(self, exc) -> StoreLostError:
        first = scrub(str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__)
        self.lost = self.lost or first
        return StoreLostError(f"the connection to the PostGIS store {self.location} was lost "
                              f"({self.lost}): what was committed is kept; run again when the "
                              "database is back")

    def _run(self, fn):
        if self.lost is not None:
            raise self._lost(None)
        d = self._driver
        try:
            return fn()
        except (d.OperationalError, d.InterfaceError) as exc:
            code = getattr(exc, "pgcode", None) or ""
            # a dropped link has no SQLSTATE, or class 08 (connection) / 57P (shutdown)
            if self._raw.closed or isinstance(exc, d.InterfaceError) or not code or \
                    code.startswith(("08", "57P")):
                raise self._lost(exc) from None
            raise

    def execute(self, sql: str, params=()) -> _Cursor:
        def go():
            cur = self._raw.cursor(cursor_factory=self._driver.extras.DictCursor)
            cur.execute(translate(sql), _values(params))
            return _Cursor(cur)
        return self._run(go)

    def executemany(self, sql: str, seq) -> None:
        rows = [_values(r) for r in seq]
        if not rows:
            return

        many = translate(sql)
        # an INSERT of one row of placeholders goes as multi-row VALUES (one round trip per
        # page, not per row); anything else as batches of statements
        values = _ONE_ROW.search(many) if many.lstrip()[:6].upper() == "INSERT" else None

        def go():
            with self._raw.cursor() as cur:
                if values is not None:
                    self._driver.extras.execute_values(
                        cur, many[:values.start()] + " VALUES %s" + many[values.end():], rows,
                        page_size=1000)
                else:
                    self._driver.extras.execute_batch(cur, many, rows, page_size=500)
        self._run(go)

    def rollback(self) -> None:
        """ROLLBACK, except on a lost connection (the server dropped the transaction)."""
        if self.lost is None and not self._raw.closed:
            try:
                self.execute("ROLLBACK")
            except StoreLostError:
                pass

    def close(self) -> None:
        if not self._raw.closed:
            self._raw.close()

    # -- locks --------------------------------------------------------------------------------
    def _lock_key(self) -> int:
        return zlib.crc32(self.schema.encode()) & 0x7FFFFFFF

    def try_lock(self) -> bool:
        """Session advisory lock of the schema (released by closing the connection)."""
        return bool(self.execute("SELECT pg_try_advisory_lock(?, ?)",
                                 (_LOCK_CLASS, self._lock_key())).fetchone()[0])

    def unlock(self) -> None:
        if self.lost is None and not self._raw.closed:
            self.execute("SELECT pg_advisory_unlock(?, ?)", (_LOCK_CLASS, self._lock_key()))

    def lock_holder(self) -> str:
        """Who holds the schema's lock: ``pid N on HOST since TIME`` (or "another session")."""
        r = self.execute(
            "SELECT a.pid, coalesce(a.client_hostname, host(a.client_addr), 'this host') AS host, "
            "to_char(a.backend_start AT TIME ZONE 'UTC', 'YYYY-MM-DD HH24:MI:SS') AS since "
            "FROM pg_locks l JOIN pg_stat_activity a ON a.pid = l.pid WHERE l.locktype = "
            "'advisory' AND l.granted AND l.classid = ? AND l.objid = ? AND l.objsubid = 2",
            (_LOCK_CLASS, self._lock_key())).fetchone()
        if r is None:
            return "another session"
        return f"server process {r['pid']}, client on {r['host']}, since {r['since']} UTC"

    @contextmanager
    def migration_lock(self):
        """Two stores opened at once migrate one after the other (blocking advisory lock)."""
        key = self._lock_key()
        self.execute("SELECT pg_advisory_lock(?, ?)", (_MIGRATE_CLASS, key))
        try:
            yield
        finally:
            if self.lost is None and not self._raw.closed:
                self.execute("SELECT pg_advisory_unlock(?, ?)", (_MIGRATE_CLASS, key))


def connect(url: str, schema: str, create: bool = True) -> PgConnection:
    """Connect to the database of ``url``, make ``schema`` the first of the search path.

    Raises
    ------
    ConfigError
        A password in the URL; a server that cannot be reached; no PostGIS in the database.
    InputError
        ``create=False`` and the schema does not exist.
    """
    from ..errors import InputError

    check_url(url, "store url")
    pg = _driver()
    where = describe(url, schema)
    try:
        raw = pg.connect(url, application_name="diphorm", connect_timeout=20)
    except pg.Error as exc:
        msg = scrub(str(exc).strip().splitlines()[0] if str(exc).strip() else exc)
        raise ConfigError(f"cannot connect to the PostGIS store {where}: {msg} (check the "
                          "service file entry, PGHOST/PGPORT/PGUSER/PGDATABASE and ~/.pgpass)"
                          ) from None
    raw.autocommit = True
    conn = PgConnection(raw, url, schema)
    try:
        ext = conn.execute("SELECT extnamespace::regnamespace::text FROM pg_extension WHERE "
                           "extname = 'postgis'").fetchone()
        if ext is None:
            try:
                conn.execute("CREATE EXTENSION IF NOT EXISTS postgis")
            except pg.Error:
                raise ConfigError(f"the database of the store {where} has no PostGIS: ask its "
                                  "administrator to run CREATE EXTENSION postgis in it") from None
            ext = conn.execute("SELECT extnamespace::regnamespace::text FROM pg_extension "
                               "WHERE extname = 'postgis'").fetchone()
        exists = conn.execute("SELECT 1 FROM pg_namespace WHERE nspname = ?",
                              (schema,)).fetchone() is not None
        if not exists and not create:
            raise InputError(f"no DIPHORM store at {where}: run `diphorm run` on the site "
                             "first (it creates the store)")
        q = pg.extensions.quote_ident
        if not exists:
            conn.execute(f"CREATE SCHEMA IF NOT EXISTS {q(schema, raw)}")
        conn.execute(f"SET search_path TO {q(schema, raw)}, {q(ext[0], raw)}")
    except BaseException:
        conn.close()
        raise
    return conn
