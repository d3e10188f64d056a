"""diphorm:stabiliseimages through processing.run: the whole result on a turning camera."""

from __future__ import annotations

import csv

import cv2
import numpy as np
import pytest
from qgis.core import QgsProcessingException

W, H = 320, 240
F_PX = 24.0 / 22.3 * W
K = np.array([[F_PX, 0, 160.2], [0, F_PX, 119.7], [0, 0, 1.0]])
ANGLES = [(0.02, 0.10, -0.05), (-0.03, 0.25, 0.08), (0.05, -0.15, 0.1)]  # (rx, ry, rz) °


def scene(tmp_path):
    """A smooth speckle, three later photos of the camera turned by ANGLES (cubic
    resampling), the camera file and a stable mask (all but the right 40 px)."""
    from diphorm.core.camera import Camera

    rng = np.random.default_rng(11)
    img = cv2.GaussianBlur(rng.normal(size=(H, W)), (0, 0), 2.0)
    img = np.clip((img - img.min()) / np.ptp(img) * 235 + 10, 0, 255).astype(np.float32)
    cv2.imwrite(str(tmp_path / "ref.png"), np.rint(img).astype(np.uint8))
    later = tmp_path / "later"
    later.mkdir()
    for k, a in enumerate(ANGLES):
        Hm = K @ cv2.Rodrigues(np.radians(a))[0] @ np.linalg.inv(K)
        # later pixel p shows the reference at H⁻¹ p (warpPerspective maps src(M⁻¹ x))
        out = cv2.warpPerspective(img, Hm, (W, H), flags=cv2.INTER_CUBIC,
                                  borderMode=cv2.BORDER_REFLECT)
        cv2.imwrite(str(later / f"p{k}.png"), np.clip(np.rint(out), 0, 255).astype(np.uint8))
    Camera(K, np.zeros(5), np.eye(3), np.zeros(3), W, H, label="cam1").save(tmp_path / "c.json")
    stable = np.full((H, W), 255, np.uint8)
    stable[:, W - 40:] = 0
    cv2.imwrite(str(tmp_path / "stable.png"), stable)
    return tmp_path


def test_processing_run(run_alg, tmp_path):
    d = scene(tmp_path)
    res = run_alg("diphorm:stabiliseimages", {
        "REFERENCE": str(d / "ref.png"), "FOLDER": str(d / "later"),
        "STABLE_MASK": str(d / "stable.png"), "CAMERA": str(d / "c.json"), "PATCH": 25,
        "SPACING": 20, "SEARCH": 4, "OUTPUT_TABLE": str(d / "motion.csv"),
        "OUTPUT_PLOT": str(d / "motion.png"), "OUTPUT_STABILISED": str(d / "stab"),
    })
    assert res["PHOTOS"] == 3 and res["STABILISED"] == 3
    # cubic resampling of a smooth speckle (OpenCV's 1/32-px positions): ~0.01 px on anchors
    assert res["MEDIAN_RESIDUAL_PX"] < 0.05 and 1.0 < res["MAX_SHIFT_PX"] < 10.0
    assert res["WARNINGS"] == ""
    rows = list(csv.DictReader(open(res["OUTPUT_TABLE"])))
    assert [r["photo"] for r in rows] == ["p0.png", "p1.png", "p2.png"]
    for r, a in zip(rows, ANGLES):
        got = [float(r[k]) for k in ("rx_deg", "ry_deg", "rz_deg")]
        # 0.01° (0.06 px at f = 344 px): the test photos come from OpenCV resampling, which rounds
        # positions to 1/32 px; the accuracy itself is tested in tests/stabilise
        np.testing.assert_allclose(got, a, atol=0.01)
    assert (d / "motion.png").stat().st_size > 10_000
    assert sorted(p.name for p in (d / "stab").iterdir()) == [
        "p0_stabilised.png", "p1_stabilised.png", "p2_stabilised.png"]


def test_rotation_without_camera_and_empty_folder_raise(run_alg, tmp_path):
    d = scene(tmp_path)
    base = {"REFERENCE": str(d / "ref.png"), "FOLDER": str(d / "later"),
            "STABLE_MASK": str(d / "stable.png"), "OUTPUT_TABLE": str(d / "m.csv")}
    with pytest.raises(QgsProcessingException, match="camera file"):
        run_alg("diphorm:stabiliseimages", base)
    (d / "empty").mkdir()
    with pytest.raises(QgsProcessingException, match="no photos"):
        run_alg("diphorm:stabiliseimages", dict(base, FOLDER=str(d / "empty"), MODEL=3))


def test_image_displacement_with_camera_uses_the_rotation_model(run_alg, tmp_path):
    from qgis.core import QgsVectorLayer

    d = scene(tmp_path)
    res = run_alg("diphorm:imagedisplacement", {
        "REFERENCE": str(d / "ref.png"), "DEFORMED": str(d / "later" / "p1.png"), "PATCH": 25,
        "SPACING": 20, "SEARCH": 4, "STABLE_MASK": str(d / "stable.png"),
        "CAMERA": str(d / "c.json"), "OUTPUT_NODES": str(d / "n.gpkg"),
        "OUTPUT_MAGNITUDE": str(d / "m.tif")})
    layer = QgsVectorLayer(res["OUTPUT_NODES"], "nodes", "ogr")
    mags = [np.hypot(f["u"], f["v"]) for f in layer.getFeatures() if f["status"] == "ok"]
    del layer
    # a 0.25° pan (4.5 px) with a roll: after the rotation model nothing moves (0.03 px)
    assert len(mags) > 50 and np.median(mags) < 0.03
