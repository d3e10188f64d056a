"""diphorm:imagedisplacement through processing.run and qgis_process (the whole result)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from qgis.core import QgsProcessingException, QgsRasterLayer, QgsVectorLayer

SHIFT = (2.30, -1.40)  # exact (u, v) in px, applied by a Fourier shift


def speckle_pair(tmp_path, size=(240, 320)):
    """A smooth random speckle and its exact sub-pixel Fourier shift, as 8-bit PNGs."""
    rng = np.random.default_rng(7)
    h, w = size
    noise = rng.normal(size=(h, w))
    img = cv2.GaussianBlur(noise, (0, 0), 1.6)
    fy = np.fft.fftfreq(h)[:, None]
    fx = np.fft.fftfreq(w)[None, :]
    moved = np.fft.ifft2(np.fft.fft2(img) * np.exp(-2j * np.pi * (fx * SHIFT[0] + fy * SHIFT[1])))
    lo, hi = img.min(), img.max()
    to8 = lambda a: np.clip((a - lo) / (hi - lo) * 235 + 10, 0, 255).astype(np.uint8)  # noqa: E731
    cv2.imwrite(str(tmp_path / "ref.png"), to8(img))
    cv2.imwrite(str(tmp_path / "def.png"), to8(moved.real))
    return tmp_path / "ref.png", tmp_path / "def.png"


def check_outputs(nodes_path, mag_path):
    layer = QgsVectorLayer(str(nodes_path), "nodes", "ogr")
    assert layer.isValid()
    names = [f.name() for f in layer.fields()]
    for col in ("x", "y", "u", "v", "ncc", "sigma", "status"):
        assert col in names
    feats = list(layer.getFeatures())
    ok = [f for f in feats if f["status"] == "ok"]
    assert len(ok) > 0.5 * len(feats)
    u = np.array([f["u"] for f in ok])
    v = np.array([f["v"] for f in ok])
    # 0.02 px: the exact shift on an 8-bit smooth speckle is recovered far better than this
    assert abs(np.median(u) - SHIFT[0]) < 0.02 and abs(np.median(v) - SHIFT[1]) < 0.02
    f0 = ok[0]
    pt = f0.geometry().asPoint()  # image-space map coordinates: (x + 0.5, -(y + 0.5))
    assert pt.x() == pytest.approx(f0["x"] + 0.5) and pt.y() == pytest.approx(-(f0["y"] + 0.5))
    raster = QgsRasterLayer(str(mag_path), "mag")
    assert raster.isValid() and raster.bandCount() == 1
    # the magnitude cell under an ok node holds that node's |(u, v)|
    val, found = raster.dataProvider().sample(pt, 1)
    assert found and val == pytest.approx(np.hypot(f0["u"], f0["v"]), abs=1e-4)


def test_processing_run(run_alg, tmp_path):
    ref, dfm = speckle_pair(tmp_path)
    res = run_alg("diphorm:imagedisplacement", {
        "REFERENCE": str(ref), "DEFORMED": str(dfm), "PATCH": 31, "SPACING": 30, "SEARCH": 6,
        "OUTPUT_NODES": str(tmp_path / "nodes.gpkg"), "OUTPUT_MAGNITUDE": str(tmp_path / "m.tif"),
    })
    assert res["NODES"] > 0 and 0 < res["OK"] <= res["NODES"] and res["MEDIAN_NCC"] > 0.9
    check_outputs(res["OUTPUT_NODES"], res["OUTPUT_MAGNITUDE"])


def test_processing_run_with_stable_mask(run_alg, tmp_path):
    # the whole photo shifts (a camera shake): with the left half as stable anchors, the
    # remaining displacement of every node is ~0
    ref, dfm = speckle_pair(tmp_path)
    stable = np.zeros((240, 320), np.uint8)
    stable[:, :150] = 255
    cv2.imwrite(str(tmp_path / "stable.png"), stable)
    res = run_alg("diphorm:imagedisplacement", {
        "REFERENCE": str(ref), "DEFORMED": str(dfm), "PATCH": 31, "SPACING": 30, "SEARCH": 6,
        "STABLE_MASK": str(tmp_path / "stable.png"),
        "OUTPUT_NODES": str(tmp_path / "nodes.gpkg"), "OUTPUT_MAGNITUDE": str(tmp_path / "m.tif"),
    })
    layer = QgsVectorLayer(res["OUTPUT_NODES"], "nodes", "ogr")
    u = [f["u"] for f in layer.getFeatures() if f["status"] == "ok"]
    assert len(u) > 20 and abs(np.median(u)) < 0.02  # same tolerance as the plain run


def test_progress_and_cancel(run_alg, tmp_path):
    from qgis.core import QgsProcessingFeedback

    ref, dfm = speckle_pair(tmp_path)
    params = {"REFERENCE": str(ref), "DEFORMED": str(dfm), "PATCH": 31, "SPACING": 10,
              "SEARCH": 6, "OUTPUT_NODES": str(tmp_path / "c.gpkg"),
              "OUTPUT_MAGNITUDE": str(tmp_path / "c.tif")}
    seen = []
    feedback = QgsProcessingFeedback()
    feedback.progressChanged.connect(seen.append)
    run_alg("diphorm:imagedisplacement", params, feedback=feedback)
    assert seen and max(seen) == 100 and seen == sorted(seen)
    cancelled = QgsProcessingFeedback()
    cancelled.cancel()
    with pytest.raises(QgsProcessingException, match="[Cc]ancel"):
        run_alg("diphorm:imagedisplacement", dict(params, OUTPUT_NODES=str(tmp_path / "d.gpkg")),
                feedback=cancelled)
    assert not (tmp_path / "d.gpkg").exists()  # nothing written for a cancelled run


def test_processing_errors_raise(run_alg, tmp_path):
    ref, _ = speckle_pair(tmp_path)
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((50, 60), np.uint8))
    with pytest.raises(QgsProcessingException, match="size"):
        run_alg("diphorm:imagedisplacement", {
            "REFERENCE": str(ref), "DEFORMED": str(small),
            "OUTPUT_NODES": str(tmp_path / "n.gpkg"), "OUTPUT_MAGNITUDE": str(tmp_path / "m.tif"),
        })
    with pytest.raises(QgsProcessingException, match="GeoPackage"):
        run_alg("diphorm:imagedisplacement", {
            "REFERENCE": str(ref), "DEFORMED": str(ref),
            "OUTPUT_NODES": str(tmp_path / "n.shp"), "OUTPUT_MAGNITUDE": str(tmp_path / "m.tif"),
        })


def test_qgis_process_run(qp_env, qgis_process, tmp_path):
    ref, dfm = speckle_pair(tmp_path)
    out = qgis_process(qp_env, "run", "diphorm:imagedisplacement", "--json", "--",
                       f"REFERENCE={ref}", f"DEFORMED={dfm}", "PATCH=31", "SPACING=30",
                       "SEARCH=6", f"OUTPUT_NODES={tmp_path / 'qp.gpkg'}",
                       f"OUTPUT_MAGNITUDE={tmp_path / 'qp.tif'}")
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout[out.stdout.index("{"):])["results"]
    check_outputs(res["OUTPUT_NODES"], res["OUTPUT_MAGNITUDE"])
    bad = qgis_process(qp_env, "run", "diphorm:imagedisplacement", "--",
                       f"REFERENCE={ref}", f"DEFORMED={tmp_path / 'missing.png'}",
                       f"OUTPUT_NODES={tmp_path / 'x.gpkg'}",
                       f"OUTPUT_MAGNITUDE={tmp_path / 'x.tif'}")
    assert bad.returncode != 0  # batch runs and cron jobs must see the failure


def _statuses(path):
    return [f["status"] for f in QgsVectorLayer(str(path), "nodes", "ogr").getFeatures()]


def test_defaults_and_choices_follow_the_core(diphorm_provider):
    """The algorithm's defaults are DicParams' (the CLI's): median test on, p99 filter off."""
    from qgis.core import QgsApplication

    from diphorm.core.dic import REFINE_METHODS, SHAPES, SIMILARITIES, DicParams

    alg = QgsApplication.processingRegistry().algorithmById("diphorm:imagedisplacement")
    d = DicParams()
    want = {"PERCENTILE": d.percentile, "MEDIAN_THRESHOLD": d.median_threshold,
            "NCC_MIN": d.ncc_min, "PATCH": d.patch, "SPACING": d.spacing, "SEARCH": d.search}
    for name, value in want.items():
        assert alg.parameterDefinition(name).defaultValue() == pytest.approx(value), name
    for name, choices, default in (("REFINE", REFINE_METHODS, d.refine),
                                   ("SHAPE", SHAPES, d.shape),
                                   ("SIMILARITY", SIMILARITIES, d.similarity)):
        definition = alg.parameterDefinition(name)
        assert definition.options() == list(choices), name
        assert choices[definition.defaultValue()] == default, name
    help_text = alg.shortHelpString()
    for word in ("outlier", "affine", "gradient", "percentile"):
        assert word in help_text


def test_filters_shape_and_similarity_options(run_alg, tmp_path):
    ref, dfm = speckle_pair(tmp_path)
    base = {"REFERENCE": str(ref), "DEFORMED": str(dfm), "PATCH": 31, "SPACING": 20,
            "SEARCH": 6, "OUTPUT_MAGNITUDE": str(tmp_path / "m.tif")}
    # default: no node flagged by the paper's filter; with PERCENTILE 99 and the median test
    # off, the 1 % fastest ok nodes of this uniform shift are flagged (at least one)
    default = run_alg("diphorm:imagedisplacement",
                      dict(base, OUTPUT_NODES=str(tmp_path / "a.gpkg")))
    assert "percentile" not in _statuses(default["OUTPUT_NODES"])
    paper = run_alg("diphorm:imagedisplacement",
                    dict(base, PERCENTILE=99, MEDIAN_THRESHOLD=0,
                         OUTPUT_NODES=str(tmp_path / "b.gpkg")))
    st = _statuses(paper["OUTPUT_NODES"])
    assert "percentile" in st and "outlier" not in st
    for i, (shape, similarity) in enumerate(((1, 0), (0, 1))):  # affine; gradient
        res = run_alg("diphorm:imagedisplacement",
                      dict(base, SHAPE=shape, SIMILARITY=similarity,
                           OUTPUT_NODES=str(tmp_path / f"c{i}.gpkg")))
        check_outputs(res["OUTPUT_NODES"], res["OUTPUT_MAGNITUDE"])  # the shift within 0.02 px
    with pytest.raises(QgsProcessingException, match="affine"):  # needs IC-GN
        run_alg("diphorm:imagedisplacement",
                dict(base, SHAPE=1, REFINE=1, OUTPUT_NODES=str(tmp_path / "d.gpkg")))
