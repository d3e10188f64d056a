"""The project of a site's record (the DIPHORM menu's sample project), built after a run."""

from __future__ import annotations

import contextlib
import shutil
import zipfile

import pytest
from osgeo import gdal
from qgis.core import QgsApplication, QgsMapRendererParallelJob, QgsMapSettings, QgsProject
from qgis.PyQt.QtCore import QCoreApplication, QSize


@pytest.fixture(scope="module")
def run_site_dir(ran_small_site):
    return ran_small_site


def _render(project, every_layer=False, size=(300, 200)):
    ms = QgsMapSettings()
    ms.setLayers([t.layer() for t in project.layerTreeRoot().findLayers()
                  if every_layer or t.isVisible()])
    ms.setDestinationCrs(project.crs())
    raster = [lyr for lyr in project.mapLayers().values()
              if lyr.name().startswith("displacement")][0]
    ms.setExtent(raster.extent())
    ms.setOutputSize(QSize(*size))
    job = QgsMapRendererParallelJob(ms)
    job.start()
    job.waitForFinished()
    return [e.message for e in job.errors()], job.renderedImage()


def test_the_project_opens_with_every_layer_and_relative_paths(qgis_app, run_site_dir,
                                                                 tmp_path):
    from diphorm.diphorm_qgis.project import build_site_project

    out = build_site_project(run_site_dir, run_site_dir.parent / "diphorm_sample.qgz")
    with zipfile.ZipFile(out) as z:
        qgs = z.read([n for n in z.namelist() if n.endswith(".qgs")][0]).decode()
    assert str(run_site_dir) not in qgs and "./site/" in qgs          # relative paths
    project = QgsProject()
    assert project.read(str(out))
    names = {lyr.name(): lyr for lyr in project.mapLayers().values()}
    want = {"DEM e0 (hillshade)", "arrows", "displacement", "node grid (store)",
            "node series (temporal)", "ROIs", "RTS targets"}
    assert {w for w in want if any(n.startswith(w) for n in names)} == want
    assert all(lyr.isValid() and lyr.crs().authid() == "EPSG:32633" for lyr in names.values())
    series = names["node series (temporal)"]
    assert series.temporalProperties().isActive()
    # the store's live layer (the daily run writes no node series file)
    assert series.source().endswith("diphorm.gpkg|layername=node_series")
    assert not list(run_site_dir.glob("products/*/*/node_series_*.gpkg"))
    errors, image = _render(project)
    assert errors == []
    # something was drawn: not every pixel is the background
    assert len({image.pixel(x, y) for x in range(0, 300, 10) for y in range(0, 200, 10)}) > 5
    del names, series
    project.clear()


def test_a_store_older_than_the_view_takes_the_product_file(qgis_app, run_site_dir, tmp_path):
    """A GeoPackage store at schema 4 (here: the view taken out again) and its products with the
    node series file (an older run's): the project's series layer is that file."""
    import sqlite3

    from diphorm.core.cli import main
    from diphorm.diphorm_qgis.project import build_site_project

    site = tmp_path / "site"
    shutil.copytree(run_site_dir, site)
    period = sorted((site / "products" / "cam1").iterdir())[-1]
    assert main(["export", str(site), "--what", "series", "--quiet"]) == 0
    con = sqlite3.connect(site / "diphorm.gpkg")
    for sql in ("DELETE FROM gpkg_geometry_columns WHERE table_name = 'node_series'",
                "DELETE FROM gpkg_contents WHERE table_name = 'node_series'",
                "DROP VIEW node_series", "DELETE FROM diphorm_migrations WHERE version = 5"):
        con.execute(sql)
    con.commit()
    con.close()
    out = build_site_project(site, tmp_path / "old.qgz")
    project = QgsProject()
    assert project.read(str(out))
    series = [lyr for lyr in project.mapLayers().values()
              if lyr.name() == "node series (temporal)"][0]
    assert series.isValid() and series.temporalProperties().isActive()
    assert series.source().startswith(str(period / f"node_series_{period.name}.gpkg"))
    del series
    project.clear()


def test_a_site_without_a_run_is_named(qgis_app, small_site, tmp_path):
    from diphorm.diphorm_qgis.project import build_site_project

    site = tmp_path / "bare"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns("diphorm.gpkg*",
                                                                    "products"))
    with pytest.raises(FileNotFoundError, match="diphorm run"):
        build_site_project(site, tmp_path / "x.qgz")


@contextlib.contextmanager
def _warnings_seen():
    """Every message of level Warning or Critical logged to QgsMessageLog (QGIS's GDAL and OGR
    providers log their GDAL errors there) and every GDAL warning or failure raised in this
    thread, as ``"tag: message"`` strings, while the block runs."""
    from diphorm.diphorm_qgis.compat import MESSAGE_CRITICAL, MESSAGE_WARNING

    seen = []

    def on_log(message, tag, level):
        if level in (MESSAGE_WARNING, MESSAGE_CRITICAL):
            seen.append(f"{tag or 'QGIS'}: {message}")

    def on_gdal(err_class, err_no, message):
        if err_class in (gdal.CE_Warning, gdal.CE_Failure, gdal.CE_Fatal):
            seen.append(f"GDAL error {err_no}: {message}")

    log = QgsApplication.messageLog()
    log.messageReceived.connect(on_log)
    gdal.PushErrorHandler(on_gdal)
    try:
        yield seen
    finally:
        gdal.PopErrorHandler()
        QCoreApplication.processEvents()    # messages of the render threads arrive queued
        log.messageReceived.disconnect(on_log)


def open_and_render(qgz, png=None):
    """Read ``qgz`` into a fresh project and render every layer (ticked or not) headless.

    Returns the problems: each layer that is invalid, each render error, and each warning seen
    (:func:`_warnings_seen`) while reading and rendering. ``png``: where to save the render.
    """
    project = QgsProject()
    with _warnings_seen() as seen:
        read = project.read(str(qgz))
        layers = [t.layer() for t in project.layerTreeRoot().findLayers()]
        invalid = [f"invalid layer: {lyr.name()} ({lyr.source()})" for lyr in layers
                   if lyr is None or not lyr.isValid()]
        errors, image = _render(project, every_layer=True, size=(600, 400)) if not invalid \
            else ([], None)
    if png is not None and image is not None:
        image.save(str(png))
    problems = ([] if read else [f"project not read: {project.error()}"]) + invalid + \
        [f"render: {e}" for e in errors] + seen
    del layers
    project.clear()
    return problems


def test_the_project_opens_and_renders_without_a_warning(qgis_app, run_site_dir, tmp_path):
    # "opens with no error and no warning" (issue 12) in every QGIS version this suite runs on
    # (3.22 here; 3.40 and 3.44 through scripts/test-chroot)
    from diphorm.diphorm_qgis.project import build_site_project

    with _warnings_seen() as built:
        out = build_site_project(run_site_dir, run_site_dir.parent / "quiet.qgz")
    assert built == []
    assert open_and_render(out, tmp_path / "every_layer.png") == []
    assert (tmp_path / "every_layer.png").stat().st_size > 1000


def test_a_missing_layer_file_and_a_gdal_warning_are_reported(qgis_app, run_site_dir, tmp_path):
    from diphorm.diphorm_qgis.project import build_site_project

    site = tmp_path / "site"
    shutil.copytree(run_site_dir, site)
    out = build_site_project(site, tmp_path / "broken.qgz")
    arrows = next((site / "products").rglob("arrows_*.gpkg"))
    arrows.unlink()
    problems = open_and_render(out)
    assert [p for p in problems if p.startswith("invalid layer: arrows")], problems
    from qgis.core import QgsMessageLog

    from diphorm.diphorm_qgis.compat import MESSAGE_INFO, MESSAGE_WARNING

    with _warnings_seen() as seen:
        gdal.Error(gdal.CE_Warning, 1, "a warning raised on purpose")
        QgsMessageLog.logMessage("logged on purpose", "OGR", MESSAGE_WARNING)
        QgsMessageLog.logMessage("only information", "OGR", MESSAGE_INFO)
    assert seen == ["GDAL error 1: a warning raised on purpose", "OGR: logged on purpose"]
