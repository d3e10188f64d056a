"""Calibration on a sloping GCP field: a tilted plane seen obliquely fixes the focal length
(as ``cv2.calibrateCamera`` finds on the same points); a plane seen head-on does not."""

import cv2
import numpy as np
import pytest
from camera_truth import CRS, E0, F_PX, N0, Z0, H, W, look_at, opencv_project

from diphorm.core.camera import Camera, calibrate_from_gcps
from diphorm.core.errors import CalibrationError
from diphorm.core.io.gcps import GcpSet

DIST = np.array([-0.05, 0.0, 0.0, 0.0, 0.0])  # k1 only: what --refine f,k1 can recover
PP = (2600.3, 1720.8)


def tilted_field(tilt_deg, seed, n=30, noise_px=0.5, roughness_m=0.3):
    """``n`` GCPs on a plane 300 m ahead whose normal is turned ``tilt_deg`` away from the line
    of sight (about a random axis of the image plane), ±``roughness_m`` off the plane."""
    rng = np.random.default_rng(seed)
    C = np.array([E0, N0 - 300.0, Z0])
    K = np.array([[F_PX, 0, PP[0]], [0, F_PX, PP[1]], [0, 0, 1.0]])
    cam = Camera.from_centre(K, DIST, look_at(C, [E0, N0, Z0 + 40.0]), C, W, H, crs=CRS)
    a = rng.uniform(0, 2 * np.pi)
    turn = cv2.Rodrigues(np.radians(tilt_deg) * np.array([np.cos(a), np.sin(a), 0.0]))[0]
    normal = cam.R.T @ (turn @ [0.0, 0.0, -1.0])
    px = np.column_stack([rng.uniform(100, W - 100, n), rng.uniform(100, H - 100, n)])
    rays = cam.rays(px)
    depth = (300.0 * cam.view_direction @ normal) / (rays @ normal)
    X = C + rays * depth[:, None] + normal * rng.uniform(-roughness_m, roughness_m, n)[:, None]
    uv = opencv_project(cam, X) + rng.normal(0, noise_px, (n, 2))
    return cam, GcpSet([f"G{i:02d}" for i in range(n)], X, uv, source="slope.csv")


def thickness(X):
    s = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
    return s[2] / s[0]


def opencv_calibration(gcps, K0):
    """``cv2.calibrateCamera`` on the same single view: f and k1 free, principal point fixed."""
    origin = gcps.xyz.mean(axis=0)
    obj = [(gcps.xyz - origin).astype(np.float32)]
    img = [gcps.uv.astype(np.float32).reshape(-1, 1, 2)]
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_PRINCIPAL_POINT
             | cv2.CALIB_FIX_ASPECT_RATIO | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K2
             | cv2.CALIB_FIX_K3)
    _, K, dist, rvecs, tvecs = cv2.calibrateCamera(obj, img, (W, H), K0.copy(), np.zeros(5),
                                                   flags=flags)
    R = cv2.Rodrigues(rvecs[0])[0]
    return K[0, 0], -R.T @ tvecs[0].ravel() + origin


@pytest.mark.parametrize("tilt_deg, seed", [(20, 1), (30, 2), (40, 3), (25, 4)])
def test_tilted_plane_fixes_the_focal_length(tilt_deg, seed):
    cam, g, = tilted_field(tilt_deg, seed)[:2]
    assert thickness(g.xyz) <= 0.01  # "nearly coplanar" by the old rule (< 0.02)
    K0 = cam.K.copy()
    K0[0, 0] *= 1.04  # the lens's nominal focal length, 4 % off
    K0[1, 1] *= 1.04
    res = calibrate_from_gcps(g, W, H, K=K0, dist=np.zeros(5), refine="f,k1", crs=CRS)
    f = res.camera.K[0, 0]
    # the tolerances: f within 0.5 %, the centre within 1 m (the fit's σ_f is
    # 0.04–0.15 % here, so 0.5 % is > 3σ)
    assert abs(f / F_PX - 1) < 0.005
    assert np.linalg.norm(res.camera.centre - cam.centre) < 1.0
    assert res.camera.dist[0] == pytest.approx(DIST[0], abs=0.005)
    # OpenCV's calibrateCamera on the same points agrees with the truth to the same tolerance
    f_cv, c_cv = opencv_calibration(g, K0)
    assert abs(f_cv / F_PX - 1) < 0.005 and np.linalg.norm(c_cv - cam.centre) < 1.0
    # and with us: both are least squares on the same residuals
    assert abs(f - f_cv) < 0.001 * F_PX


def test_plane_seen_head_on_is_refused_with_the_reason():
    cam, g = tilted_field(0.0, seed=5)[:2]
    K0 = cam.K.copy()
    with pytest.raises(CalibrationError, match=r"head-on.*closer and widening") as info:
        calibrate_from_gcps(g, W, H, K=K0, dist=np.zeros(5), refine="f,k1", crs=CRS)
    # with the numbers: σ_f in % of f and its correlation with the camera distance
    assert "% of f" in str(info.value) and "correlation" in str(info.value)
    # the pose alone (known intrinsics) is fine on the same points
    res = calibrate_from_gcps(g, W, H, K=K0, dist=DIST, crs=CRS)
    assert np.linalg.norm(res.camera.centre - cam.centre) < 1.0


def test_slightly_tilted_plane_warns_with_the_numbers():
    # 8°: f is found (σ_f ≈ 0.6 %) but loosely: a warning with σ_f and the correlation
    cam, g = tilted_field(8.0, seed=6)[:2]
    res = calibrate_from_gcps(g, W, H, K=cam.K, dist=np.zeros(5), refine="f,k1", crs=CRS)
    w = [x for x in res.warnings if "loosely determined" in x]
    assert w and "σ_f" in w[0] and "correlation" in w[0]
