"""Calibration from GCPs against a known synthetic camera (issue 4, "What it must show")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from camera_truth import CRS, F_PX, TRUE_DIST, TRUE_K, H, W, make_gcps, true_camera

from diphorm.core.camera import (
    calibrate_from_gcps,
    intrinsics_from_focal,
    parse_refine,
    view_angles_deg,
)
from diphorm.core.errors import CalibrationError, InputError
from diphorm.core.io.gcps import GcpSet


def angle_errors(cam, truth):
    a = np.array(view_angles_deg(cam.R)) - np.array(view_angles_deg(truth.R))
    a[0] = (a[0] + 180) % 360 - 180
    return np.abs(a)


def start_K(rel_f=1.02, centred=True):
    K = TRUE_K.copy()
    K[0, 0] *= rel_f
    K[1, 1] *= rel_f
    if centred:
        K[0, 2], K[1, 2] = (W - 1) / 2, (H - 1) / 2
    return K


def test_pose_with_known_intrinsics(truth):
    gcps = make_gcps(truth, 60, 1.0, seed=11)
    res = calibrate_from_gcps(gcps, W, H, K=TRUE_K, dist=TRUE_DIST, crs=CRS, label="cam1")
    cam = res.camera
    # Issue targets: centre within 0.5 m at 350 m, view angles within 0.02°.
    assert np.linalg.norm(cam.centre - truth.centre) < 0.5
    assert np.all(angle_errors(cam, truth) < 0.02)
    # RMSE of the 2-D residual norm for σ = 1 px per axis is √2·√(1 − 6/120) ≈ 1.38 px;
    # ±15 % covers the sampling spread of 60 points.
    assert 1.38 * 0.85 < res.rmse_px < 1.38 * 1.15
    assert res.outliers == [] and cam.crs == CRS and cam.label == "cam1"
    # the reported 1σ uncertainties explain the actual errors (within 4σ)
    s = res.sigma
    for k, axis in enumerate("xyz"):
        assert abs(cam.centre[k] - truth.centre[k]) < 4 * s[f"centre_{axis}_m"]
    for err, name in zip(angle_errors(cam, truth), ("azimuth_deg", "elevation_deg", "roll_deg")):
        assert 0 < s[name] < 0.02 and err < 4 * s[name]
    assert cam.metadata["calibration"]["n_inliers"] == 60


def test_noise_free_gcps_give_the_exact_camera(truth):
    gcps = make_gcps(truth, 12, 0.0, seed=3)
    res = calibrate_from_gcps(gcps, W, H, K=TRUE_K, dist=TRUE_DIST, crs=CRS)
    # without noise only the solver tolerance remains: 1 mm and 1e-6° (floats at UTM scale)
    assert np.linalg.norm(res.camera.centre - truth.centre) < 1e-3
    assert np.all(angle_errors(res.camera, truth) < 1e-6)
    assert res.rmse_px < 1e-4


@pytest.mark.parametrize("refine", ["f,k1,k2", "f,cx,cy,k1,k2,p1,p2"])
def test_refine_intrinsics(truth, refine):
    gcps = make_gcps(truth, 60, 1.0, seed=5)
    res = calibrate_from_gcps(gcps, W, H, K=start_K(1.02, centred="cx" in refine),
                              dist=np.zeros(4), refine=refine, crs=CRS)
    cam = res.camera
    assert res.refined == parse_refine(refine)
    # Issue targets: focal length within 0.5 %, k1 within 10 % (the start was 2 % off, k = 0).
    assert abs(cam.K[0, 0] / F_PX - 1) < 0.005
    assert abs(cam.dist[0] / TRUE_DIST[0] - 1) < 0.10
    assert np.linalg.norm(cam.centre - truth.centre) < 0.5
    # reported σ of f and k1 agree with the errors (4σ) and are small
    assert abs(cam.K[0, 0] - F_PX) < 4 * res.sigma["f_px"]
    assert abs(cam.dist[0] - TRUE_DIST[0]) < 4 * res.sigma["k1"]
    assert 1.3 * 0.85 < res.rmse_px < 1.45 * 1.15


def test_no_start_intrinsics_estimates_the_focal_length(truth):
    gcps = make_gcps(truth, 60, 1.0, seed=8)
    res = calibrate_from_gcps(gcps, W, H, refine="k1,k2", crs=CRS)
    assert "f" in res.refined and any("DLT" in w for w in res.warnings)
    assert abs(res.camera.K[0, 0] / F_PX - 1) < 0.005
    assert np.linalg.norm(res.camera.centre - truth.centre) < 0.5


def test_outliers_are_rejected_and_named(truth):
    gcps = make_gcps(truth, 40, 1.0, seed=21)
    gcps.uv[[3, 17, 30]] += [[25.0, -10.0], [0.0, 40.0], [-30.0, -30.0]]  # picking blunders
    res = calibrate_from_gcps(gcps, W, H, K=TRUE_K, dist=TRUE_DIST, crs=CRS)
    assert sorted(res.outliers) == ["G03", "G17", "G30"]
    assert any("G17" in w for w in res.warnings)
    assert np.linalg.norm(res.camera.centre - truth.centre) < 0.5
    assert np.all(angle_errors(res.camera, truth) < 0.03)
    flagged = {r.id: r for r in res.residuals}
    assert not flagged["G17"].inlier and flagged["G17"].err_px > 30
    assert res.rmse_px < 1.8  # RMSE of the inliers only


def test_several_photos_share_intrinsics():
    cams = [true_camera(0.0), true_camera(3.0)]  # the camera was re-aimed between photos
    sets = [make_gcps(c, 30, 1.0, seed=40 + i) for i, c in enumerate(cams)]
    res = calibrate_from_gcps(sets, W, H, K=start_K(0.98, centred=False), dist=TRUE_DIST,
                              refine="f,k1", crs=CRS)
    assert len(res.cameras) == 2
    assert abs(res.camera.K[0, 0] / F_PX - 1) < 0.005
    for got, want in zip(res.cameras, cams):
        assert np.linalg.norm(got.centre - want.centre) < 0.5
        assert np.all(angle_errors(got, want) < 0.03)
    assert "azimuth_deg_1" in res.sigma
    assert np.array_equal(res.cameras[0].K, res.cameras[1].K)


def test_intrinsics_from_focal_length():
    K = intrinsics_from_focal(W, H, 24.0, 22.3)
    assert K[0, 0] == pytest.approx(F_PX) and K[0, 2] == (W - 1) / 2
    with pytest.raises(InputError, match="focal length"):
        intrinsics_from_focal(W, H, 0.0, 22.3)


# ---------------------------------------------------------------- bad input


def test_too_few_gcps(truth):
    g = make_gcps(truth, 3, 1.0, seed=1)
    with pytest.raises(CalibrationError, match="at least 4"):
        calibrate_from_gcps(g, W, H, K=TRUE_K, dist=TRUE_DIST)
    g5 = make_gcps(truth, 5, 1.0, seed=1)
    with pytest.raises(CalibrationError, match="at least 6 GCPs, got 5"):
        calibrate_from_gcps(g5, W, H, K=TRUE_K, dist=TRUE_DIST, refine="f")
    with pytest.raises(CalibrationError, match="at least 6 GCPs"):
        calibrate_from_gcps(g5, W, H)  # no intrinsics: the DLT needs 6
    g6 = make_gcps(truth, 6, 1.0, seed=1)
    with pytest.raises(CalibrationError, match="at least 7 GCPs"):
        calibrate_from_gcps(g6, W, H, K=TRUE_K, dist=TRUE_DIST, refine="f,cx,cy,k1,k2,p1,p2")
    # 4 GCPs without refinement are enough (and exact without noise)
    g4 = make_gcps(truth, 4, 0.0, seed=2)
    res = calibrate_from_gcps(g4, W, H, K=TRUE_K, dist=TRUE_DIST)
    assert np.linalg.norm(res.camera.centre - truth.centre) < 0.01


def test_gcp_outside_the_image_is_named(truth):
    g = make_gcps(truth, 10, 1.0, seed=4)
    g.uv[6] = [W + 20.0, 100.0]
    with pytest.raises(CalibrationError, match=r"GCP 'G06' \(synthetic.csv line 7\).*outside"
                       "|outside.*GCP 'G06'"):
        calibrate_from_gcps(g, W, H, K=TRUE_K, dist=TRUE_DIST)


def test_collinear_and_coplanar_gcps(truth):
    t = np.linspace(0, 1, 8)[:, None]
    X = truth.centre + np.array([0, 350.0, 0]) + t * [100.0, 0, 30.0]
    uv, _ = truth.project(X)
    with pytest.raises(CalibrationError, match="collinear"):
        calibrate_from_gcps(GcpSet([str(i) for i in range(8)], X, uv), W, H, K=TRUE_K,
                            dist=TRUE_DIST)
    rng = np.random.default_rng(0)
    px = np.column_stack([rng.uniform(100, W - 100, 12), rng.uniform(100, H - 100, 12)])
    # points on one plane (a wall facing the camera at 350 m)
    rays = truth.rays(px)
    n = truth.view_direction
    X = truth.centre + rays * (350.0 / (rays @ n))[:, None]
    uv, _ = truth.project(X)
    g = GcpSet([f"P{i}" for i in range(12)], X, uv)
    # a plane seen head-on: the focal length is undetermined (see test_cam_sloping_gcps.py)
    with pytest.raises(CalibrationError, match="not determined.*head-on"):
        calibrate_from_gcps(g, W, H, K=TRUE_K, dist=TRUE_DIST, refine="f")
    with pytest.raises(CalibrationError, match="coplanar.*non-planar"):  # no start intrinsics
        calibrate_from_gcps(g, W, H, refine="f")
    res = calibrate_from_gcps(g, W, H, K=TRUE_K, dist=TRUE_DIST)  # pose only: a warning
    assert any("coplanar" in w for w in res.warnings)


def test_inconsistent_gcps_raise(truth):
    g = make_gcps(truth, 12, 1.0, seed=9)
    rng = np.random.default_rng(1)
    g.uv[:6] = rng.uniform([0, 0], [W, H], (6, 2))  # half the picks belong to another photo
    with pytest.raises(CalibrationError, match="inconsistent"):
        calibrate_from_gcps(g, W, H, K=TRUE_K, dist=TRUE_DIST)


def test_bad_refine_names():
    with pytest.raises(InputError, match="cannot refine fx"):
        parse_refine("f,fx")
    assert parse_refine("k1, f") == ("f", "k1")


def test_uncertainty_grows_with_noise(truth):
    s1 = calibrate_from_gcps(make_gcps(truth, 30, 0.5, 2), W, H, K=TRUE_K, dist=TRUE_DIST).sigma
    s2 = calibrate_from_gcps(make_gcps(truth, 30, 2.0, 2), W, H, K=TRUE_K, dist=TRUE_DIST).sigma
    # σ scales with the a-posteriori noise: ×4 noise → ×(3…5) σ
    assert 3 < s2["centre_x_m"] / s1["centre_x_m"] < 5
    assert math.isfinite(s1["roll_deg"])


def test_intrinsics_from_exif(tmp_path):
    import cv2

    piexif = pytest.importorskip("piexif")
    from diphorm.core.camera import intrinsics_from_exif

    img = tmp_path / "p.jpg"
    cv2.imwrite(str(img), np.zeros((86, 130), np.uint8))  # a 1/40-scale photo
    assert intrinsics_from_exif(img, 130, 86) is None  # no EXIF: no guess
    # Canon-style EXIF of the full-size photo: 24 mm, 5184 px on 22.3 mm → pixels per inch
    exif = {"Exif": {piexif.ExifIFD.FocalLength: (24, 1),
                     piexif.ExifIFD.FocalPlaneXResolution: (int(5184 * 25.4 * 1000 / 22.3),
                                                            1000),
                     piexif.ExifIFD.FocalPlaneResolutionUnit: 2}}
    piexif.insert(piexif.dump(exif), str(img))
    # without PixelXDimension the file is taken as the camera wrote it: f = 24 mm × px/mm
    K, how = intrinsics_from_exif(img, 130, 86)
    assert K[0, 0] == pytest.approx(F_PX, rel=1e-6) and "FocalLength 24" in how
    # a resized copy (PixelXDimension = 5184 in its EXIF): f scales to the 130 px width
    exif["Exif"][piexif.ExifIFD.PixelXDimension] = 5184
    piexif.insert(piexif.dump(exif), str(img))
    K, _ = intrinsics_from_exif(img, 130, 86)
    assert K[0, 0] == pytest.approx(F_PX * 130 / 5184, rel=1e-6)
    exif35 = {"Exif": {piexif.ExifIFD.FocalLengthIn35mmFilm: 38}}
    piexif.insert(piexif.dump(exif35), str(img))
    K, how = intrinsics_from_exif(img, 130, 86)
    assert K[0, 0] == pytest.approx(38 * 130 / 36.0) and "35mm" in how
