"""The node time series as a live layer of the GeoPackage store (migration 5): the view
``node_series`` equals the product layer ``write_node_series`` writes, row for row; GDAL reads
``time_utc`` as DateTime; a store at schema 4 migrates (and a migration killed half-way leaves
it at 4); the temporal filter QGIS sends reads one date through the index.

The store is written with the store API and known values (no run): 3 nodes of cam1 (node 2
without a position on its surface) and 2 of cam2, 4 dates (whole seconds, as the run writes
them), NULL values where a node is masked. Values are compared exactly: both layers carry the
same float64 numbers from the same rows.
"""

from __future__ import annotations

import math
import shutil
import sqlite3
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from diphorm.core.store import MIGRATIONS, Store
from diphorm.core.store._monitoring import write_nodes, write_series
from diphorm.core.store._series_layer import SERIES_VIEW_FIELDS

CRS = "EPSG:32633"
TIMES = ["2024-03-01T09:30:00Z", "2024-03-02T09:30:00Z", "2024-03-03T09:30:17Z",
         "2024-03-04T09:30:00Z"]
#: (camera, number of nodes)
CAMERAS = (("cam1", 3), ("cam2", 2))
#: QGIS 3.22's temporal filter of the frame 2024-03-02 (what it hands GDAL; see the module
#: docstring of diphorm.core.store._series_layer)
QGIS_FILTER = ("((time_utc >= '2024-03-02T00:00:00.000') AND (time_utc < "
               "'2024-03-03T00:00:00.000')) OR (time_utc IS NULL)")


def _xyz(camera: str, k: int) -> tuple:
    if camera == "cam1" and k == 2:
        return (math.nan, math.nan, math.nan)          # no depth: the empty point
    return (500000.0 + 2.0 * k + (100.0 if camera == "cam2" else 0.0), 4500000.5 + k, 812.25)


def _row(camera: str, k: int, i: int, t: str, epoch: str = "e0") -> tuple:
    masked = camera == "cam1" and k == 1 and i == 2
    de, dn, dz = (None, None, None) if masked else (0.5 * k * i, -0.25 * i, 0.125 * k)
    mag = None if masked else math.sqrt(de * de + dn * dn + dz * dz)
    vel = None if i == 0 or masked else 0.5 * k
    return (camera, k, epoch, t, t[:10], de, dn, dz, mag, 0.3 + 0.1 * k, vel, int(i == 1),
            0, "masked" if masked else ("interpolated" if i == 1 else "ok"), "network")


def _fill(store, times=TIMES) -> int:
    """The nodes and series of :data:`CAMERAS`; the number of series rows."""
    n_rows = 0
    for camera, n in CAMERAS:
        xyz = np.array([_xyz(camera, k) for k in range(n)])
        write_nodes(store, camera, "e0", np.arange(n) * 10.0, np.zeros(n), xyz,
                    np.full(n, 31.5), np.full(n, 0.012), np.ones(n, bool), np.zeros(n, bool),
                    np.zeros(n, bool))
        rows = [_row(camera, k, i, t) for k in range(n) for i, t in enumerate(times)]
        write_series(store, camera, "network", rows)
        n_rows += len(rows)
    return n_rows


@pytest.fixture
def store_path(tmp_path):
    path = tmp_path / "diphorm.gpkg"
    with Store.open(path, crs=CRS) as store:
        _fill(store)
    return path


def _product(store_path, tmp_path):
    """The product layer of the whole record of each camera, as ``diphorm export`` writes it
    (``_frames`` is what export_site reads; no period: every date)."""
    import pandas as pd

    gpd = pytest.importorskip("geopandas")
    from diphorm.core.pipeline._export import _frames
    from diphorm.core.products import write_node_series

    frames = []
    with Store.open(store_path, create=False) as store:
        for camera, _ in CAMERAS:
            series, nodes = _frames(store, camera)
            out = write_node_series(tmp_path / f"node_series_{camera}.gpkg", series, nodes, CRS)
            frames.append(gpd.read_file(out, layer="node_series"))
    return gpd.GeoDataFrame(pd.concat(frames, ignore_index=True), crs=frames[0].crs)


def _sorted(frame):
    return frame.sort_values(["camera", "node_id", "time_utc"]).reset_index(drop=True)


def test_the_view_is_the_product_layer_row_for_row(store_path, tmp_path):
    """Same fields in the same order, same values, same points (the empty point of the node
    without depth where the product has no geometry), and time_utc a datetime."""
    import pandas as pd
    from pandas.api.types import is_datetime64_any_dtype

    gpd = pytest.importorskip("geopandas")
    from diphorm.core.products import SERIES_FIELDS

    assert SERIES_VIEW_FIELDS == SERIES_FIELDS
    view = _sorted(gpd.read_file(store_path, layer="node_series"))
    prod = _sorted(_product(store_path, tmp_path))
    assert list(view.columns) == list(prod.columns) == [*SERIES_FIELDS, "geometry"]
    assert len(view) == len(prod) == sum(n for _, n in CAMERAS) * len(TIMES)
    assert view.crs == prod.crs and view.crs.to_epsg() == 32633
    assert is_datetime64_any_dtype(view["time_utc"]) and is_datetime64_any_dtype(prod["time_utc"])
    # the product writes interpolated as int32 (GDAL: Integer), the view has the store's
    # INTEGER (Integer64); fiona reads both as int64, pyogrio as int32 and int64
    for frame in (view, prod):
        frame["interpolated"] = frame["interpolated"].astype("int64")
    pd.testing.assert_frame_equal(pd.DataFrame(view.drop(columns="geometry")),
                                  pd.DataFrame(prod.drop(columns="geometry")), check_exact=True)
    assert (view["time_utc"].dt.second == 17).sum() == 5
    assert view["ncc"].isna().all() and view["de_mm"].isna().sum() == 1
    no_depth = (view["camera"] == "cam1") & (view["node_id"] == 2)
    assert prod.geometry[no_depth].isna().all() and view.geometry[no_depth].is_empty.all()
    have = ~no_depth
    assert list(view.geometry[have].to_wkb()) == list(prod.geometry[have].to_wkb())
    assert view.geometry[have].has_z.all()


def test_the_view_follows_every_write_of_the_series(store_path):
    """A new date, a date dropped and a camera's series replaced show at once; series_dates
    holds exactly the record's dates."""
    gpd = pytest.importorskip("geopandas")
    new = "2024-03-05T09:30:00Z"
    with Store.open(store_path, create=False) as store:
        write_series(store, "cam1", "network", [_row("cam1", k, 4, new) for k in range(3)],
                     drop_times=[TIMES[0]])
        dates = [r[0] for r in store.query("SELECT time_utc FROM series_dates ORDER BY 1")]
        # cam2 keeps TIMES[0]
        assert dates == [*TIMES, new]
        write_series(store, "cam2", "network", [_row("cam2", k, 1, TIMES[1]) for k in range(2)])
        dates = [r[0] for r in store.query("SELECT time_gpkg FROM series_dates ORDER BY 1")]
        assert dates == ["2024-03-02T09:30:00.000Z", "2024-03-03T09:30:17.000Z",
                         "2024-03-04T09:30:00.000Z", "2024-03-05T09:30:00.000Z"]
    view = gpd.read_file(store_path, layer="node_series")
    assert len(view) == 3 * 4 + 2
    assert sorted(view.loc[view["camera"] == "cam2", "time_utc"].dt.day.unique()) == [2]


def test_each_date_is_on_the_surface_of_its_epoch(tmp_path):
    """A record with a second surface epoch from its third date: the view puts each date's
    point on that date's epoch (the product file puts every date on the node's last one)."""
    gpd = pytest.importorskip("geopandas")
    path = tmp_path / "diphorm.gpkg"
    with Store.open(path, crs=CRS) as store:
        for epoch, z in (("e0", 812.25), ("e1", 809.75)):
            write_nodes(store, "cam1", epoch, np.zeros(1), np.zeros(1),
                        np.array([[500000.0, 4500000.5, z]]), np.ones(1), np.ones(1),
                        np.ones(1, bool), np.zeros(1, bool), np.zeros(1, bool))
        write_series(store, "cam1", "network", [_row("cam1", 0, i, t, "e0" if i < 2 else "e1")
                                                for i, t in enumerate(TIMES)])
    view = gpd.read_file(path, layer="node_series").sort_values("time_utc")
    assert list(view["epoch"]) == ["e0", "e0", "e1", "e1"]
    assert [g.z for g in view.geometry] == [812.25, 812.25, 809.75, 809.75]


@pytest.mark.skipif(shutil.which("ogrinfo") is None, reason="GDAL's ogrinfo is not installed")
def test_gdal_reads_the_view_as_a_point_z_layer_with_a_datetime_and_no_warning(store_path):
    """The system GDAL (3.6 on Debian 12, what QGIS 3.22 reads with): every feature read, no
    'non-conformant content' warning (the DateTime text is the GeoPackage's), OGC_FID the FID."""
    proc = subprocess.run(["ogrinfo", "-al", "-where", "node_id = 0", str(store_path),
                           "node_series"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr
    out = proc.stdout
    assert "Geometry: 3D Point" in out or "Geometry: Point Z" in out
    assert "FID Column = OGC_FID" in out and "32633" in out
    assert "time_utc: DateTime" in out and "ncc: Real" in out and "de_mm: Real" in out
    assert "Feature Count: 8" in out          # node 0 of both cameras × 4 dates
    assert "time_utc (DateTime) = 2024/03/03 09:30:17+00" in out
    assert "Extent: (500000.000000, 4500000.500000) - (500102.000000, 4500001.500000)" in out


def test_gdals_bookkeeping_of_the_view_is_there_and_its_count_forgotten_on_writes(store_path):
    """sqlite_sequence names the view (GDAL reads its FID range there instead of MAX(OGC_FID)
    over the view), gpkg_ogr_contents holds it without a count after every write of the series
    or the nodes (GDAL counts it when asked; a count GDAL kept is not left stale), and no table
    of the store is in gpkg_ogr_contents (GDAL would trust a count nobody updates)."""
    con = sqlite3.connect(store_path)
    assert con.execute("SELECT seq FROM sqlite_sequence WHERE name = 'node_series'"
                       ).fetchall() == [(0,)]
    assert con.execute("SELECT * FROM gpkg_ogr_contents").fetchall() == [("node_series", None)]
    con.execute("UPDATE gpkg_ogr_contents SET feature_count = 7")       # as GDAL keeps one
    con.commit()
    con.close()
    with Store.open(store_path, create=False) as store:
        write_series(store, "cam2", "network", [], updates=[_row("cam2", 0, 0, TIMES[0])],
                     drop_times=[])
        assert store.query("SELECT feature_count FROM gpkg_ogr_contents")[0][0] is None
        with store.transaction() as conn:
            conn.execute("UPDATE gpkg_ogr_contents SET feature_count = 7")
        write_nodes(store, "cam2", "e1", np.zeros(1), np.zeros(1), np.array([[1.0, 2.0, 3.0]]),
                    np.ones(1), np.ones(1), np.ones(1, bool), np.zeros(1, bool),
                    np.zeros(1, bool))
        assert store.query("SELECT feature_count FROM gpkg_ogr_contents")[0][0] is None


def test_one_date_is_read_through_the_index_not_the_whole_record(store_path):
    """The filter QGIS's temporal controller sends picks the date in series_dates and that
    date's rows by the series_time index (EXPLAIN QUERY PLAN: no scan of series)."""
    con = sqlite3.connect(store_path)
    plan = [r[3] for r in con.execute(f"EXPLAIN QUERY PLAN SELECT * FROM node_series WHERE "
                                      f"{QGIS_FILTER}")]
    rows = con.execute(f"SELECT camera, node_id, time_utc FROM node_series WHERE "
                       f"{QGIS_FILTER}").fetchall()
    con.close()
    assert not [p for p in plan if p.startswith("SCAN s")], plan
    assert any("series_time" in p for p in plan), plan
    assert sorted(rows) == sorted((c, k, "2024-03-02T09:30:00.000Z") for c, n in CAMERAS
                                  for k in range(n))


def _v4_store(path):
    """A store at schema 4 (the migrations before this one) with the record of _fill."""
    with Store.open(path, crs=CRS, migrations=MIGRATIONS[:4]) as store:
        n = _fill(store)
        assert store.schema_version == 4 and not store.has_table("series_dates")
    return n


def test_a_store_at_schema_4_migrates_and_its_view_reads(tmp_path):
    gpd = pytest.importorskip("geopandas")
    path = tmp_path / "diphorm.gpkg"
    n = _v4_store(path)
    con = sqlite3.connect(path)
    assert con.execute("SELECT count(*) FROM sqlite_master WHERE name = 'node_series'"
                       ).fetchone()[0] == 0
    con.close()
    with Store.open(path, crs=CRS) as store:
        assert (store.migrated_from, store.schema_version) == (4, 5)
        assert [r[0] for r in store.query("SELECT time_utc FROM series_dates ORDER BY 1")] == \
            TIMES
        ext = store.query("SELECT min_x, min_y, max_x, max_y FROM gpkg_contents WHERE "
                          "table_name = 'node_series'")[0]
        assert tuple(ext) == (500000.0, 4500000.5, 500102.0, 4500001.5)
    view = gpd.read_file(path, layer="node_series")
    assert len(view) == n and view.crs.to_epsg() == 32633


def test_a_migration_killed_half_way_leaves_the_store_at_schema_4(tmp_path):
    """Killed after the view and its table were made, before the commit: the migration's
    transaction is rolled back (SQLite's journal), the store is at 4 as it was, and the next
    opening migrates it."""
    path = tmp_path / "diphorm.gpkg"
    n = _v4_store(path)
    script = textwrap.dedent(f"""
        import os
        from diphorm.core.store import MIGRATIONS, Migration, Store

        def killed(conn):
            MIGRATIONS[4].apply(conn)
            assert conn.execute("SELECT count(*) FROM node_series").fetchone()[0] == {n}
            os._exit(9)          # killed before the commit

        Store.open({str(path)!r}, crs={CRS!r},
                   migrations=[*MIGRATIONS[:4], Migration(5, "killed", killed)])
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 9, proc.stderr
    con = sqlite3.connect(path)
    assert con.execute("SELECT max(version) FROM diphorm_migrations").fetchone()[0] == 4
    assert con.execute("SELECT count(*) FROM sqlite_master WHERE name IN ('node_series', "
                       "'series_dates', 'series_time')").fetchone()[0] == 0
    assert con.execute("SELECT count(*) FROM gpkg_contents WHERE table_name IN "
                       "('node_series', 'series_dates')").fetchone()[0] == 0
    con.close()
    with Store.open(path, crs=CRS) as store:
        assert store.schema_version == 5
        assert store.query("SELECT count(*) FROM node_series")[0][0] == n


def test_a_gpkg_copy_fills_its_dates_from_the_series(store_path, tmp_path):
    """series_dates is the store's own: not copied, made again by the target."""
    from diphorm.core.store import copy_store

    with Store.open(store_path, create=False) as src, \
            Store.open(tmp_path / "copy.gpkg", crs=CRS) as dst:
        counts = copy_store(src, dst)
        assert "series_dates" not in counts
        assert dst.query("SELECT count(*) FROM series_dates")[0][0] == len(TIMES)
        assert dst.query("SELECT count(*) FROM node_series")[0][0] == \
            src.query("SELECT count(*) FROM node_series")[0][0] == counts["series"]
