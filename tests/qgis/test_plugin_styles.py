"""The QML styles, the style_output helper and the temporal properties, on layers with known
content: which features draw, in which class colour, and which day shows which node."""

from __future__ import annotations

import pytest
from qgis.core import (
    QgsDateTimeRange,
    QgsFeature,
    QgsGeometry,
    QgsPoint,
    QgsPointXY,
    QgsProcessingContext,
    QgsProcessingFeedback,
    QgsProcessingOutputLayerDefinition,
    QgsProject,
    QgsRenderContext,
    QgsVectorLayer,
    QgsVectorLayerTemporalContext,
)
from qgis.PyQt.QtCore import QDate, QDateTime, Qt, QTime

from diphorm.diphorm_qgis import styles

#: class colours of scripts/make-styles, small → large
RAMP = ("#fff5b8", "#fdd36a", "#fca248", "#f26a2e", "#d7301f", "#a50f15", "#5c0010")


def memory_layer(uri: str, rows: list[dict], geoms: list) -> QgsVectorLayer:
    layer = QgsVectorLayer(uri, "test", "memory")
    assert layer.isValid()
    feats = []
    for row, geom in zip(rows, geoms):
        f = QgsFeature(layer.fields())
        for k, v in row.items():
            f[k] = v
        f.setGeometry(geom)
        feats.append(f)
    assert layer.dataProvider().addFeatures(feats)[0]
    return layer


def drawn(layer) -> dict:
    """feature id → colour of the symbol it is drawn with (absent: not drawn)."""
    renderer = layer.renderer().clone()
    ctx = QgsRenderContext()
    renderer.startRender(ctx, layer.fields())
    out = {}
    for f in layer.getFeatures():
        ctx.expressionContext().setFeature(f)
        if renderer.willRenderFeature(f, ctx):
            out[f["name"]] = renderer.symbolsForFeature(f, ctx)[0].color().name()
    renderer.stopRender(ctx)
    return out


STATUS_ROWS = [  # name, status, mag_mm (u, v px for the pixel layer)
    ("small", "ok", 3.0), ("mid", "ok", 30.0), ("large", "ok", 300.0), ("huge", "ok", 5000.0),
    ("theta", "theta", 40.0), ("lowncc", "low_ncc", 40.0), ("masked", "masked", None),
    ("snow", "transient", 40.0),
]


def test_nodes3d_style_graduates_ok_nodes_and_hides_the_rest(qgis_app):
    rows = [{"name": n, "status": s, "mag_mm": m} for n, s, m in STATUS_ROWS]
    geoms = [QgsGeometry(QgsPoint(100.0 + i, 200.0, 50.0)) for i in range(len(rows))]
    layer = memory_layer("PointZ?crs=EPSG:32633&field=name:string&field=status:string"
                         "&field=mag_mm:double", rows, geoms)
    styles.apply_style(layer, "nodes3d")
    assert layer.renderer().type() == "RuleRenderer"
    # 3 mm in 0–5, 30 mm in 20–50, 300 mm in 200–500, 5 m in > 500; rejected/masked hidden
    assert drawn(layer) == {"small": RAMP[0], "mid": RAMP[2], "large": RAMP[5],
                            "huge": RAMP[6]}
    # ticking the hidden rules in the legend shows them (they exist, switched off)
    root = layer.renderer().rootRule()
    hidden = [r for r in root.children() if not r.active()]
    assert len(hidden) == 3
    for r in hidden:
        r.setActive(True)
    assert set(drawn(layer)) == {n for n, _, _ in STATUS_ROWS}
    del layer


def test_pixel_nodes_style_graduates_the_modulus_in_px(qgis_app):
    # |(u, v)| = 0.3, 1.5 and 12 px → classes 0–0.5, 1–2, 10–20
    rows = [{"name": "a", "status": "ok", "u": 0.3, "v": 0.0},
            {"name": "b", "status": "ok", "u": 0.9, "v": -1.2},
            {"name": "c", "status": "ok", "u": 0.0, "v": 12.0},
            {"name": "d", "status": "percentile", "u": 30.0, "v": 0.0}]
    geoms = [QgsGeometry.fromPointXY(QgsPointXY(10.5 + i, -10.5)) for i in range(4)]
    layer = memory_layer("Point?field=name:string&field=status:string&field=u:double"
                         "&field=v:double", rows, geoms)
    styles.apply_style(layer, "nodes_px")
    assert drawn(layer) == {"a": RAMP[0], "b": RAMP[2], "c": RAMP[5]}
    del layer


def test_arrow_style_draws_arrows_coloured_by_magnitude(qgis_app):
    rows = [{"name": "slow", "mag_mm": 10.0}, {"name": "fast", "mag_mm": 150.0}]
    geoms = [QgsGeometry.fromWkt("LineString (0 0, 1 1)"),
             QgsGeometry.fromWkt("LineString (5 5, 8 9)")]
    layer = memory_layer("LineString?crs=EPSG:32633&field=name:string&field=mag_mm:double",
                         rows, geoms)
    styles.apply_style(layer, "arrows")
    renderer = layer.renderer()
    assert renderer.type() == "graduatedSymbol" and renderer.classAttribute() == "mag_mm"
    for sym in renderer.symbols(QgsRenderContext()):
        assert sym.symbolLayer(0).layerType() == "ArrowLine"
    ctx = QgsRenderContext()
    renderer.startRender(ctx, layer.fields())
    colours = {f["name"]: renderer.symbolForFeature(f, ctx).symbolLayer(0).subSymbol().color()
               .name() for f in layer.getFeatures()}
    renderer.stopRender(ctx)
    assert colours == {"slow": RAMP[1], "fast": RAMP[4]}  # 5–20 mm, 100–200 mm
    del layer


def test_unknown_style_is_named(qgis_app):
    with pytest.raises(ValueError, match="no DIPHORM style 'rainbow'.*nodes3d"):
        styles.style_path("rainbow")


def test_temporal_properties_show_one_day_of_the_series(qgis_app):
    days = [QDateTime(QDate(2024, 3, d), QTime(12, 0), Qt.TimeSpec.UTC) for d in (1, 2, 3)]
    rows = [{"name": f"day{i + 1}", "date": d, "mag_mm": 10.0 * i} for i, d in enumerate(days)]
    geoms = [QgsGeometry.fromPointXY(QgsPointXY(0, 0))] * 3
    layer = memory_layer("Point?crs=EPSG:32633&field=name:string&field=date:datetime"
                         "&field=mag_mm:double", rows, geoms)
    with pytest.raises(ValueError, match="no field 'when'.*date"):
        styles.set_temporal_instant(layer, "when")
    styles.set_temporal_instant(layer, "date")
    props = layer.temporalProperties()
    assert props.isActive() and props.startField() == "date"
    context = QgsVectorLayerTemporalContext()
    context.setLayer(layer)
    # the controller's frame for 2 March 00:00–23:59 shows the node of 2 March only
    frame = QgsDateTimeRange(QDateTime(QDate(2024, 3, 2), QTime(0, 0), Qt.TimeSpec.UTC),
                             QDateTime(QDate(2024, 3, 2), QTime(23, 59), Qt.TimeSpec.UTC))
    expr = props.createFilterString(context, frame)
    names = [f["name"] for f in layer.getFeatures(expr)]
    assert names == ["day2"], expr
    del layer


def test_style_output_styles_the_loaded_algorithm_output(run_alg, tmp_path, layer_tree_view):
    """diphorm:imagedisplacement's node layer is loaded with the nodes_px style."""
    from processing.gui.Postprocessing import handleAlgorithmResults
    from qgis.core import QgsApplication
    from test_image_displacement_alg import speckle_pair

    ref, dfm = speckle_pair(tmp_path)
    project = QgsProject.instance()
    context = QgsProcessingContext()
    context.setProject(project)
    nodes = str(tmp_path / "nodes.gpkg")
    import processing

    feedback = QgsProcessingFeedback()
    processing.run("diphorm:imagedisplacement", {
        "REFERENCE": str(ref), "DEFORMED": str(dfm), "PATCH": 31, "SPACING": 30, "SEARCH": 6,
        "OUTPUT_NODES": QgsProcessingOutputLayerDefinition(nodes, project),
        "OUTPUT_MAGNITUDE": str(tmp_path / "m.tif")}, context=context, feedback=feedback)
    assert context.willLoadLayerOnCompletion(nodes)
    assert context.layerToLoadOnCompletionDetails(nodes).postProcessor() is not None
    alg = QgsApplication.processingRegistry().algorithmById("diphorm:imagedisplacement")
    assert handleAlgorithmResults(alg, context, feedback)
    loaded = [lyr for lyr in project.mapLayers().values() if lyr.source().startswith(nodes)]
    try:
        assert len(loaded) == 1 and loaded[0].renderer().type() == "RuleRenderer"
        rules = loaded[0].renderer().rootRule().children()
        assert rules[0].label() == "Displacement (px)" and rules[0].active()
        assert all(not r.active() for r in rules[1:])
    finally:
        project.removeAllMapLayers()
    # not loaded (qgis_process, batch): nothing to style, no error
    assert styles.style_output(QgsProcessingContext(), nodes, "nodes_px") is False
