"""The GeoPackage container of the store, written with the standard ``sqlite3`` module.

Only what QGIS and GDAL need to list and draw our tables: the three mandatory ``gpkg_*`` tables,
the site CRS in ``gpkg_spatial_ref_sys``, attribute tables and PointZ feature tables registered in
``gpkg_contents``, and the GeoPackage geometry blob for points. Version 1.2 (``user_version``
10200): GDAL 3.6 (QGIS 3.22 on Debian 12) opens 1.4 files with a "may only be partially
supported" warning, 1.2 without one.
"""

from __future__ import annotations

import math
import sqlite3
import struct

from ..errors import ConfigError

__all__ = [
    "GPKG_APPLICATION_ID",
    "GPKG_USER_VERSION",
    "ensure_gpkg",
    "point_blob",
    "register_attributes",
    "register_points",
    "srs_id_for",
    "update_extent",
]

GPKG_APPLICATION_ID = 0x47504B47  # "GPKG"
GPKG_USER_VERSION = 10200          # GeoPackage 1.2

_CORE_DDL = (
    """CREATE TABLE IF NOT EXISTS gpkg_spatial_ref_sys (
        srs_name TEXT NOT NULL, srs_id INTEGER NOT NULL PRIMARY KEY,
        organization TEXT NOT NULL, organization_coordsys_id INTEGER NOT NULL,
        definition TEXT NOT NULL, description TEXT)""",
    """CREATE TABLE IF NOT EXISTS gpkg_contents (
        table_name TEXT NOT NULL PRIMARY KEY, data_type TEXT NOT NULL,
        identifier TEXT UNIQUE, description TEXT DEFAULT '',
        last_change DATETIME NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
        min_x DOUBLE, min_y DOUBLE, max_x DOUBLE, max_y DOUBLE, srs_id INTEGER,
        CONSTRAINT fk_gc_r_srs_id FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys(srs_id))""",
    """CREATE TABLE IF NOT EXISTS gpkg_geometry_columns (
        table_name TEXT NOT NULL, column_name TEXT NOT NULL, geometry_type_name TEXT NOT NULL,
        srs_id INTEGER NOT NULL, z TINYINT NOT NULL, m TINYINT NOT NULL,
        CONSTRAINT pk_geom_cols PRIMARY KEY (table_name, column_name),
        CONSTRAINT uk_gc_table_name UNIQUE (table_name),
        CONSTRAINT fk_gc_tn FOREIGN KEY (table_name) REFERENCES gpkg_contents(table_name),
        CONSTRAINT fk_gc_srs FOREIGN KEY (srs_id) REFERENCES gpkg_spatial_ref_sys (srs_id))""",
)

_WGS84_WKT = (
    'GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563,'
    'AUTHORITY["EPSG","7030"]],AUTHORITY["EPSG","6326"]],PRIMEM["Greenwich",0,'
    'AUTHORITY["EPSG","8901"]],UNIT["degree",0.0174532925199433,AUTHORITY["EPSG","9122"]],'
    'AXIS["Latitude",NORTH],AXIS["Longitude",EAST],AUTHORITY["EPSG","4326"]]'
)
_REQUIRED_SRS = (
    ("Undefined cartesian SRS", -1, "NONE", -1, "undefined", "undefined cartesian coordinate "
     "reference system"),
    ("Undefined geographic SRS", 0, "NONE", 0, "undefined", "undefined geographic coordinate "
     "reference system"),
    ("WGS 84 geodetic", 4326, "EPSG", 4326, _WGS84_WKT, "longitude/latitude coordinates in "
     "decimal degrees on the WGS 84 spheroid"),
)
#: srs_id given to a site CRS that has no EPSG code.
CUSTOM_SRS_ID = 100000


def ensure_gpkg(conn: sqlite3.Connection) -> None:
    """Make ``conn``'s database a GeoPackage 1.2 (idempotent; inside the caller's transaction)."""
    conn.execute(f"PRAGMA application_id = {GPKG_APPLICATION_ID}")
    conn.execute(f"PRAGMA user_version = {GPKG_USER_VERSION}")
    for ddl in _CORE_DDL:
        conn.execute(ddl)
    conn.executemany("INSERT OR IGNORE INTO gpkg_spatial_ref_sys VALUES (?, ?, ?, ?, ?, ?)",
                     _REQUIRED_SRS)


def srs_id_for(conn: sqlite3.Connection, crs: str) -> int:
    """The ``srs_id`` of ``crs`` (any pyproj-readable text), inserted on first use.

    An EPSG CRS keeps its code as ``srs_id``; another gets :data:`CUSTOM_SRS_ID` (+1 per
    further custom CRS). The definition is WKT 1 (GDAL flavour), which every GDAL reads.
    """
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        c = CRS.from_user_input(crs)
    except CRSError as exc:
        raise ConfigError(f"the store's CRS {crs!r} is not a CRS pyproj can read: {exc}") from exc
    epsg = c.to_epsg()
    if epsg is not None:
        row = conn.execute("SELECT srs_id FROM gpkg_spatial_ref_sys WHERE srs_id = ?",
                           (epsg,)).fetchone()
        if row is None:
            conn.execute("INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, 'EPSG', ?, ?, ?)",
                         (c.name, epsg, epsg, c.to_wkt("WKT1_GDAL"), c.name))
        return epsg
    wkt = c.to_wkt("WKT1_GDAL")
    row = conn.execute("SELECT srs_id FROM gpkg_spatial_ref_sys WHERE definition = ?",
                       (wkt,)).fetchone()
    if row is not None:
        return int(row[0])
    top = conn.execute("SELECT max(srs_id) FROM gpkg_spatial_ref_sys").fetchone()[0] or 0
    sid = max(CUSTOM_SRS_ID, int(top) + 1)
    conn.execute("INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, 'NONE', ?, ?, ?)",
                 (c.name or "custom", sid, sid, wkt, c.name))
    return sid


def register_attributes(conn: sqlite3.Connection, table: str, description: str = "") -> None:
    """List the attribute (non-spatial) table ``table`` in ``gpkg_contents``.

    QGIS and GDAL then show it as a table layer. Give the table an ``INTEGER PRIMARY KEY``
    column (GDAL uses it as the feature id).
    """
    conn.execute("INSERT OR REPLACE INTO gpkg_contents (table_name, data_type, identifier, "
                 "description) VALUES (?, 'attributes', ?, ?)", (table, table, description))


def register_points(conn: sqlite3.Connection, table: str, srs_id: int, geom_column: str = "geom",
                    z: bool = True, description: str = "") -> None:
    """List ``table`` as a POINT (Z) feature table of ``srs_id`` in the GeoPackage registry."""
    conn.execute("INSERT OR REPLACE INTO gpkg_contents (table_name, data_type, identifier, "
                 "description, srs_id) VALUES (?, 'features', ?, ?, ?)",
                 (table, table, description, srs_id))
    conn.execute("INSERT OR REPLACE INTO gpkg_geometry_columns VALUES (?, ?, 'POINT', ?, ?, 0)",
                 (table, geom_column, srs_id, 1 if z else 0))


def update_extent(conn: sqlite3.Connection, table: str, min_x: float, min_y: float,
                  max_x: float, max_y: float) -> None:
    """Record a feature table's bounding box in ``gpkg_contents`` (QGIS zooms to it)."""
    conn.execute("UPDATE gpkg_contents SET min_x = ?, min_y = ?, max_x = ?, max_y = ?, "
                 "last_change = strftime('%Y-%m-%dT%H:%M:%fZ','now') WHERE table_name = ?",
                 (min_x, min_y, max_x, max_y, table))


def point_blob(x: float, y: float, z: float | None, srs_id: int) -> bytes:
    """A GeoPackage geometry blob of a point (2D, or 3D when ``z`` is given).

    Non-finite coordinates give the empty point (the GeoPackage "empty" flag, NaN
    coordinates), so a node without a 3D position keeps its row.
    """
    coords = (x, y) if z is None else (x, y, z)
    empty = not all(math.isfinite(float(c)) for c in coords)
    flags = 0x01 | (0x10 if empty else 0)          # little endian, no envelope, empty flag
    header = b"GP" + bytes((0, flags)) + struct.pack("<i", srs_id)
    if empty:
        coords = tuple(float("nan") for _ in coords)
    wkb_type = 1 if z is None else 1001            # ISO WKB Point / Point Z
    return header + struct.pack("<BI", 1, wkb_type) + struct.pack(f"<{len(coords)}d", *coords)


def point_from_blob(blob) -> tuple | None:
    """``(x, y, z)`` of a GeoPackage point blob (z None for 2D; NaN for the empty point);
    None for NULL."""
    if blob is None:
        return None
    b = bytes(blob)
    if b[:2] != b"GP":
        raise ValueError("not a GeoPackage geometry blob")
    flags = b[3]
    envelope = (0, 32, 48, 48, 64)[(flags >> 1) & 0x07]
    from ._postgis import point_from_ewkb

    return point_from_ewkb(b[8 + envelope:])
