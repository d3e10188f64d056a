"""The node grid and the live node time series of a PostGIS store in QGIS (issue 14), against the
test server: QGIS's postgres provider through the libpq service and through a QGIS
authentication configuration; styled, temporal, the store's values; the site project."""

from __future__ import annotations

import shutil
import zipfile

import pytest
from qgis.core import QgsApplication, QgsAuthMethodConfig, QgsProject, QgsWkbTypes

from diphorm.core.site import load_site
from diphorm.core.store import Store, copy_store

SCHEMA = "qgis_site"


@pytest.fixture(scope="module")
def pg_site(ran_small_site, postgis_server, tmp_path_factory):
    """A copy of the run tiny site (GeoPackage), its record copied into PostGIS, then the
    GeoPackage removed and ``[store]`` pointed at the copy: every layer below can only come
    from PostGIS."""
    site = tmp_path_factory.mktemp("pg_layers") / "site"
    shutil.copytree(ran_small_site, site)
    toml = site / "site.toml"
    crs = load_site(site).crs
    with Store.open(site / "diphorm.gpkg", create=False) as a, \
            Store.open_postgis(postgis_server.url, SCHEMA, crs=crs) as pg:
        copy_store(a, pg)
    (site / "diphorm.gpkg").unlink()
    toml.write_text(toml.read_text() + f'\n[store]\nurl = "{postgis_server.url}"\n'
                                       f'schema = "{SCHEMA}"\n')
    yield site
    postgis_server.drop_schema(SCHEMA)


def _store_rows(site, sql):
    with Store.open_postgis(load_site(site).store["url"], SCHEMA, create=False) as s:
        return [tuple(r) for r in s.query(sql)]


def _check_nodes(layer, site):
    assert layer.isValid(), layer.dataProvider().error().message()
    assert layer.providerType() == "postgres"
    assert QgsWkbTypes.hasZ(layer.wkbType()) and layer.crs().authid() == "EPSG:32633"
    want = _store_rows(site, "SELECT node_id, x, y, z FROM nodes WHERE epoch = 'e0' AND "
                             "camera = 'cam1' AND x IS NOT NULL ORDER BY node_id")
    assert layer.featureCount() == len(_store_rows(site, "SELECT fid FROM nodes"))
    got = {}
    for f in layer.getFeatures():
        if f["epoch"] == "e0" and f["camera"] == "cam1" and not f.geometry().isEmpty():
            p = f.geometry().constGet()
            got[f["node_id"]] = (p.x(), p.y(), p.z())
    assert [(k, *got[k]) for k in sorted(got)] == want          # exact: float64 both ways


def _assert_nodes3d_style(layer):
    """The product layer's style: ok nodes graduated by ``mag_mm``, every field it names
    present in the layer."""
    assert layer.renderer().type() == "RuleRenderer"
    root = layer.renderer().rootRule()
    filters = [r.filterExpression() for r in root.descendants()]
    assert filters[0] == "\"status\" = 'ok'" and any('"mag_mm"' in f for f in filters[1:])
    assert {"status", "mag_mm"} <= set(layer.fields().names())


def test_the_node_grid_from_postgis(qgis_app, pg_site):
    from diphorm.diphorm_qgis.store_layers import store_nodes_layer

    layer = store_nodes_layer(load_site(pg_site))
    _check_nodes(layer, pg_site)
    del layer


def test_the_live_series_is_styled_temporal_and_the_stores_values(qgis_app, pg_site):
    from diphorm.diphorm_qgis.store_layers import store_series_layer

    layer = store_series_layer(load_site(pg_site))
    assert layer.isValid() and layer.providerType() == "postgres"
    rows = _store_rows(pg_site, "SELECT s.node_id, s.time_utc, s.mag_mm, s.status FROM series s "
                                "ORDER BY s.node_id, s.time_utc")
    assert layer.featureCount() == len(rows) > 0
    _assert_nodes3d_style(layer)
    props = layer.temporalProperties()
    assert props.isActive() and props.startField() == "time_utc"
    assert layer.fields().field("time_utc").typeName().lower().startswith("timestamp")
    got = sorted((f["node_id"], f["time_utc"].toString("yyyy-MM-ddTHH:mm:ssZ"),
                  None if f["mag_mm"] is None or f["mag_mm"] != f["mag_mm"] else f["mag_mm"],
                  f["status"]) for f in layer.getFeatures())
    want = [(n, t, m, s) for n, t, m, s in rows]
    assert [g[:2] for g in got] == [w[:2] for w in want]
    assert all(g[2] == w[2] or (g[2] is None and w[2] is None) for g, w in zip(got, want))
    # only one camera's series
    assert store_series_layer(load_site(pg_site), camera="cam9").featureCount() == 0
    del layer


def test_through_a_qgis_authentication_configuration(qgis_app, pg_site, tmp_path):
    """``[store] authcfg``: QGIS takes the user (and password) from its authentication
    database; the layer's source names only the configuration id."""
    from diphorm.diphorm_qgis.store_layers import store_nodes_layer

    am = QgsApplication.authManager()
    if not am.masterPasswordHashInDatabase():
        assert am.setMasterPassword("diphorm-test-master", True)
    cfg = QgsAuthMethodConfig("Basic")
    cfg.setName("diphorm test store")
    cfg.setConfig("username", "postgres")
    cfg.setConfig("password", "unused-by-trust-auth")
    assert am.storeAuthenticationConfig(cfg)[0]
    toml = pg_site / "site.toml"
    plain = toml.read_text()
    try:
        toml.write_text(plain + f'authcfg = "{cfg.id()}"\n')
        layer = store_nodes_layer(load_site(pg_site))
        assert f"authcfg={cfg.id()}" in layer.source()
        assert "unused-by-trust-auth" not in layer.source()
        _check_nodes(layer, pg_site)
        del layer
    finally:
        toml.write_text(plain)
        am.removeAuthenticationConfig(cfg.id())


def test_a_password_in_the_url_is_refused(qgis_app):
    from diphorm.diphorm_qgis.store_layers import postgis_uri

    with pytest.raises(ValueError, match="contains a password") as e:
        postgis_uri("postgresql://u:TopSecret@h/db")
    assert "TopSecret" not in str(e.value)


def test_the_site_project_reads_the_store_from_postgis(qgis_app, pg_site):
    from diphorm.diphorm_qgis.project import build_site_project

    out = build_site_project(pg_site, pg_site.parent / "pg_project.qgz")
    with zipfile.ZipFile(out) as z:
        qgs = z.read([n for n in z.namelist() if n.endswith(".qgs")][0]).decode()
    assert "service='diphorm_test'" in qgs and "password" not in qgs.lower()
    project = QgsProject()
    assert project.read(str(out))
    names = {lyr.name(): lyr for lyr in project.mapLayers().values()}
    grid, series = names["node grid (store)"], names["node series (temporal)"]
    assert grid.providerType() == series.providerType() == "postgres"
    assert grid.isValid() and series.isValid() and series.temporalProperties().isActive()
    # the saved layers still name their site: the history tool reads its PostGIS store
    from diphorm.diphorm_qgis.history import PostgisSiteStore, store_of_layer
    from diphorm.diphorm_qgis.store_layers import SITE_PROPERTY

    assert grid.customProperty(SITE_PROPERTY) == series.customProperty(SITE_PROPERTY) \
        == "site"                                       # relative to the project's folder
    assert store_of_layer(grid) == store_of_layer(series) == PostgisSiteStore(pg_site.resolve())
    _assert_nodes3d_style(series)
    del names, grid, series
    project.clear()
