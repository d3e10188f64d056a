"""The node time series as a live layer of a GeoPackage store (store migration 5).

The view ``node_series`` is ``series`` joined with each node's position on its surface epoch
(``nodes``, on ``camera, epoch, node_id``), registered in ``gpkg_contents`` and
``gpkg_geometry_columns`` as a PointZ layer of the site CRS: GDAL and QGIS open
``diphorm.gpkg|layername=node_series`` with the fields of the product ``node_series_*.gpkg``
(:data:`~diphorm.core.products.SERIES_FIELDS`), and it always shows the last run without a
file being written.

* ``time_utc`` is a DateTime field. GDAL types a view's column by the declared type of the
  table column it selects, and ``series.time_utc`` is ``TEXT``: the view takes it from the
  small table ``series_dates`` (one row per date of the record: the store's text and the same
  instant as a ``DATETIME`` in the GeoPackage's format ``YYYY-MM-DDTHH:MM:SS.SSSZ``, which
  GDAL 3.6 reads without its "non-conformant content" warning), which
  :func:`record_series_dates` keeps equal to the record's dates wherever series rows are
  written. Rebuilding ``series`` with a ``DATETIME`` column would rewrite every row of the
  record; this table has one row per day.
* ``OGC_FID`` (the ``series`` row id) is the feature id (GDAL's rule for views).
* ``ncc`` is NULL (the series has no NCC: it is a pair's), typed ``REAL`` by selecting it from
  a subquery on ``pair_nodes`` that returns no row (an expression such as ``CAST(NULL AS
  REAL)`` has no declared type, and GDAL would make it a String field).
* A node without a position on its surface has the empty point (the ``nodes`` layer's
  geometry), where the product file has no geometry.
* Two rows of GDAL's own bookkeeping keep QGIS from reading the whole view when it opens the
  layer or counts it (the view has no rowid and no index of its own): ``sqlite_sequence`` holds
  ``node_series`` (GDAL reads it to decide whether the FIDs need 64 bits, else it asks
  ``MAX(OGC_FID)`` of the view at every opening in QGIS: 0.5 s per million rows), and
  ``gpkg_ogr_contents`` (GDAL's feature counts) holds it with no count, so QGIS 3.22 asks GDAL
  for the exact count (a ``COUNT(*)``, which GDAL keeps there until the next write of the
  series forgets it) instead of its estimate of a GeoPackage layer of 100 000 rows or more,
  ``MAX(ROWID) − MIN(ROWID) + 1``, which is 1 for a view after two reads of the whole record.
  A table of the store has no row there (GDAL counts it, and keeps no count it could not
  update).
* A filter on the dates reads only their rows, not the whole record: the QGIS temporal
  controller (3.22) sends each frame to GDAL as ``(("time_utc" >= '2024-01-02T00:00:00.000')
  AND ("time_utc" < '2024-01-03T00:00:00.000')) OR ("time_utc" IS NULL)``, which GDAL passes
  to SQLite as the view's ``WHERE``. ``CROSS JOIN`` keeps ``series_dates`` the outer loop
  (SQLite never reorders it; with a plain join and that ``OR`` it scans ``series``), where the
  filter picks the dates, and the index ``series_time (time_utc, camera)`` gives each date's
  rows.

A PostGIS store gets the index only: its live layer is the query layer of
:mod:`diphorm_qgis.store_layers` (``time_utc::timestamptz``).
"""

from __future__ import annotations

from ._dialect import has_table, is_postgis, register_attributes, register_points, update_extent

__all__ = ["SERIES_VIEW", "SERIES_VIEW_FIELDS", "migration_v5", "record_series_dates",
           "series_layer_changed"]

#: The view's name (the layer name of the product file too).
SERIES_VIEW = "node_series"
#: The view's fields after ``OGC_FID`` and ``geom``, in order (those of the product file).
SERIES_VIEW_FIELDS = ("node_id", "camera", "time_utc", "de_mm", "dn_mm", "dz_mm", "mag_mm",
                      "sigma_mm", "vel_mm_d", "ncc", "theta_deg", "gsd_m", "status",
                      "interpolated", "epoch")
#: The store's time text as the GeoPackage's DateTime text (SQLite reads the ``Z``).
_GPKG_TIME = "strftime('%Y-%m-%dT%H:%M:%fZ', {})"

_VIEW_SQL = f"""CREATE VIEW {SERIES_VIEW} AS SELECT
    s.fid AS OGC_FID, n.geom AS geom, s.node_id AS node_id, s.camera AS camera,
    d.time_gpkg AS time_utc, s.de_mm AS de_mm, s.dn_mm AS dn_mm, s.dz_mm AS dz_mm,
    s.mag_mm AS mag_mm, s.sigma_mm AS sigma_mm, s.vel_mm_d AS vel_mm_d,
    (SELECT ncc FROM pair_nodes WHERE 0) AS ncc,
    n.theta_deg AS theta_deg, n.gsd_m AS gsd_m, s.status AS status,
    s.interpolated AS interpolated, s.epoch AS epoch
    FROM series_dates d
    CROSS JOIN series s ON s.time_utc = d.time_utc
    JOIN nodes n ON n.camera = s.camera AND n.epoch = s.epoch AND n.node_id = s.node_id"""


def migration_v5(conn) -> None:
    """The series' date index; in a GeoPackage the ``series_dates`` table filled from the
    record and the ``node_series`` view registered as a PointZ layer (extent: the nodes')."""
    conn.execute("CREATE INDEX series_time ON series (time_utc, camera)")
    if is_postgis(conn):
        return
    # AUTOINCREMENT: SQLite makes sqlite_sequence, where GDAL finds the view's FID range
    conn.execute("CREATE TABLE series_dates (id INTEGER PRIMARY KEY AUTOINCREMENT, "
                 "time_utc TEXT NOT NULL UNIQUE, time_gpkg DATETIME NOT NULL)")
    register_attributes(conn, "series_dates", "DIPHORM: the dates of the series (the "
                        "node_series layer's DateTime; kept by the store)")
    conn.execute(_VIEW_SQL)
    row = conn.execute("SELECT value FROM diphorm_meta WHERE key = 'srs_id'").fetchone()
    register_points(conn, SERIES_VIEW, int(row[0]) if row is not None else -1,
                    description="DIPHORM: the node time series (a point per node and date on "
                    "the node's surface; time_utc for the temporal controller)")
    # GDAL's tables, as GDAL makes them; seq 0: the FIDs fit in 32 bits
    conn.execute(f"INSERT INTO sqlite_sequence (name, seq) VALUES ('{SERIES_VIEW}', 0)")
    conn.execute("CREATE TABLE IF NOT EXISTS gpkg_ogr_contents (table_name TEXT NOT NULL "
                 "PRIMARY KEY, feature_count INTEGER DEFAULT NULL)")
    conn.execute(f"INSERT OR REPLACE INTO gpkg_ogr_contents VALUES ('{SERIES_VIEW}', NULL)")
    record_series_dates(conn)
    ext = conn.execute("SELECT min(x), min(y), max(x), max(y) FROM nodes").fetchone()
    series_layer_changed(conn, ext if ext[0] is not None else None)


def series_layer_changed(conn, extent=None) -> None:
    """After a write of ``series`` or ``nodes`` (inside its transaction): GDAL's kept count of
    the view is forgotten, and ``extent`` (the nodes' ``min_x, min_y, max_x, max_y``), when
    given, is the view's. Nothing for a PostGIS store or a GeoPackage before migration 5."""
    if is_postgis(conn):
        return
    if extent is not None:
        update_extent(conn, SERIES_VIEW, *extent)
    if has_table(conn, "gpkg_ogr_contents"):
        conn.execute("UPDATE gpkg_ogr_contents SET feature_count = NULL WHERE table_name = ?",
                     (SERIES_VIEW,))


def record_series_dates(conn, times=None) -> None:
    """Keep ``series_dates`` the dates of the record after series rows were written (inside
    the writer's transaction): add ``times`` (the ``time_utc`` texts of the rows inserted;
    None: every date of ``series``), remove the dates no row has any more. Nothing for a
    PostGIS store or a GeoPackage before migration 5."""
    if is_postgis(conn) or not has_table(conn, "series_dates"):
        return
    sql = "INSERT OR IGNORE INTO series_dates (time_utc, time_gpkg) "
    if times is None:
        conn.execute(sql + f"SELECT DISTINCT time_utc, {_GPKG_TIME.format('time_utc')} "
                     "FROM series")
    else:
        conn.executemany(sql + f"VALUES (?, {_GPKG_TIME.format('?')})",
                         [(t, t) for t in sorted(set(times))])
    # one index seek per date (series_time)
    conn.execute("DELETE FROM series_dates WHERE NOT EXISTS (SELECT 1 FROM series s WHERE "
                 "s.time_utc = series_dates.time_utc)")
    series_layer_changed(conn)
