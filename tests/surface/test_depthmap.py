"""Depth maps against analytic truth: planes (real plane.laz sampling), a ridge in front of a
slope, UTM-size coordinates, validity codes, DEM surfaces, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.errors import SurfaceError
from diphorm.core.surface import (
    NO_DATA,
    OUTSIDE,
    VALID,
    DemSurface,
    LasSurface,
    PointSurface,
    build_depth_map,
)

from .scenes import (
    E0,
    H0,
    LAS_DIR,
    N0,
    RidgeScene,
    fit_plane,
    look_at,
    plane_points,
    plane_theta_gsd,
    ray_plane,
)

PLANE_CRS = "EPSG:2154"  # plane.laz has user-defined GeoTIFF keys that pyproj cannot read


@pytest.fixture(scope="module")
def plane_laz():
    path = LAS_DIR / "plane.laz"
    if not path.is_file():
        pytest.skip(f"shared test data not found: {path}")
    xyz = LasSurface(path, crs=PLANE_CRS).read()
    return xyz


def plane_camera(xyz, look_from_vertical_deg=40.0):
    """A camera 3 m from the centre of the scan, 40° off its normal, that sees all of it."""
    c, n = fit_plane(xyz)
    a = np.radians(look_from_vertical_deg)
    view = np.array([0.0, -np.sin(a), np.cos(a)])
    return look_at(c + 3.0 * view, c, 300.0, 320, 240, crs=PLANE_CRS), c, n


def test_plane_laz_theta_gsd_match_analytic(plane_laz):
    # plane.laz is a real scan of a near-horizontal surface that bulges by ±1–2 cm: to have an
    # analytic answer, its points are moved onto their least-squares plane, keeping the file's
    # real irregular sampling (1 cm grid, duplicates, holes, irregular outline).
    c, n = fit_plane(plane_laz)
    flat = plane_laz - np.outer((plane_laz - c) @ n, n)
    cam, c, n = plane_camera(plane_laz)
    dm = build_depth_map(cam, PointSurface(flat, crs=PLANE_CRS))
    ok = (dm.valid == VALID) & np.isfinite(dm.theta_deg)
    assert ok.sum() > 0.3 * ok.size  # the scan fills a good part of the image
    yy, xx = np.nonzero(ok)
    theta, gsd = plane_theta_gsd(cam, xx, yy, c, n)
    assert theta.min() < 25 and theta.max() > 50  # a real range of incidence angles
    # tolerances from the issue: θ within 0.5°, GSD within 1 %, at every valid pixel
    assert np.max(np.abs(dm.theta_deg[ok] - theta)) < 0.5
    assert np.max(np.abs(dm.gsd_m[ok] / gsd - 1)) < 0.01
    # and every XYZ on the plane, at the pixel's ray, within 1 mm (point spacing ≈ 1 cm)
    X = ray_plane(cam, xx, yy, c, n)
    assert np.percentile(np.linalg.norm(dm.xyz[ok] - X, axis=1), 99) < 1e-3
    # normals point towards the camera
    assert np.all(np.sum(dm.normal[ok] * n, axis=1) > 0.999)


def test_plane_laz_raw_theta_matches_independent_pca(plane_laz):
    # The raw surface is not exactly planar, so θ is checked against an independent estimate:
    # PCA normals of the raw points within 15 cm (cKDTree) around each pixel's XYZ. The two
    # supports differ in shape (pixel window vs sphere): median ≤ 0.5°, 95 % ≤ 1°.
    from scipy.spatial import cKDTree

    cam, _, _ = plane_camera(plane_laz)
    dm = build_depth_map(cam, PointSurface(plane_laz, crs=PLANE_CRS), normal_window_px=31)
    ok = (dm.valid == VALID) & np.isfinite(dm.theta_deg)
    P = dm.xyz[ok][::9]
    tree = cKDTree(plane_laz)
    los = cam.centre - P
    los /= np.linalg.norm(los, axis=1, keepdims=True)
    th = []
    for i, ids in enumerate(tree.query_ball_point(P, 0.15)):
        Q = plane_laz[ids] - plane_laz[ids].mean(axis=0)
        normal = np.linalg.svd(Q, full_matrices=False)[2][2]
        th.append(np.degrees(np.arccos(abs(normal @ los[i]))))
    d = np.abs(np.array(th) - dm.theta_deg[ok][::9])
    assert np.median(d) < 0.5
    assert np.percentile(d, 95) < 1.0


@pytest.mark.parametrize("slope_spacing, ridge_spacing", [(0.6, 0.4), (0.12, 0.4)])
def test_ridge_in_front_of_slope_leaks_no_background(slope_spacing, ridge_spacing):
    # A ridge 60–70 m away sampled every 0.4 m (≈ 2.5 px: gaps between its points) in front
    # of a slope 120–160 m away, sampled as densely (1.7 px) or far more densely (8 points per
    # pixel). Many slope points project into the ridge's gaps; none may show in the depth map.
    rng = np.random.default_rng(1)
    sc = RidgeScene(rng, slope_spacing=slope_spacing, ridge_spacing=ridge_spacing)
    cam = sc.camera
    dm = build_depth_map(cam, PointSurface(sc.points, crs=cam.crs))
    h, w = dm.shape
    yy, xx = np.mgrid[0:h, 0:w]
    z_true, ridge = sc.truth_depth(xx, yy)
    import cv2

    inner = cv2.erode(ridge.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    xy, _ = cam.project(sc.slope_points, distort=False)
    inside = np.all(np.isfinite(xy), axis=1) & (xy[:, 0] > 0) & (xy[:, 0] < w - 1) & (
        xy[:, 1] > 0) & (xy[:, 1] < h - 1)
    pix = np.rint(xy[inside]).astype(int)
    assert inner[pix[:, 1], pix[:, 0]].sum() > 1000  # the test is meaningful
    valid = dm.valid == VALID
    # the slope is ≥ 116 m away, the ridge (both faces) ≤ 71 m: any depth > 100 m is a leak
    assert int((inner & valid & (dm.depth > 100)).sum()) == 0
    # and the ridge itself is there: ≥ 90 % of its inner pixels within 1 m of the truth
    assert (inner & valid & (np.abs(dm.depth - z_true) < 1.0)).sum() >= 0.9 * inner.sum()
    assert dm.metadata["points_occluded"] > 0


def test_utm_coordinates_keep_millimetres(tmp_path):
    # A tilted plane at E 289 000, N 5 144 000 (float32 would be off by up to 0.25 m here).
    rng = np.random.default_rng(3)
    p0 = np.array([E0 - 20, N0 + 60, H0])
    e1 = np.array([1.0, 0, 0])
    e2 = np.array([0, 0.6, 0.8])
    # 0.25 m spacing ≈ 2 px: many pixels are filled from the local plane, not splatted
    pts = plane_points(p0, e1, e2, 40, 30, 0.25, rng)
    n = np.cross(e1, e2)
    # the plane spans rows ≈ 60–340: more than one processing strip (256 rows)
    cam = look_at((E0, N0, H0 + 2), (E0, N0 + 70, H0 + 2 + 70 * np.tan(np.radians(7))), 900,
                  200, 400)
    dm = build_depth_map(cam, PointSurface(pts, crs=cam.crs))
    ok = dm.valid == VALID
    yy, xx = np.nonzero(ok)
    X = ray_plane(cam, xx, yy, p0, n)
    err = np.linalg.norm(dm.xyz[ok] - X, axis=1)
    assert dm.xyz.dtype == np.float64
    # millimetres kept at UTM size wherever the local plane fit exists (finite θ: all but a
    # rim of the scan's outline, where a pixel keeps its points' mean depth, uncorrected)
    fitted = np.isfinite(dm.theta_deg[ok])
    assert fitted.mean() > 0.97 and yy[fitted].min() < 200 and yy[fitted].max() > 300
    assert np.max(err[fitted]) < 1e-3
    assert np.percentile(err, 99) < 0.5 * 0.25  # the rim: within half the point spacing
    from diphorm.core.io.depthmap_io import read_depth_map, write_depth_map

    write_depth_map(dm, tmp_path / "dm")
    back = read_depth_map(tmp_path / "dm")
    assert np.nanmax(np.abs(back.xyz[ok] - dm.xyz[ok])) < 1e-6  # float64 on disk
    assert np.array_equal(back.valid, dm.valid)


def test_large_holes_stay_empty_and_outline_is_outside():
    # a plane with a 4 m square hole (≈ 30 px) and 8 cm sampling (≈ 0.6 px): small gaps filled,
    # the hole is not invented, and pixels beyond the scan's outline are OUTSIDE
    rng = np.random.default_rng(4)
    p0 = np.array([E0 - 10, N0 + 50, H0])
    pts = plane_points(p0, [1, 0, 0], [0, 0, 1.0], 20, 12, 0.08, rng)
    hole = (np.abs(pts[:, 0] - E0) < 2) & (np.abs(pts[:, 2] - H0 - 6) < 2)
    cam = look_at((E0, N0, H0 + 6), (E0, N0 + 50, H0 + 6), 400, 240, 200)
    dm = build_depth_map(cam, PointSurface(pts[~hole], crs=cam.crs))
    xy, _ = cam.project(np.array([[E0, N0 + 50, H0 + 6], [E0 - 8, N0 + 50, H0 + 6]]),
                        distort=False)
    (hx, hy), (sx, sy) = np.rint(xy).astype(int)
    assert np.all(dm.valid[hy - 8:hy + 9, hx - 8:hx + 9] == NO_DATA)
    assert dm.valid[sy, sx] == VALID
    assert dm.valid[2, 2] == OUTSIDE  # above the top edge of the scan (at H0 + 12 m)
    # everything valid is on the plane y = N0 + 50 (filled gaps included)
    assert np.nanmax(np.abs(dm.xyz[dm.valid == VALID][:, 1] - (N0 + 50))) < 1e-3


def test_dem_surface_theta(tmp_path):
    # a GeoTIFF DEM of a plane tilted 30° towards the south, 0.5 m cells, seen from the south
    from diphorm.core.io.rasters import write_raster

    cell = 0.5
    nx, ny = 160, 120
    x0, y0 = E0 - 40, N0 + 100  # top-left corner (north edge)
    ys = y0 - (np.arange(ny) + 0.5) * cell
    z = H0 + (ys - (N0 + 40)) * np.tan(np.radians(30))
    dem = np.repeat(z[:, None], nx, axis=1).astype(np.float32)
    path = write_raster(tmp_path / "dem.tif", dem, geotransform=(x0, cell, 0, y0, 0, -cell),
                        crs="EPSG:32633", nodata=-9999.0)
    surf = DemSurface(path)
    assert surf.crs == "EPSG:32633"
    cam = look_at((E0, N0, H0 + 20), (E0, N0 + 70, H0 + 35), 250, 160, 120)
    dm = build_depth_map(cam, surf)
    ok = (dm.valid == VALID) & np.isfinite(dm.theta_deg)
    assert ok.mean() > 0.3
    yy, xx = np.nonzero(ok)
    n = np.array([0, -np.sin(np.radians(30)), np.cos(np.radians(30))])
    p0 = np.array([E0, N0 + 40, H0])
    theta, gsd = plane_theta_gsd(cam, xx, yy, p0, n)
    # a DEM is a regular grid of exact samples: the same tolerances as for plane.laz
    assert np.max(np.abs(dm.theta_deg[ok] - theta)) < 0.5
    assert np.max(np.abs(dm.gsd_m[ok] / gsd - 1)) < 0.01


def test_camera_that_sees_no_point_is_refused():
    rng = np.random.default_rng(5)
    pts = plane_points([E0, N0 + 50, H0], [1, 0, 0], [0, 0, 1.0], 10, 10, 0.2, rng)
    cam = look_at((E0, N0, H0), (E0, N0 - 50, H0), 400, 100, 80)  # looks away
    with pytest.raises(SurfaceError, match=r"sees none of the .* points.*check the camera pose"):
        build_depth_map(cam, PointSurface(pts, crs=cam.crs, label="scan.laz"))


def test_crs_mismatch_between_camera_and_surface():
    rng = np.random.default_rng(6)
    pts = plane_points([E0, N0 + 50, H0], [1, 0, 0], [0, 0, 1.0], 10, 10, 0.2, rng)
    cam = look_at((E0 + 5, N0, H0 + 5), (E0 + 5, N0 + 50, H0 + 5), 400, 100, 80)
    with pytest.raises(SurfaceError, match="EPSG:32632.*reproject"):
        build_depth_map(cam, PointSurface(pts, crs="EPSG:32632"))


def test_a_memory_mapped_depth_map_samples_exactly_like_the_geotiffs(tmp_path):
    """``read_depth_map(mmap=True)`` writes ``arrays/*.npy`` once and maps them: every array and
    every sample equals the GeoTIFF read bit for bit (node rows must not depend on how the map
    was read: the kill-safety test compares stores to the last digit). Points next to the hole
    and beyond the outline test the validity of the four neighbours."""
    import os

    from diphorm.core.io.depthmap_io import read_depth_map, write_depth_map

    rng = np.random.default_rng(4)
    p0 = np.array([E0 - 10, N0 + 50, H0])
    pts = plane_points(p0, [1, 0, 0], [0, 0, 1.0], 20, 12, 0.08, rng)
    hole = (np.abs(pts[:, 0] - E0) < 2) & (np.abs(pts[:, 2] - H0 - 6) < 2)
    cam = look_at((E0, N0, H0 + 6), (E0, N0 + 50, H0 + 6), 400, 240, 200)
    write_depth_map(build_depth_map(cam, PointSurface(pts[~hole], crs=cam.crs)), tmp_path / "dm")
    tif = read_depth_map(tmp_path / "dm")
    mapped = read_depth_map(tmp_path / "dm", mmap=True)
    assert sorted(p.name for p in (tmp_path / "dm" / "arrays").iterdir()) == [
        "depth.npy", "gsd_m.npy", "normal.npy", "range_m.npy", "theta_deg.npy", "valid.npy"]
    for name in ("depth", "normal", "valid", "theta_deg", "gsd_m", "range_m"):
        a, b = getattr(tif, name), getattr(mapped, name)
        assert isinstance(b, np.memmap) and not b.flags.writeable
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True), name
    x = rng.uniform(-2, 402, 5000)
    y = rng.uniform(-2, 242, 5000)
    np.testing.assert_array_equal(mapped.sample_xyz(x, y), tif.sample_xyz(x, y))
    for band in ("theta_deg", "gsd_m", "range_m"):
        got = mapped.sample(band, x, y)
        # the old definition: the band masked by validity, then bilinear
        from diphorm.core.surface._depthmap import _bilinear

        want = _bilinear(np.where(tif.valid == VALID, getattr(tif, band), np.nan), x, y)
        np.testing.assert_array_equal(got, want)
        assert np.isnan(got).any() and np.isfinite(got).any()
    # arrays older than the depth map (rebuilt since) are written again
    old = (tmp_path / "dm" / "arrays" / "depth.npy")
    os.utime(old, (1, 1))
    read_depth_map(tmp_path / "dm", mmap=True)
    assert old.stat().st_mtime > 1


def test_mapped_arrays_of_another_size_are_refused(tmp_path):
    from diphorm.core.errors import InputError
    from diphorm.core.io.depthmap_io import read_depth_map, write_depth_map

    rng = np.random.default_rng(5)
    pts = plane_points(np.array([E0 - 10, N0 + 50, H0]), [1, 0, 0], [0, 0, 1.0], 20, 12, 0.1, rng)
    cam = look_at((E0, N0, H0 + 6), (E0, N0 + 50, H0 + 6), 200, 120, 100)
    write_depth_map(build_depth_map(cam, PointSurface(pts, crs=cam.crs)), tmp_path / "dm")
    read_depth_map(tmp_path / "dm", mmap=True)
    np.save(tmp_path / "dm" / "arrays" / "depth.npy", np.zeros((10, 10)))
    with pytest.raises(InputError, match="delete the folder"):
        read_depth_map(tmp_path / "dm", mmap=True)
