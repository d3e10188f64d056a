"""The PostGIS back end of the store against a real PostgreSQL + PostGIS server (the
``postgis_server`` fixture): the same schema as the GeoPackage, the dialect, the points, the
locks, the copy both ways, and every refusal (passwords, foreign schemas, newer schemas)."""

from __future__ import annotations

import math
import uuid

import pytest

from diphorm.core.errors import ConfigError, InputError
from diphorm.core.store import (
    MIGRATIONS,
    Migration,
    Store,
    copy_store,
    decode_point,
    latest_version,
    point_blob,
)
from diphorm.core.store._postgis import point_ewkb, scrub, translate

CRS = "EPSG:32633"
LATEST = latest_version()


def _schema() -> str:
    return "t_" + uuid.uuid4().hex[:10]


@pytest.fixture
def pg_store(postgis_server):
    schema = _schema()
    with Store.open_postgis(postgis_server.url, schema, crs=CRS) as store:
        yield store
    postgis_server.drop_schema(schema)


def _columns_and_types(store, table):
    """``[(column, portable type)]``: what both back ends must agree on."""
    if store.backend == "gpkg":
        kinds = {"INTEGER": "int", "TEXT": "text", "REAL": "float", "POINT": "geom"}
        return [(r[1], kinds[r[2]]) for r in store.query(f"PRAGMA table_info({table})")]
    kinds = {"bigint": "int", "integer": "int", "text": "text", "double precision": "float",
             "USER-DEFINED": "geom"}
    return [(r[0], kinds[r[1]]) for r in store.query(
        "SELECT column_name, data_type FROM information_schema.columns WHERE table_schema = "
        "current_schema() AND table_name = ? ORDER BY ordinal_position", (table,))]


def test_the_schema_is_the_geopackage_schema(pg_store, tmp_path):
    """Same tables, same columns in the same order with the same kinds, same migrations."""
    with Store.open(tmp_path / "s.gpkg", crs=CRS) as gpkg:
        # series_dates: the GeoPackage's dates of its node_series view (PostGIS has none)
        want = [t for t in gpkg.tables() if not t.startswith("gpkg_") and t != "series_dates"]
        assert pg_store.tables() == want
        for t in want:
            assert _columns_and_types(pg_store, t) == _columns_and_types(gpkg, t), t
        assert pg_store.schema_version == gpkg.schema_version == LATEST
        assert [tuple(r)[:2] for r in pg_store.query("SELECT version, name FROM "
                                                     "diphorm_migrations ORDER BY version")] == \
            [tuple(r)[:2] for r in gpkg.query("SELECT version, name FROM diphorm_migrations "
                                              "ORDER BY version")]
    assert (pg_store.crs, pg_store.srs_id, pg_store.meta("srs_id")) == (CRS, 32633, "32633")
    # the node layer is a PointZ PostGIS layer of the site CRS (what QGIS lists)
    g = pg_store.query("SELECT type, coord_dimension, srid FROM geometry_columns WHERE "
                       "f_table_schema = current_schema() AND f_table_name = 'nodes'")
    assert [tuple(r) for r in g] == [("POINT", 3, 32633)]
    # tables carry the GeoPackage's descriptions as comments
    c = pg_store.query("SELECT obj_description(to_regclass('series'), 'pg_class')")[0][0]
    assert c.startswith("DIPHORM: cumulative displacement")


def test_reopening_applies_nothing_and_a_newer_schema_is_refused(postgis_server, pg_store):
    schema = pg_store._conn.schema
    with Store.open_postgis(postgis_server.url, schema, crs=CRS) as again:
        assert again.migrated_from == again.schema_version == LATEST
    newer = MIGRATIONS + [Migration(LATEST + 1, "future", lambda conn: conn.execute(
        "CREATE TABLE future (id INTEGER PRIMARY KEY)"))]
    with Store.open_postgis(postgis_server.url, schema, crs=CRS, migrations=newer) as s:
        assert s.migrated_from == LATEST and s.schema_version == LATEST + 1
        assert "future" in s.tables()
    with pytest.raises(ConfigError, match=f"newer DIPHORM .schema {LATEST + 1}; this one knows "
                       f"{LATEST}"):
        Store.open_postgis(postgis_server.url, schema, crs=CRS)


def test_a_failed_step_leaves_nothing(pg_store):
    with pytest.raises(RuntimeError):
        with pg_store.transaction() as conn:
            conn.execute("INSERT INTO runs (started_utc, version) VALUES (?, ?)", ("t", "v"))
            raise RuntimeError("the step failed after its first row")
    assert pg_store.query("SELECT count(*) FROM runs")[0][0] == 0
    with pg_store.transaction() as conn:   # the connection is usable after the rollback
        conn.execute("INSERT INTO runs (started_utc, version) VALUES (?, ?)", ("t", "v"))
    assert pg_store.query("SELECT count(*) FROM runs")[0][0] == 1


def test_dialect_of_the_stage_functions(pg_store):
    """Generated ids, INSERT OR IGNORE, upserts, meta, REAL as 8-byte floats, the empty point."""
    from diphorm.core.store import _acquisition as acq
    from diphorm.core.store import _monitoring as ms

    rec = {"camera": "cam1", "name": "a.jpg", "path": "/x/a.jpg", "size_bytes": 10,
           "sha256": "0" * 64, "source": "folder", "status": "ok", "ingested_utc": "t"}
    ids = acq.add_images(pg_store, [rec, dict(rec, name="b.jpg")])
    assert acq.add_images(pg_store, [rec]) == ids[:1]          # ignored, same id back
    r = {"image_id": ids[0], "rating": 4, "reason": "ok", "method": "rules", "rated_utc": "t"}
    acq.save_ratings(pg_store, [r])
    acq.save_ratings(pg_store, [dict(r, rating=2, reason="fog")])  # replaced
    assert [(x["rating"], x["rating_reason"]) for x in acq.rated_images(pg_store)] == \
        [(2, "fog")]
    run = ms.start_run(pg_store, "1", "h", "cmd", "t0")
    assert ms.start_run(pg_store, "1", "h", "cmd", "t1") == run + 1
    pg_store.set_meta("k", "1")
    pg_store.set_meta("k", "2")
    assert pg_store.meta("k") == "2"
    x = 296180.123456789012
    xyz = [[x, 5140760.987654321, 1234.5678901234], [math.nan, math.nan, math.nan]]
    import numpy as np

    ms.write_nodes(pg_store, "cam1", "e0", [1.5, 2.5], [3.5, 4.5], np.array(xyz), [10.0, 20.0],
                   [0.01, 0.02], [1, 0], [0, 0], [0, 1])
    got = {r["node_id"]: r for r in pg_store.query("SELECT node_id, x, geom, "
                                                   "ST_AsText(geom) AS wkt FROM nodes")}
    assert got[0]["x"] == x                                     # exact: double precision
    assert decode_point(got[0]["geom"]) == tuple(xyz[0])
    assert got[1]["wkt"] == "POINT Z EMPTY" and got[1]["x"] is None
    assert ms.node_positions(pg_store, "cam1", "e0")[0].tolist() == xyz[0]
    # a NaN parameter is stored as NULL, as SQLite stores it (never PostgreSQL's 'NaN')
    with pg_store.transaction() as conn:
        conn.execute("UPDATE nodes SET theta_deg = ? WHERE node_id = 0", (math.nan,))
    assert pg_store.query("SELECT theta_deg FROM nodes WHERE node_id = 0")[0][0] is None


def test_translate_and_points():
    assert translate("SELECT * FROM t WHERE a = ? AND b LIKE '5%'") == \
        "SELECT * FROM t WHERE a = %s AND b LIKE '5%%'"
    assert translate("INSERT OR IGNORE INTO images (a) VALUES (?)") == \
        "INSERT INTO images (a) VALUES (%s) ON CONFLICT DO NOTHING"
    ddl = translate("CREATE TABLE n (fid INTEGER PRIMARY KEY, geom POINT, v REAL, k INTEGER)")
    assert ddl == ("CREATE TABLE n (fid BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY, "
                   "geom geometry, v DOUBLE PRECISION, k INTEGER)")
    with pytest.raises(ValueError, match="use _dialect.upsert"):
        translate("INSERT OR REPLACE INTO t VALUES (?)")
    p = (296180.125, 5140760.5, 1001.25)
    assert decode_point(point_blob(*p, 32633)) == p == decode_point(point_ewkb(*p, 32633))
    assert decode_point(point_ewkb(1.0, 2.0, None, 0)) == (1.0, 2.0, None)
    assert all(math.isnan(v) for v in decode_point(point_ewkb(math.nan, 1.0, 2.0, 32633)))


def test_passwords_are_refused_and_never_repeated(postgis_server):
    for url in ("postgresql://ana:s3cretPW@db.centre/diphorm",
                "postgresql:///diphorm?service=centre&password=s3cretPW"):
        with pytest.raises(ConfigError) as e:
            Store.open_postgis(url, "x", crs=CRS)
        assert "contains a password" in str(e.value) and "PGPASSWORD" in str(e.value)
        assert "s3cretPW" not in str(e.value)
    assert scrub("failed: password=s3cretPW host=x; postgresql://u:s3cretPW@h/db") == \
        "failed: password=*** host=x; postgresql://u:***@h/db"


def test_unreachable_foreign_and_missing_stores(postgis_server):
    with pytest.raises(ConfigError, match="cannot connect to the PostGIS store postgresql:///"
                                          r"\?service=nowhere .schema x.: .*service file"):
        Store.open_postgis("postgresql:///?service=nowhere", "x", crs=CRS)
    with pytest.raises(ConfigError, match="a PostGIS store is a URL"):
        Store.open_postgis("/tmp/x.gpkg", "x", crs=CRS)
    schema = _schema()
    with pytest.raises(InputError, match="no DIPHORM store at .*run `diphorm run`"):
        Store.open_postgis(postgis_server.url, schema, crs=CRS, create=False)
    with postgis_server.connect() as con:
        con.cursor().execute(f"CREATE SCHEMA {schema}; CREATE TABLE {schema}.roads (id int)")
    try:
        with pytest.raises(ConfigError, match="tables that are not a DIPHORM store: give the "
                                              "site another .store. schema"):
            Store.open_postgis(postgis_server.url, schema, crs=CRS)
    finally:
        postgis_server.drop_schema(schema)


def test_another_crs_is_refused(postgis_server, pg_store):
    with pytest.raises(ConfigError, match="holds coordinates in EPSG:32633, not in EPSG:32632"):
        Store.open_postgis(postgis_server.url, pg_store._conn.schema, crs="EPSG:32632")


def test_a_custom_crs_gets_its_own_srid(postgis_server):
    wkt = ('PROJCS["local tm",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,'
           '298.257223563]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],'
           'PROJECTION["Transverse_Mercator"],PARAMETER["latitude_of_origin",46.4],'
           'PARAMETER["central_meridian",12.37],PARAMETER["scale_factor",1],'
           'PARAMETER["false_easting",0],PARAMETER["false_northing",0],UNIT["metre",1]]')
    a, b = _schema(), _schema()
    try:
        with Store.open_postgis(postgis_server.url, a, crs=wkt) as s1, \
                Store.open_postgis(postgis_server.url, b, crs=wkt) as s2:
            assert s1.srs_id == s2.srs_id >= 910000       # one entry for the same CRS
            g = s1.query("SELECT srid FROM geometry_columns WHERE f_table_schema = "
                         "current_schema() AND f_table_name = 'nodes'")
            assert g[0][0] == s1.srs_id
    finally:
        postgis_server.drop_schema(a)
        postgis_server.drop_schema(b)


def test_the_advisory_lock(postgis_server, pg_store):
    """One writer per schema; another schema is free; released at the end of the block."""
    schema = pg_store._conn.schema
    with pg_store.exclusive("a run of A"):
        with Store.open_postgis(postgis_server.url, schema, crs=CRS) as second:
            with pytest.raises(ConfigError) as e:
                with second.exclusive("a run of A"):
                    pass
            assert "a run of A cannot start: another diphorm run writes the PostGIS store" \
                in str(e.value)
            assert "server process" in str(e.value) and "since" in str(e.value)
        other = _schema()
        try:
            with Store.open_postgis(postgis_server.url, other, crs=CRS) as b, \
                    b.exclusive("a run of B"):
                pass
        finally:
            postgis_server.drop_schema(other)
    with Store.open_postgis(postgis_server.url, schema, crs=CRS) as third, \
            third.exclusive("a run of A"):
        pass


def _fill(store):
    """A small record through the stage functions (ids, JSON, NULLs, points, a replace)."""
    import numpy as np

    from diphorm.core.store import _acquisition as acq
    from diphorm.core.store import _monitoring as ms

    ids = acq.add_images(store, [{"camera": "cam1", "name": f"{i}.jpg", "path": f"/s/{i}.jpg",
                                  "size_bytes": i, "sha256": "f" * 64, "source": "folder",
                                  "status": "ok", "ingested_utc": "t", "time_utc": f"2023-10-0{i}"
                                  } for i in range(1, 4)])
    acq.save_ratings(store, [{"image_id": i, "rating": 3, "reason": "ok", "method": "rules",
                              "measures": {"snr": 1.5}, "rated_utc": "t"} for i in ids])
    acq.save_selection(store, [{"camera": "cam1", "day": "2023-10-01", "rank": 0,
                                "image_id": ids[0], "rating": 3}],
                       [{"camera": "cam1", "day": "2023-10-02", "reasons": {"fog": 2}}])
    ms.write_nodes(store, "cam1", "e0", [1.0, 2.0], [3.0, 4.0],
                   np.array([[296180.5, 5140760.25, 1000.125], [np.nan] * 3]), [1.0, np.nan],
                   [0.01, 0.02], [1, 1], [0, 0], [0, 0])
    run = ms.start_run(store, "1", "h", "diphorm run", "t0")
    ms.end_run(store, run, "ok", {"pairs": 2}, "t1", [("cam1", "2023-10-02", "gap", "fog")])
    ms.write_series(store, "cam1", "network", [
        ("cam1", 0, "e0", "2023-10-01T10:00:00Z", "2023-10-01", 0.0, 0.0, 0.0, 0.0, 0.5, None,
         0, 0, "ok", "network")])
    store.set_meta("series:cam1", "abc")


def _dump(store):
    from diphorm.core.store._copy import record_tables

    out = {}
    for t in record_tables(store):
        cols = [c for c in store.columns(t) if c not in ("applied_utc",)]
        rows = []
        for r in store.query(f"SELECT {', '.join(cols)} FROM {t}"):
            d = dict(zip(cols, tuple(r)))
            if "geom" in d:
                d["geom"] = repr(decode_point(d["geom"]))
            if t == "diphorm_meta":
                d.pop("id")
            rows.append(tuple(sorted(d.items())))
        out[t] = sorted(rows)
    return out


def test_copy_both_ways_gives_the_same_record(postgis_server, tmp_path):
    """GeoPackage → PostGIS → GeoPackage: every table equal (ids too), points exact, and the
    copies go on working (the next generated id follows the copied ones)."""
    from diphorm.core.store import _monitoring as ms

    schema = _schema()
    try:
        with Store.open(tmp_path / "a.gpkg", crs=CRS) as a:
            _fill(a)
            want = _dump(a)
            with Store.open_postgis(postgis_server.url, schema, crs=CRS) as pg:
                counts = copy_store(a, pg)
                assert counts["images"] == 3 and counts["nodes"] == 2
                assert _dump(pg) == want
                assert ms.start_run(pg, "1", "h", "c", "t") == 2          # identity follows
                with pytest.raises(ConfigError, match="already holds a record .table runs"):
                    copy_store(a, pg)
                with Store.open(tmp_path / "b.gpkg", crs=CRS) as b:
                    copy_store(pg, b)
                    got = _dump(b)
        assert {t: [r for r in rows if ("id", 2) not in r] if t == "runs" else rows
                for t, rows in got.items()} == want
        import geopandas as gpd

        nodes = gpd.read_file(tmp_path / "b.gpkg", layer="nodes")   # GDAL reads the copy
        assert nodes.crs.to_epsg() == 32633 and nodes.geometry.iloc[0].has_z
        assert nodes.geometry.iloc[0].x == 296180.5
    finally:
        postgis_server.drop_schema(schema)


def test_copy_refuses_other_crs(postgis_server, tmp_path):
    schema = _schema()
    try:
        with Store.open(tmp_path / "a.gpkg", crs=CRS) as a, \
                Store.open_postgis(postgis_server.url, schema, crs="EPSG:32632") as pg:
            with pytest.raises(ConfigError, match="copy into a store of the same CRS"):
                copy_store(a, pg)
    finally:
        postgis_server.drop_schema(schema)
