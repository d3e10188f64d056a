"""Click → history: the map tool finds the clicked node or ROI, the dock plots its series.

The site is the small store of tests/pipeline/test_history.py (known values, 3 × 3 nodes 2 m
apart, one RTS target 1 m east of node 4); a click is a ``QgsMapMouseEvent`` released at the
node's pixel on the canvas. Values are compared to 1e-9 mm (the stored floats themselves).
"""

from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from qgis.core import (
    QgsApplication,
    QgsCoordinateReferenceSystem,
    QgsFeature,
    QgsGeometry,
    QgsPointXY,
    QgsProject,
    QgsRectangle,
    QgsVectorLayer,
)
from qgis.gui import QgsMapMouseEvent
from qgis.PyQt.QtCore import QCoreApplication, QEvent, QPoint, Qt

ROOT = Path(__file__).resolve().parents[2]
OUT = Path("/tmp/diphorm_history_dock")


def _site_module():
    spec = importlib.util.spec_from_file_location(
        "diphorm_history_site", ROOT / "tests" / "pipeline" / "test_history.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


S = _site_module()


@pytest.fixture
def scene(qgis_app, qgis_canvas, tmp_path):
    """A project with the store's nodes layer on a canvas in the site CRS; yields
    ``(canvas, nodes_layer, site)`` and removes every layer afterwards."""
    site = S.make_history_site(tmp_path / "site")
    project = QgsProject.instance()
    layer = QgsVectorLayer(f"{site / 'diphorm.gpkg'}|layername=nodes", "nodes", "ogr")
    assert layer.isValid()
    project.addMapLayer(layer)
    qgis_canvas.setDestinationCrs(QgsCoordinateReferenceSystem(S.CRS))
    qgis_canvas.setLayers([layer])
    qgis_canvas.setExtent(QgsRectangle(S.X0 - 10, S.Y0 - 10, S.X0 + 14, S.Y0 + 14))
    qgis_canvas.setCurrentLayer(layer)
    yield qgis_canvas, layer, site
    qgis_canvas.setLayers([])
    qgis_canvas.setCurrentLayer(None)
    project.removeAllMapLayers()
    QCoreApplication.processEvents()  # the canvas's pending refresh, here rather than later
    qgis_canvas.waitWhileRendering()


@pytest.fixture
def tool(scene):
    from diphorm.diphorm_qgis.history import HistoryDock, HistoryMapTool

    canvas = scene[0]
    dock = HistoryDock()
    t = HistoryMapTool(canvas, dock)
    yield t
    t.clear_marker()
    _dispose(t, dock)


def _dispose(*objects) -> None:
    """Delete Qt objects now: run the plot's pending redraw, then the deferred deletions (left
    to a later test's event processing they break pytest-qgis's exit)."""
    QCoreApplication.processEvents()
    for obj in objects:
        obj.deleteLater()
    QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)


def _click(tool, x: float, y: float):
    """Release the left button at map point (x, y); the history the tool returned."""
    canvas = tool.canvas()
    px = canvas.getCoordinateTransform().transform(QgsPointXY(x, y))
    event = QgsMapMouseEvent(canvas, QEvent.Type.MouseButtonRelease,
                             QPoint(round(px.x()), round(px.y())), Qt.MouseButton.LeftButton)
    tool.last_history = "not clicked"
    tool.canvasReleaseEvent(event)
    assert tool.last_history != "not clicked"
    return tool.last_history


def test_a_click_on_a_node_shows_its_series_and_the_target(tool):
    x, y = S.node_xy(4)
    h = _click(tool, x + 0.2, y - 0.1)  # 0.22 m off: nearer node 4 than any other
    assert h is not None and h.label == "cam1 node 4"
    assert h.time_utc == S.TIMES
    for i in range(len(S.TIMES)):
        if i == S.MASKED_DAY_OF_NODE4:
            assert math.isnan(h.de_mm[i])
            continue
        de, dn, dz, s = S.node_value(4, i)
        assert (h.de_mm[i], h.dn_mm[i], h.dz_mm[i], h.sigma_mm[i]) == \
            pytest.approx((de, dn, dz, s), abs=1e-9)
    assert h.target is not None and h.target.target_id == "T1"
    assert h.target.de_mm == pytest.approx([1, 3, 5, 1], abs=1e-6)  # restarts with the node

    dock = tool.dock
    assert dock.history is h
    ax = dock.axes
    # the four curves, with the stored values (NaN on the masked day)
    for key, label in (("de_mm", "dE"), ("dn_mm", "dN"), ("dz_mm", "dZ"), ("mag_mm", "|d|")):
        line = dock.lines[key]
        assert line.get_label() == label and line in ax.lines
        np.testing.assert_array_equal(np.asarray(line.get_ydata(), float), getattr(h, key))
    # the 1σ band: |d| ± σ on the usable dates (in two pieces: the masked day is a gap)
    verts = np.concatenate([p.vertices[:, 1] for p in dock.band.get_paths()])
    assert len(dock.band.get_paths()) == 2
    ok = np.isfinite(h.mag_mm)
    assert verts.max() == pytest.approx(float(np.max((h.mag_mm + h.sigma_mm)[ok])), abs=1e-9)
    assert verts.min() == pytest.approx(float(np.min((h.mag_mm - h.sigma_mm)[ok])), abs=1e-9)
    # interpolated days: hollow markers at the interpolated date; the RTS curves dashed
    hollow = [ln for ln in ax.lines if ln.get_markerfacecolor() == "white"]
    assert len(hollow) == 4 and all(len(ln.get_xdata()) == 1 for ln in hollow)
    assert set(dock.rts_lines) == {"de_mm", "dn_mm", "dz_mm", "mag_mm"}
    assert all(ln.get_linestyle() == "--" for ln in dock.rts_lines.values())
    # broken where the node restarts: 4 observations and one gap
    y_rts = np.asarray(dock.rts_lines["de_mm"].get_ydata(), float)
    assert y_rts[:3] == pytest.approx([1, 3, 5], abs=1e-6) and np.isnan(y_rts[3])
    assert y_rts[4] == pytest.approx(1.0, abs=1e-6)
    assert "T1" in ax.get_title()
    # a cross on the map at the node
    assert tool.marker is not None and tool.marker.isVisible()
    c = tool.marker.center()
    assert (c.x(), c.y()) == pytest.approx(S.node_xy(4), abs=1e-6)

    OUT.mkdir(exist_ok=True)
    png = dock.export_png(OUT / "history_node4.png")
    assert png.stat().st_size > 10_000
    # the dock itself, as the user sees it
    dock.resize(720, 560)
    dock.show()
    dock.widget().grab().save(str(OUT / "history_dock_node4.png"))
    assert (OUT / "history_dock_node4.png").stat().st_size > 10_000
    dock.hide()
    rows = list(csv.DictReader(dock.export_csv(OUT / "history_node4.csv").read_text()
                               .splitlines()[1:]))
    node_rows = [r for r in rows if r["status"]]
    assert [r["time_utc"] for r in node_rows] == S.TIMES
    assert [float(r["de_mm"]) for r in node_rows if r["de_mm"]] == \
        pytest.approx([S.node_value(4, i)[0] for i in range(5) if i != S.MASKED_DAY_OF_NODE4],
                      abs=1e-3)  # written with 3 decimals
    assert len([r for r in rows if r["rts_target"] == "T1"]) == 4


def test_a_click_between_nodes_takes_the_nearest(tool):
    x, y = S.node_xy(0)
    h = _click(tool, x + 0.7, y + 0.2)  # 0.73 m from node 0, 1.3 m from node 1
    assert h.label == "cam1 node 0"
    assert h.target is not None  # T1 is √13 = 3.6 m from node 0, within 5 m


def test_a_canvas_in_another_crs_finds_the_same_node(tool, scene):
    from qgis.core import QgsCoordinateTransform

    canvas = scene[0]
    web = QgsCoordinateReferenceSystem("EPSG:3857")
    xform = QgsCoordinateTransform(QgsCoordinateReferenceSystem(S.CRS), web,
                                   QgsProject.instance())
    canvas.setDestinationCrs(web)
    lo = xform.transform(QgsPointXY(S.X0 - 10, S.Y0 - 10))
    hi = xform.transform(QgsPointXY(S.X0 + 14, S.Y0 + 14))
    canvas.setExtent(QgsRectangle(lo, hi))
    x, y = S.node_xy(5)
    p = xform.transform(QgsPointXY(x + 0.2, y + 0.3))
    h = _click(tool, p.x(), p.y())
    assert h is not None and h.label == "cam1 node 5"


def test_a_click_far_from_every_node_says_so(tool):
    assert _click(tool, S.X0 - 9, S.Y0 - 9) is None
    text, _ = tool.last_message
    assert text.startswith("No node with a displacement series within")
    assert tool.dock.history is None


def test_another_active_layer_says_what_to_select(tool, scene):
    canvas = scene[0]
    other = QgsVectorLayer("Point?crs=EPSG:32633", "points", "memory")
    QgsProject.instance().addMapLayer(other)
    canvas.setCurrentLayer(other)
    assert tool.point_clicked(QgsPointXY(S.X0, S.Y0)) is None
    assert "'nodes' layer of a site's diphorm.gpkg" in tool.last_message[0]


def test_a_product_layer_of_the_site_finds_its_store(scene, tmp_path):
    import shutil

    from diphorm.diphorm_qgis.history import store_of_layer

    _, nodes, site = scene
    assert store_of_layer(nodes) == site / "diphorm.gpkg"
    product = site / "products" / "cam1" / "20240101_20240105" / "nodes.gpkg"
    product.parent.mkdir(parents=True)
    shutil.copy(site / "targets.gpkg", product)  # any point layer of the site's products
    layer = QgsVectorLayer(str(product), "product", "ogr")
    assert layer.isValid() and store_of_layer(layer) == site / "diphorm.gpkg"
    elsewhere = tmp_path / "elsewhere.gpkg"
    shutil.copy(site / "targets.gpkg", elsewhere)
    other = QgsVectorLayer(str(elsewhere), "other", "ogr")
    assert other.isValid() and store_of_layer(other) is None


def _roi_layer():
    """ROI "A" around nodes 0, 1, 3, 4 (a memory layer in the site CRS)."""
    rois = QgsVectorLayer("Polygon?crs=EPSG:32633&field=roi:string", "rois", "memory")
    f = QgsFeature(rois.fields())
    f["roi"] = "A"
    f.setGeometry(QgsGeometry.fromRect(QgsRectangle(S.X0 - 1, S.Y0 - 1, S.X0 + 3, S.Y0 + 3)))
    rois.dataProvider().addFeatures([f])
    return rois


def test_a_click_in_a_roi_gives_the_mean_of_its_nodes(tool, scene):
    canvas = scene[0]
    rois = _roi_layer()
    QgsProject.instance().addMapLayer(rois)
    canvas.setCurrentLayer(rois)
    h = _click(tool, S.X0 + 0.5, S.Y0 + 0.5)
    assert h.label == "A: mean of 4 nodes (cam1)"
    for i in range(len(S.TIMES)):
        members = [k for k in (0, 1, 3, 4) if S.node_status(k, i) != "masked"]
        mean = np.mean([S.node_value(k, i)[:3] for k in members], axis=0)
        assert (h.de_mm[i], h.dn_mm[i], h.dz_mm[i]) == pytest.approx(tuple(mean), abs=1e-9)
        assert h.n_nodes[i] == len(members)
    assert tool.dock.history is h
    OUT.mkdir(exist_ok=True)
    tool.dock.export_png(OUT / "history_roi_A.png")
    # outside every polygon
    assert _click(tool, S.X0 + 8, S.Y0 + 8) is None
    assert tool.last_message[0] == "No polygon of rois under the click."


def test_a_roi_without_a_store_in_the_project_says_what_to_add(qgis_app, qgis_canvas):
    from diphorm.diphorm_qgis.history import HistoryDock, HistoryMapTool

    rois = _roi_layer()
    QgsProject.instance().addMapLayer(rois)
    qgis_canvas.setCurrentLayer(rois)
    dock = HistoryDock()
    tool = HistoryMapTool(qgis_canvas, dock)
    try:
        assert tool.point_clicked(QgsPointXY(S.X0 + 0.5, S.Y0 + 0.5)) is None
        assert "add the 'nodes' layer of SITE/diphorm.gpkg" in tool.last_message[0]
    finally:
        qgis_canvas.setCurrentLayer(None)
        QgsProject.instance().removeAllMapLayers()
        _dispose(tool, dock)


def test_plugin_menu_and_toolbar_activate_the_tool(qgis_app, qgis_canvas):
    import diphorm

    registry = QgsApplication.processingRegistry()
    if registry.providerById("diphorm") is not None:  # another test's: the plugin adds its own
        registry.removeProvider(registry.providerById("diphorm"))
    iface = mock.MagicMock()
    plugin = diphorm.classFactory(iface)
    plugin.initGui()
    action = plugin.history_action
    assert action is not None and action.isCheckable()
    iface.addToolBarIcon.assert_called_once_with(action)
    assert action in plugin.menu.actions()
    # the action shows the dock and makes the tool the canvas's tool
    iface.mainWindow.return_value = None
    iface.mapCanvas.return_value = qgis_canvas
    assert plugin.show_history_tool() is True
    assert qgis_canvas.mapTool() is plugin.history_tool
    assert plugin.history_tool.action() is action and action.isChecked()
    iface.addDockWidget.assert_called_once()
    iface.mainWindow.return_value = mock.MagicMock()
    plugin.unload()
    QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
    assert qgis_canvas.mapTool() is None and plugin.history_dock is None
    iface.removeToolBarIcon.assert_called_once_with(action)


# ------------------------------------------------------------------------- a PostGIS store
PG_SCHEMA = "history_dock"


@pytest.fixture
def pg_sites(qgis_app, postgis_server, tmp_path):
    """The same record twice: ``gpkg`` (the GeoPackage site) and ``pg`` (a copy of the site
    folder without ``diphorm.gpkg``, whose ``[store]`` is the record copied into PostGIS with
    ``diphorm store copy``): a PostGIS layer can only read PostGIS."""
    import shutil

    from diphorm.core.cli import main

    gpkg = S.make_history_site(tmp_path / "gpkg_site")
    assert main(["store", "copy", str(gpkg), "--to", postgis_server.url, "--schema", PG_SCHEMA,
                 "--quiet"]) == 0
    pg = tmp_path / "pg_site"
    shutil.copytree(gpkg, pg, ignore=shutil.ignore_patterns("diphorm.gpkg*"))
    with open(pg / "site.toml", "a") as f:
        f.write(f'[store]\nurl = "{postgis_server.url}"\nschema = "{PG_SCHEMA}"\n')
    yield gpkg, pg
    postgis_server.drop_schema(PG_SCHEMA)


def _history_tool(canvas, layer):
    from diphorm.diphorm_qgis.history import HistoryDock, HistoryMapTool

    QgsProject.instance().addMapLayer(layer)
    canvas.setDestinationCrs(QgsCoordinateReferenceSystem(S.CRS))
    canvas.setLayers([layer])
    canvas.setExtent(QgsRectangle(S.X0 - 10, S.Y0 - 10, S.X0 + 14, S.Y0 + 14))
    canvas.setCurrentLayer(layer)
    return HistoryMapTool(canvas, HistoryDock())


def _same_history(a, b) -> None:
    """Every curve of two histories equal (exact: the same float64 values both ways)."""
    assert (a.label, a.camera, a.time_utc, a.status) == (b.label, b.camera, b.time_utc, b.status)
    assert (a.x, a.y, a.z) == (b.x, b.y, b.z)
    for key in ("node_ids", "de_mm", "dn_mm", "dz_mm", "mag_mm", "sigma_mm", "interpolated",
                "restart", "n_nodes"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert (a.target is None) == (b.target is None)
    if a.target is not None:
        assert (a.target.target_id, a.target.time_utc) == (b.target.target_id, b.target.time_utc)
        for key in ("de_mm", "dn_mm", "dz_mm", "segment"):
            np.testing.assert_array_equal(getattr(a.target, key), getattr(b.target, key))


def _clicks(canvas, layer):
    """A node click (near node 4, the RTS target beside it) and a ROI click (ROI A) with
    ``layer`` as the project's store layer; the two histories."""
    tool = _history_tool(canvas, layer)
    try:
        x, y = S.node_xy(4)
        node = _click(tool, x + 0.2, y - 0.1)
        assert node is not None, tool.last_message
        rois = _roi_layer()
        QgsProject.instance().addMapLayer(rois)
        canvas.setCurrentLayer(rois)
        roi = _click(tool, S.X0 + 0.5, S.Y0 + 0.5)
        assert roi is not None, tool.last_message
        return node, roi
    finally:
        tool.clear_marker()
        canvas.setLayers([])
        canvas.setCurrentLayer(None)
        QgsProject.instance().removeAllMapLayers()
        QCoreApplication.processEvents()
        canvas.waitWhileRendering()
        _dispose(tool, tool.dock)


def test_a_postgis_node_layer_gives_the_geopackage_layers_history(pg_sites, qgis_canvas):
    from diphorm.core.site import load_site
    from diphorm.diphorm_qgis.history import PostgisSiteStore, store_of_layer
    from diphorm.diphorm_qgis.store_layers import SITE_PROPERTY, store_nodes_layer

    gpkg, pg = pg_sites
    pg_layer = store_nodes_layer(load_site(pg, check_files=False))
    assert pg_layer.isValid() and pg_layer.providerType() == "postgres"
    assert pg_layer.customProperty(SITE_PROPERTY) == str(pg.resolve())
    assert "password" not in pg_layer.source().lower()
    assert store_of_layer(pg_layer) == PostgisSiteStore(pg.resolve())
    gpkg_layer = store_nodes_layer(load_site(gpkg, check_files=False))
    assert gpkg_layer.isValid() and store_of_layer(gpkg_layer) == gpkg / "diphorm.gpkg"

    pg_node, pg_roi = _clicks(qgis_canvas, pg_layer)
    gpkg_node, gpkg_roi = _clicks(qgis_canvas, gpkg_layer)
    # the PostGIS click is the GeoPackage click, and both are the site's truth
    _same_history(pg_node, gpkg_node)
    _same_history(pg_roi, gpkg_roi)
    assert pg_node.label == "cam1 node 4" and pg_node.time_utc == S.TIMES
    for i in range(len(S.TIMES)):
        if i != S.MASKED_DAY_OF_NODE4:
            assert (pg_node.de_mm[i], pg_node.dn_mm[i], pg_node.dz_mm[i],
                    pg_node.sigma_mm[i]) == pytest.approx(S.node_value(4, i), abs=1e-9)
    assert np.isnan(pg_node.de_mm[S.MASKED_DAY_OF_NODE4])
    assert pg_node.interpolated.tolist() == [i == S.INTERPOLATED_DAY for i in range(5)]
    assert pg_node.restart.tolist() == [i == S.RESTART_DAY for i in range(5)]
    assert pg_node.target is not None and pg_node.target.target_id == "T1"
    assert pg_roi.label == "A: mean of 4 nodes (cam1)"


def test_a_postgis_layer_without_its_site_says_what_to_select(pg_sites, qgis_canvas):
    """A PostGIS nodes table added by hand (no site folder on the layer), or one whose site no
    longer names a PostGIS store, is not a store the tool can read: it says so."""
    from diphorm.core.site import load_site
    from diphorm.diphorm_qgis.history import store_of_layer
    from diphorm.diphorm_qgis.store_layers import SITE_PROPERTY, store_nodes_layer

    gpkg, pg = pg_sites
    layer = store_nodes_layer(load_site(pg, check_files=False))
    layer.removeCustomProperty(SITE_PROPERTY)
    assert layer.isValid() and store_of_layer(layer) is None
    tool = _history_tool(qgis_canvas, layer)
    try:
        assert tool.point_clicked(QgsPointXY(*S.node_xy(4))) is None
        assert "'node grid (store)' layer of the site project" in tool.last_message[0]
        layer.setCustomProperty(SITE_PROPERTY, str(gpkg))  # a GeoPackage site: no [store]
        assert store_of_layer(layer) is None
        layer.setCustomProperty(SITE_PROPERTY, str(pg / "missing"))
        assert store_of_layer(layer) is None
    finally:
        qgis_canvas.setLayers([])
        qgis_canvas.setCurrentLayer(None)
        QgsProject.instance().removeAllMapLayers()
        _dispose(tool, tool.dock)


def test_a_missing_postgis_store_is_reported_not_raised(pg_sites, qgis_canvas):
    """The site's ``[store] schema`` changed to one that does not exist after the layer was
    made: the click names the missing store."""
    from diphorm.core.site import load_site
    from diphorm.diphorm_qgis.store_layers import store_nodes_layer

    _, pg = pg_sites
    layer = store_nodes_layer(load_site(pg, check_files=False))
    tool = _history_tool(qgis_canvas, layer)
    try:
        toml = pg / "site.toml"
        toml.write_text(toml.read_text().replace(f'"{PG_SCHEMA}"', '"no_such_schema"'))
        assert tool.point_clicked(QgsPointXY(*S.node_xy(4))) is None
        assert "no DIPHORM store at postgresql:///?service=diphorm_test (schema " \
               "no_such_schema)" in tool.last_message[0]
    finally:
        qgis_canvas.setLayers([])
        qgis_canvas.setCurrentLayer(None)
        QgsProject.instance().removeAllMapLayers()
        _dispose(tool, tool.dock)


def test_the_postgis_index_is_read_again_after_a_run(pg_sites):
    """A PostGIS store has no file time: the tool reads its node index again when the store's
    runs change (a run ended since the last click), not on every click."""
    from diphorm.diphorm_qgis.history import PostgisSiteStore, _StoreData, hist_store

    _, pg = pg_sites
    ref = PostgisSiteStore(pg.resolve())
    data = _StoreData(ref)
    with hist_store(ref) as store:
        data.refresh(store)
        first = data.index
        assert first.node_id.tolist() == list(range(9))
        assert data.targets is not None and data.target_note == ""  # T1, T2 of the site
        data.refresh(store)
        assert data.index is first                                  # nothing changed
        with store.transaction() as conn:
            conn.execute("INSERT INTO runs (started_utc, ended_utc, version, outcome) VALUES "
                         "(?, ?, ?, ?)", ("2024-01-06T00:00:00Z", "2024-01-06T00:05:00Z",
                                          "test", "ok"))
        data.refresh(store)
        assert data.index is not first and data.index.node_id.tolist() == list(range(9))
