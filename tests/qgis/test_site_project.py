"""The project of a site's record (the DIPHORM menu's sample project), built after a run."""

from __future__ import annotations

import shutil
import zipfile

import pytest
from qgis.core import QgsMapRendererParallelJob, QgsMapSettings, QgsProject
from qgis.PyQt.QtCore import QSize

from diphorm.core.cli import main


@pytest.fixture(scope="module")
def run_site_dir(small_site, tmp_path_factory):
    site = tmp_path_factory.mktemp("project") / "site"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns(
        "diphorm.gpkg*", "cache", "logs", "images", "products"))
    toml = site / "site.toml"
    toml.write_text(toml.read_text().replace("min_rating = 3", "min_rating = 1"))
    assert main(["run", str(site), "--quiet", "--workers", "1", "--pairing", "consecutive"]) == 0
    return site


def _render(project):
    ms = QgsMapSettings()
    ms.setLayers([t.layer() for t in project.layerTreeRoot().findLayers() if t.isVisible()])
    ms.setDestinationCrs(project.crs())
    raster = [lyr for lyr in project.mapLayers().values()
              if lyr.name().startswith("displacement")][0]
    ms.setExtent(raster.extent())
    ms.setOutputSize(QSize(300, 200))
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
    errors, image = _render(project)
    assert errors == []
    # something was drawn: not every pixel is the background
    assert len({image.pixel(x, y) for x in range(0, 300, 10) for y in range(0, 200, 10)}) > 5
    del names, series
    project.clear()


def test_a_site_without_a_run_is_named(qgis_app, small_site, tmp_path):
    from diphorm.diphorm_qgis.project import build_site_project

    site = tmp_path / "bare"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns("diphorm.gpkg*",
                                                                    "products"))
    with pytest.raises(FileNotFoundError, match="diphorm run"):
        build_site_project(site, tmp_path / "x.qgz")
