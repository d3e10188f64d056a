"""The store foundation: a GeoPackage that GDAL/QGIS open cleanly, migrations, transactions."""

from __future__ import annotations

import shutil
import sqlite3
import subprocess
import sys
import textwrap

import pytest

from diphorm.core.errors import ConfigError, InputError
from diphorm.core.store import (
    MIGRATIONS,
    Migration,
    Store,
    point_blob,
    register_attributes,
    register_points,
    update_extent,
)

CRS = "EPSG:32633"


def test_new_store_is_a_geopackage_1_2_with_the_site_crs(tmp_path):
    with Store.open(tmp_path / "diphorm.gpkg", crs=CRS) as store:
        assert store.schema_version == max(m.version for m in MIGRATIONS)
        assert store.crs == CRS and store.srs_id == 32633
        assert {"gpkg_contents", "gpkg_spatial_ref_sys", "gpkg_geometry_columns", "runs",
                "diphorm_meta", "diphorm_migrations"} <= set(store.tables())
    con = sqlite3.connect(tmp_path / "diphorm.gpkg")
    assert con.execute("PRAGMA application_id").fetchone()[0] == 0x47504B47
    assert con.execute("PRAGMA user_version").fetchone()[0] == 10200
    con.close()


def test_reopening_applies_nothing_twice(tmp_path):
    path = tmp_path / "s.gpkg"
    Store.open(path, crs=CRS).close()
    with Store.open(path, crs=CRS) as store:
        rows = store.query("SELECT version FROM diphorm_migrations")
        assert [r["version"] for r in rows] == sorted(m.version for m in MIGRATIONS)


def test_a_new_migration_is_applied_once_in_order(tmp_path):
    path = tmp_path / "s.gpkg"
    Store.open(path, crs=CRS).close()
    calls = []

    def v99(conn):
        calls.append(99)
        conn.execute("CREATE TABLE extra (id INTEGER PRIMARY KEY, a TEXT)")
        register_attributes(conn, "extra", "a test table")

    more = [*MIGRATIONS, Migration(99, "extra", v99)]
    for _ in range(2):
        with Store.open(path, crs=CRS, migrations=more) as store:
            assert store.schema_version == 99
    assert calls == [99]
    # the older program refuses the newer store instead of misreading it
    with pytest.raises(ConfigError, match="newer DIPHORM"):
        Store.open(path, crs=CRS)


def test_a_failing_migration_leaves_the_store_as_it_was(tmp_path):
    path = tmp_path / "s.gpkg"
    Store.open(path, crs=CRS).close()

    def broken(conn):
        conn.execute("CREATE TABLE half (id INTEGER PRIMARY KEY)")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        Store.open(path, crs=CRS, migrations=[*MIGRATIONS, Migration(50, "broken", broken)])
    with Store.open(path, crs=CRS) as store:
        assert "half" not in store.tables()
        assert store.schema_version == max(m.version for m in MIGRATIONS)


def test_transaction_rolls_back_on_error_and_nests(tmp_path):
    with Store.open(tmp_path / "s.gpkg", crs=CRS) as store:
        with pytest.raises(ValueError):
            with store.transaction() as conn:
                conn.execute("INSERT INTO runs (started_utc, version) VALUES ('t', 'v')")
                raise ValueError("stop")
        assert store.query("SELECT count(*) FROM runs")[0][0] == 0
        with store.transaction() as conn:
            conn.execute("INSERT INTO runs (started_utc, version) VALUES ('t', 'v')")
            with store.transaction() as inner:
                inner.execute("INSERT INTO runs (started_utc, version) VALUES ('t2', 'v')")
        assert store.query("SELECT count(*) FROM runs")[0][0] == 2


def test_a_process_killed_inside_a_transaction_leaves_no_row(tmp_path):
    path = tmp_path / "s.gpkg"
    Store.open(path, crs=CRS).close()
    script = textwrap.dedent(f"""
        import os
        from diphorm.core.store import Store
        store = Store.open({str(path)!r}, crs={CRS!r})
        with store.transaction() as conn:
            for i in range(1000):
                conn.execute("INSERT INTO runs (started_utc, version) VALUES ('t', 'v')")
            os._exit(9)   # killed before the commit
    """)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert proc.returncode == 9, proc.stderr
    with Store.open(path, crs=CRS) as store:
        assert store.query("SELECT count(*) FROM runs")[0][0] == 0


def test_bad_files_and_crs_changes_are_refused_with_the_path(tmp_path):
    junk = tmp_path / "junk.gpkg"
    junk.write_bytes(b"not a database at all" * 100)
    with pytest.raises(InputError, match="junk.gpkg"):
        Store.open(junk, crs=CRS)
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE t (a)")
    con.close()
    with pytest.raises(InputError, match="not a GeoPackage"):
        Store.open(other, crs=CRS)
    with pytest.raises(InputError, match="no DIPHORM store"):
        Store.open(tmp_path / "missing.gpkg", create=False)
    Store.open(tmp_path / "s.gpkg", crs=CRS).close()
    with pytest.raises(ConfigError, match="EPSG:32633"):
        Store.open(tmp_path / "s.gpkg", crs="EPSG:4326")
    with pytest.raises(ConfigError, match="not a CRS"):
        Store.open(tmp_path / "t.gpkg", crs="no such crs")


def _points_store(path):
    store = Store.open(path, crs=CRS)
    pts = [(296180.123, 5140760.456, 812.5), (296190.0, 5140770.0, 815.0),
           (float("nan"), float("nan"), float("nan"))]
    with store.transaction() as conn:
        conn.execute("CREATE TABLE test_points (fid INTEGER PRIMARY KEY, geom POINT, "
                     "node_id INTEGER, label TEXT)")
        register_points(conn, "test_points", store.srs_id, description="test nodes")
        for i, (x, y, z) in enumerate(pts):
            conn.execute("INSERT INTO test_points (geom, node_id, label) VALUES (?, ?, ?)",
                         (point_blob(x, y, z, store.srs_id), i, f"n{i}"))
        update_extent(conn, "test_points", 296180.123, 5140760.456, 296190.0, 5140770.0)
    store.close()
    return pts


def test_point_layer_reads_back_through_gdal_with_crs_and_float64_coordinates(tmp_path):
    gpd = pytest.importorskip("geopandas")
    path = tmp_path / "s.gpkg"
    pts = _points_store(path)
    gdf = gpd.read_file(path, layer="test_points")
    assert gdf.crs.to_epsg() == 32633
    assert len(gdf) == 3
    # float64 all the way: millimetres survive at UTM eastings
    g0 = gdf.geometry.iloc[0]
    assert abs(g0.x - pts[0][0]) < 1e-9 and abs(g0.y - pts[0][1]) < 1e-9
    assert abs(g0.z - pts[0][2]) < 1e-9
    assert gdf.geometry.iloc[2] is None or gdf.geometry.iloc[2].is_empty
    assert list(gdf["label"]) == ["n0", "n1", "n2"]


@pytest.mark.skipif(shutil.which("ogrinfo") is None, reason="GDAL's ogrinfo is not installed")
def test_ogrinfo_opens_the_store_without_a_warning(tmp_path):
    """GDAL 3.6 (QGIS 3.22 on Debian 12) must read it cleanly: no 'partially supported'."""
    path = tmp_path / "s.gpkg"
    _points_store(path)
    proc = subprocess.run(["ogrinfo", "-so", "-al", str(path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr and "ERROR" not in proc.stderr, proc.stderr
    assert "Feature Count: 3" in proc.stdout.split("Layer name: test_points")[1]
    assert "Point Z" in proc.stdout or "3D Point" in proc.stdout
    assert "32633" in proc.stdout
    assert "runs" in proc.stdout   # the attribute table is listed too
