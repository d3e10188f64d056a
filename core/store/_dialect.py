"""What differs between the store's two back ends, behind one function each (DESIGN §8).

The store's modules write their SQL once (SQLite dialect, which :mod:`._postgis` translates
for PostgreSQL) and call these functions where the back ends differ in more than syntax: the
layer registry (GeoPackage ``gpkg_contents`` / ``gpkg_geometry_columns`` against PostGIS's
typed geometry columns, which fill ``geometry_columns`` by themselves), the spatial reference
ids, the point encoding, upserts and generated ids, and the list of tables. Each takes the
connection a :meth:`~diphorm.core.store.Store.transaction` yields (``sqlite3.Connection`` or
:class:`~diphorm.core.store._postgis.PgConnection`).
"""

from __future__ import annotations

import warnings

from . import _gpkg

__all__ = ["is_postgis", "register_attributes", "register_points", "update_extent",
           "srs_id_for", "point_geometry", "decode_point", "upsert", "insert_id", "has_table",
           "table_names"]

#: First srid given to a custom (non-EPSG) site CRS in PostGIS's ``spatial_ref_sys``.
PG_CUSTOM_SRID = 910000


def is_postgis(conn) -> bool:
    return getattr(conn, "dialect", None) == "postgis"


def register_attributes(conn, table: str, description: str = "") -> None:
    """List an attribute table for QGIS: ``gpkg_contents``, or the table's comment."""
    if is_postgis(conn):
        conn.execute(f"COMMENT ON TABLE {table} IS ?", (description,))
    else:
        _gpkg.register_attributes(conn, table, description)


def register_points(conn, table: str, srs_id: int, geom_column: str = "geom", z: bool = True,
                    description: str = "") -> None:
    """Make ``table.geom_column`` a POINT (Z) column of ``srs_id``: the GeoPackage registry,
    or a typed PostGIS column (``geometry(PointZ, srid)``) with a spatial index."""
    if not is_postgis(conn):
        _gpkg.register_points(conn, table, srs_id, geom_column, z, description)
        return
    srid = max(int(srs_id), 0)           # PostGIS's "unknown" is 0, the GeoPackage's -1
    kind = "PointZ" if z else "Point"
    conn.execute(f"ALTER TABLE {table} ALTER COLUMN {geom_column} TYPE geometry({kind}, {srid}) "
                 f"USING ST_SetSRID({geom_column}, {srid})")
    conn.execute(f"CREATE INDEX IF NOT EXISTS {table}_{geom_column}_gist ON {table} USING GIST "
                 f"({geom_column})")
    conn.execute(f"COMMENT ON TABLE {table} IS ?", (description,))


def update_extent(conn, table: str, min_x: float, min_y: float, max_x: float,
                  max_y: float) -> None:
    """Record a feature table's bounding box (GeoPackage; PostGIS computes its own)."""
    if not is_postgis(conn):
        _gpkg.update_extent(conn, table, min_x, min_y, max_x, max_y)


def srs_id_for(conn, crs: str) -> int:
    """The spatial reference id of ``crs``: its EPSG code, or a custom id inserted on first use
    (``gpkg_spatial_ref_sys``, or PostGIS's ``spatial_ref_sys``)."""
    if not is_postgis(conn):
        return _gpkg.srs_id_for(conn, crs)
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    from ..errors import ConfigError

    try:
        c = CRS.from_user_input(crs)
    except CRSError as exc:
        raise ConfigError(f"the store's CRS {crs!r} is not a CRS pyproj can read: {exc}") from exc
    epsg = c.to_epsg()
    wkt = c.to_wkt("WKT1_GDAL")
    with warnings.catch_warnings():   # proj4text is informative only (GDAL reads srtext)
        warnings.simplefilter("ignore", UserWarning)
        proj4 = c.to_proj4()
    if epsg is not None:
        if conn.execute("SELECT 1 FROM spatial_ref_sys WHERE srid = ?", (epsg,)).fetchone():
            return epsg
        conn.execute("INSERT INTO spatial_ref_sys (srid, auth_name, auth_srid, srtext, "
                     "proj4text) VALUES (?, 'EPSG', ?, ?, ?)", (epsg, epsg, wkt, proj4))
        return epsg
    row = conn.execute("SELECT srid FROM spatial_ref_sys WHERE srtext = ?", (wkt,)).fetchone()
    if row is not None:
        return int(row[0])
    top = conn.execute("SELECT max(srid) FROM spatial_ref_sys WHERE srid >= ?",
                       (PG_CUSTOM_SRID,)).fetchone()[0]
    sid = PG_CUSTOM_SRID if top is None else int(top) + 1
    conn.execute("INSERT INTO spatial_ref_sys (srid, auth_name, auth_srid, srtext, proj4text) "
                 "VALUES (?, 'DIPHORM', ?, ?, ?)", (sid, sid, wkt, proj4))
    return sid


def point_geometry(conn, x: float, y: float, z: float | None, srs_id: int):
    """A point as the back end stores it: GeoPackage blob, or hex EWKB for PostGIS."""
    if is_postgis(conn):
        from ._postgis import point_ewkb

        return point_ewkb(x, y, z, max(int(srs_id), 0))
    return _gpkg.point_blob(x, y, z, srs_id)


def decode_point(value) -> tuple | None:
    """``(x, y, z)`` of a stored point of either back end (NaN for the empty point)."""
    if value is None:
        return None
    if isinstance(value, (bytes, bytearray, memoryview)) and bytes(value[:2]) == b"GP":
        return _gpkg.point_from_blob(value)
    from ._postgis import point_from_ewkb

    return point_from_ewkb(value)


def upsert(conn, table: str, columns, key, values) -> None:
    """Insert a row, replacing the row with the same ``key`` columns (SQLite's
    ``INSERT OR REPLACE``; PostgreSQL's ``ON CONFLICT (key) DO UPDATE``)."""
    cols = ", ".join(columns)
    marks = ", ".join("?" for _ in columns)
    if is_postgis(conn):
        sets = ", ".join(f"{c} = excluded.{c}" for c in columns if c not in key)
        conn.execute(f"INSERT INTO {table} ({cols}) VALUES ({marks}) ON CONFLICT "
                     f"({', '.join(key)}) DO UPDATE SET {sets}", tuple(values))
    else:
        conn.execute(f"INSERT OR REPLACE INTO {table} ({cols}) VALUES ({marks})", tuple(values))


def insert_id(conn, sql: str, params=(), id_column: str = "id") -> int:
    """Run an ``INSERT`` and return the generated id of its row."""
    if is_postgis(conn):
        return int(conn.execute(f"{sql} RETURNING {id_column}", params).fetchone()[0])
    return conn.execute(sql, params).lastrowid


def has_table(conn, name: str) -> bool:
    """Whether the store has a table (or view) ``name``."""
    if is_postgis(conn):
        return conn.execute("SELECT 1 FROM information_schema.tables WHERE table_schema = "
                            "current_schema() AND table_name = ?", (name,)).fetchone() is not None
    return conn.execute("SELECT 1 FROM sqlite_master WHERE type IN ('table', 'view') AND "
                        "name = ?", (name,)).fetchone() is not None


def table_names(conn) -> list[str]:
    """The store's tables by name (the back end's internal ones left out)."""
    if is_postgis(conn):
        sql = ("SELECT table_name FROM information_schema.tables WHERE table_schema = "
               "current_schema() AND table_type = 'BASE TABLE' ORDER BY table_name")
    else:
        sql = ("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE "
               "'sqlite_%' ORDER BY name")
    return [r[0] for r in conn.execute(sql)]
