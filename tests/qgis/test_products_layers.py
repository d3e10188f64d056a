"""QGIS opens the products: CRS, extent, band names, feature counts, styles, temporal settings."""

from __future__ import annotations

import datetime as dt
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))
from series_truth import CRS, T0, X0, Y0, make_series, nodes_grid  # noqa: E402

from diphorm.core.analysis import period_displacement  # noqa: E402
from diphorm.core.io.rasters import write_raster  # noqa: E402


@pytest.fixture
def products(tmp_path):
    from diphorm.core.products import write_arrows, write_map_raster, write_node_series

    nodes = nodes_grid()
    series = make_series(nodes, [0, 5, 10])
    period = period_displacement(series, T0, T0 + dt.timedelta(days=10))
    dem = tmp_path / "dem.tif"
    write_raster(dem, np.zeros((120, 140), np.float32),
                 geotransform=(X0 - 10.0, 0.5, 0.0, Y0 + 45.0, 0.0, -0.5), crs=CRS,
                 nodata=float("nan"))
    tif, grid = write_map_raster(tmp_path / "map.tif", period.merge(nodes, on="node_id"), dem,
                                 CRS, 3.0, factor=2)
    return {"map": (tif, grid), "arrows": write_arrows(tmp_path / "arrows.gpkg", period, nodes,
                                                      CRS, 300.0),
            "series": write_node_series(tmp_path / "series.gpkg", series, nodes, CRS),
            "n_nodes": len(nodes)}


def _vector(path, layer):
    from qgis.core import QgsVectorLayer

    vl = QgsVectorLayer(f"{path}|layername={layer}", layer, "ogr")
    assert vl.isValid(), path
    return vl


def test_map_raster_in_qgis(qgis_app, products):
    from qgis.core import QgsRasterLayer

    tif, grid = products["map"]
    rl = QgsRasterLayer(str(tif), "map")
    assert rl.isValid()
    assert rl.crs().authid() == "EPSG:32633"
    assert rl.bandCount() == 6
    names = [rl.dataProvider().generateBandName(i) for i in range(1, 7)]
    assert all(n for n in names)
    descr = [rl.bandName(i) for i in range(1, 7)]
    assert any("magnitude_mm" in d for d in descr), descr
    x0, s, _, y0, _, _ = grid.geotransform
    e = rl.extent()
    assert e.xMinimum() == pytest.approx(x0) and e.yMaximum() == pytest.approx(y0)
    assert e.width() == pytest.approx(s * grid.shape[1])
    assert rl.dataProvider().sourceNoDataValue(1) == -9999.0
    del rl


def test_arrows_layer_and_style(qgis_app, products):
    vl = _vector(products["arrows"], "arrows")
    assert vl.crs().authid() == "EPSG:32633"
    assert vl.featureCount() == products["n_nodes"]
    msg, ok = vl.loadDefaultStyle()                 # arrows.qml beside the GeoPackage
    assert ok, msg
    r = vl.renderer()
    assert r.type() == "graduatedSymbol" and r.classAttribute() == "mag_mm"
    assert r.ranges()[0].symbol().symbolLayer(0).layerType() == "ArrowLine"
    del vl


def test_node_series_temporal(qgis_app, products):
    from qgis.core import QgsVectorLayerTemporalProperties

    vl = _vector(products["series"], "node_series")
    assert vl.featureCount() == 3 * products["n_nodes"]
    msg, ok = vl.loadDefaultStyle()
    assert ok, msg
    tp = vl.temporalProperties()
    assert tp.isActive() and tp.startField() == "time_utc"
    assert tp.mode() == QgsVectorLayerTemporalProperties.ModeFeatureDateTimeInstantFromField
    f = next(vl.getFeatures())
    assert f["time_utc"].isValid()                   # a DateTime field
    del vl, f
