"""The live node time series of a GeoPackage store in QGIS: the store's view ``node_series``
through the OGR provider (GDAL 3.6 in QGIS 3.22), styled ``nodes3d``, temporal on a DateTime
``time_utc``; one frame of the temporal controller gives that date's rows; an older store
(no view) gives None and the site project falls back to the product file.

The store is the history tests' (tests/pipeline/test_history.py: 9 nodes × 5 dates, known
values); counts and dates are compared exactly.
"""

from __future__ import annotations

import importlib.util
import sqlite3
from pathlib import Path

from osgeo import gdal
from qgis.core import (
    QgsDateTimeRange,
    QgsFeatureRequest,
    QgsVectorLayerTemporalContext,
    QgsWkbTypes,
)
from qgis.PyQt.QtCore import QDate, QDateTime, Qt, QTime

from diphorm.core.site import load_site
from diphorm.diphorm_qgis.compat import VECTOR_TEMPORAL_INSTANT_FROM_FIELD

ROOT = Path(__file__).resolve().parents[2]


def _module(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


H = _module("diphorm_history_site", ROOT / "tests" / "pipeline" / "test_history.py")
PG = _module("diphorm_postgis_layers", ROOT / "tests" / "qgis" / "test_postgis_layers.py")


def _utc(day: int) -> QDateTime:
    return QDateTime(QDate(2024, 1, day), QTime(0, 0), Qt.TimeSpec.UTC)


def _rows_with_a_node(site_dir) -> int:
    con = sqlite3.connect(site_dir / "diphorm.gpkg")
    n = con.execute("SELECT count(*) FROM series s JOIN nodes n ON n.camera = s.camera AND "
                    "n.epoch = s.epoch AND n.node_id = s.node_id").fetchone()[0]
    con.close()
    return n


def test_the_live_series_of_a_geopackage_is_the_stores_view(qgis_app, tmp_path):
    from diphorm.diphorm_qgis.store_layers import store_series_layer

    site_dir = H.make_history_site(tmp_path / "site", with_targets=False)
    layer = store_series_layer(load_site(site_dir, check_files=False))
    assert layer.isValid() and layer.providerType() == "ogr"
    assert layer.source().endswith("diphorm.gpkg|layername=node_series")
    assert QgsWkbTypes.hasZ(layer.wkbType()) and layer.crs().authid() == "EPSG:32633"
    assert layer.fields().field("time_utc").typeName() == "DateTime"
    PG._assert_nodes3d_style(layer)
    props = layer.temporalProperties()
    assert props.isActive() and props.startField() == "time_utc"
    assert props.mode() == VECTOR_TEMPORAL_INSTANT_FROM_FIELD
    assert layer.featureCount() == _rows_with_a_node(site_dir) == 9 * len(H.TIMES)
    # the frame of 2024-01-03 (the controller's filter for one day) holds that date's 9 rows
    ctx = QgsVectorLayerTemporalContext()
    ctx.setLayer(layer)
    frame = props.createFilterString(ctx, QgsDateTimeRange(_utc(3), _utc(4), True, False))
    got = [(f["node_id"], f["time_utc"].toUTC().toString("yyyy-MM-ddTHH:mm:ssZ"), f["de_mm"])
           for f in layer.getFeatures(QgsFeatureRequest().setFilterExpression(frame))]
    want = []
    for k in range(9):
        de = H.node_value(k, 2)[0]
        want.append((k, H.TIMES[2], None if H.node_status(k, 2) == "masked" else de))
    assert sorted(got, key=lambda g: g[0]) == want
    # a count QGIS takes as exact past its threshold of 100 000 rows (its estimate of a
    # GeoPackage layer there, MAX(ROWID) − MIN(ROWID) + 1, is 1 for a view): the threshold
    # lowered under the 45 rows here
    gdal.SetConfigOption("QGIS_GPKG_FC_THRESHOLD", "10")
    try:
        counted = store_series_layer(load_site(site_dir, check_files=False))
        assert counted.featureCount() == 45
    finally:
        gdal.SetConfigOption("QGIS_GPKG_FC_THRESHOLD", None)
    # only one camera's series (counted by reading: QGIS 3.22's featureCount() of an OGR
    # GeoPackage layer leaves its subset string out, for a table as for this view)
    for camera, n in (("cam1", 45), ("cam9", 0)):
        one = store_series_layer(load_site(site_dir, check_files=False), camera=camera)
        assert sum(1 for _ in one.getFeatures()) == n, camera
    del layer, one, counted


def test_a_store_without_the_view_has_no_live_series(qgis_app, tmp_path):
    """A GeoPackage store written before migration 5 (here: its view removed): None, so the
    site project takes the product file."""
    from diphorm.diphorm_qgis.store_layers import store_series_layer

    site_dir = H.make_history_site(tmp_path / "site", with_targets=False)
    con = sqlite3.connect(site_dir / "diphorm.gpkg")
    con.execute("DELETE FROM gpkg_geometry_columns WHERE table_name = 'node_series'")
    con.execute("DELETE FROM gpkg_contents WHERE table_name = 'node_series'")
    con.execute("DROP VIEW node_series")
    con.commit()
    con.close()
    assert store_series_layer(load_site(site_dir, check_files=False)) is None
