"""2D → 3D projection of node displacements on a depth map, and the PointZ node layer."""

from __future__ import annotations

import numpy as np
import pytest
from surface.scenes import E0, H0, N0, look_at, plane_points

from diphorm.core.projection import project_nodes
from diphorm.core.surface import PointSurface, build_depth_map


@pytest.fixture(scope="module")
def slope():
    """A 35° slope facing the camera, at UTM size, sampled every 6 cm (≈ 0.5 px)."""
    rng = np.random.default_rng(21)
    a = np.radians(35)
    p0 = np.array([E0 - 25, N0 + 80, H0])
    e1 = np.array([1.0, 0, 0])
    e2 = np.array([0, np.cos(a), np.sin(a)])  # up the slope, away from the camera
    pts = plane_points(p0, e1, e2, 50, 40, 0.06, rng)
    cam = look_at((E0, N0, H0 + 15), (E0, N0 + 95, H0 + 11), 700, 260, 200)
    dm = build_depth_map(cam, PointSurface(pts, crs=cam.crs))
    return cam, dm, p0, e1, e2


def nodes_for(cam, dm, p0, e1, e2, D, step=20):
    """Nodes on a grid, and the exact (u, v) of ground points moved by the 3D vector D."""
    from surface.scenes import ray_plane

    n = np.cross(e1, e2)
    ys, xs = np.mgrid[20:cam.height - 20:step, 20:cam.width - 20:step]
    x, y = xs.ravel().astype(float), ys.ravel().astype(float)
    P = ray_plane(cam, x, y, p0, n)
    xy2, _ = cam.project(P + D, distort=False)
    return {"x": x, "y": y, "u": xy2[:, 0] - x, "v": xy2[:, 1] - y,
            "ncc": np.full(x.size, 0.9), "sigma": np.full(x.size, 0.05),
            "status": np.array(["ok"] * x.size, dtype=object)}


def test_known_shift_projects_to_the_known_3d_vector(slope):
    cam, dm, p0, e1, e2 = slope
    # 60 mm down the slope and 25 mm east: a displacement along the surface
    D = -0.060 * e2 + 0.025 * e1
    nodes = nodes_for(cam, dm, p0, e1, e2, D)
    res = project_nodes(nodes, dm)
    ok = res.status == "ok"
    assert ok.sum() > 0.8 * len(res)
    got = np.column_stack([res.de_mm, res.dn_mm, res.dz_mm])[ok]
    want = D * 1000.0
    # tolerance from the issue: 2 % of the magnitude + 1 mm, for every node
    assert np.all(np.linalg.norm(got - want, axis=1) <= 0.02 * np.linalg.norm(want) + 1.0)
    assert np.allclose(res.mag_mm[ok], np.linalg.norm(want), atol=0.02 * 65 + 1)
    # E, N at UTM size in float64, on the slope
    assert res.E.dtype == np.float64 and np.all(np.abs(res.E[ok] - E0) < 40)
    # σ (mm) = σ (px) × GSD (m/px) × 1000
    assert np.allclose(res.sigma_mm[ok], 0.05 * res.gsd_m[ok] * 1000)
    # direction: down-slope (south) and east → azimuth in (90°, 180°), plunge = slope-ish
    az = res.azimuth_deg[ok]
    assert np.all((az > 90) & (az < 180))
    assert np.allclose(res.plunge_deg[ok], np.degrees(np.arctan2(
        0.060 * np.sin(np.radians(35)), np.hypot(0.025, 0.060 * np.cos(np.radians(35))))),
        atol=1.0)


def test_theta_status_and_other_statuses_kept(slope):
    cam, dm, p0, e1, e2 = slope
    nodes = nodes_for(cam, dm, p0, e1, e2, np.array([0.0, 0.0, -0.01]))
    nodes["status"][0] = "low_ncc"
    theta = dm.sample("theta_deg", nodes["x"], nodes["y"])
    limit = float(np.nanmedian(theta))  # half of the nodes are seen more obliquely than this
    res = project_nodes(nodes, dm, theta_max_deg=limit)
    assert res.status[0] == "low_ncc"
    rejected = res.status == "theta"
    assert rejected.sum() > 0.3 * len(res)
    assert np.all(res.theta_deg[rejected] > limit)
    assert np.all(res.theta_deg[res.status == "ok"] <= limit)
    # the vectors of rejected nodes are still computed (provenance, not deletion)
    assert np.all(np.isfinite(res.mag_mm[rejected]))


def test_nodes_without_surface_get_no_depth(slope):
    _, dm, *_ = slope
    nodes = {"x": np.array([5.0, 130.0]), "y": np.array([2.0, 100.0]),
             "u": np.array([1.0, 1.0]), "v": np.array([0.0, 0.0])}
    res = project_nodes(nodes, dm)
    # top-left is sky above the slope's top edge; the centre is on the slope
    assert list(res.status) == ["no_depth", "ok"]
    assert np.isnan(res.E[0]) and np.isfinite(res.E[1])


def test_nodes3d_geopackage_pointz_in_site_crs(slope, tmp_path):
    import geopandas as gpd

    from diphorm.core.io.layers import write_nodes3d_gpkg

    cam, dm, p0, e1, e2 = slope
    nodes = nodes_for(cam, dm, p0, e1, e2, -0.03 * e2)
    nodes["x"] = np.append(nodes["x"], 3.0)
    nodes["y"] = np.append(nodes["y"], 3.0)
    for k, v in (("u", 0.0), ("v", 0.0), ("ncc", 0.9), ("sigma", 0.05)):
        nodes[k] = np.append(nodes[k], v)
    nodes["status"] = np.append(nodes["status"], "ok")
    res = project_nodes(nodes, dm)
    path = write_nodes3d_gpkg(tmp_path / "nodes3d.gpkg", res)
    gdf = gpd.read_file(path, layer="nodes3d")
    assert gdf.crs.to_epsg() == 32633
    for col in ("x", "y", "u", "v", "ncc", "status", "E", "N", "H", "de_mm", "dn_mm", "dz_mm",
                "mag_mm", "theta_deg", "gsd_m", "sigma_mm"):
        assert col in gdf.columns
    assert gdf["E"].dtype == np.float64 and gdf["N"].dtype == np.float64
    assert len(gdf) == len(res)
    ok = (gdf["status"] == "ok").to_numpy()
    geo = gdf.geometry[ok]
    assert all(g.has_z for g in geo)
    assert np.allclose([g.x for g in geo], res.E[res.status == "ok"], atol=1e-6)
    assert np.allclose([g.z for g in geo], res.H[res.status == "ok"], atol=1e-6)
    assert gdf.geometry.iloc[-1] is None or gdf.geometry.iloc[-1].is_empty  # the no_depth node


def test_a_depth_edge_next_to_the_end_point_does_not_turn_pixels_into_metres():
    """A near wall in front of a far slope: nodes on the wall just beside its edge move by
    0.6 px towards the edge. Sampling the depth map at the end point lands on the far slope
    (tens of metres behind); the tangent plane at the start keeps the true 3D vector."""
    from dataclasses import replace

    rng = np.random.default_rng(5)
    near = plane_points(np.array([E0 - 20, N0 + 40, H0 - 10]), np.array([1.0, 0, 0]),
                        np.array([0, 0, 1.0]), 20, 30, 0.05, rng)     # a wall facing north
    far = plane_points(np.array([E0 - 60, N0 + 140, H0 - 30]), np.array([1.0, 0, 0]),
                       np.array([0, 0, 1.0]), 120, 80, 0.25, rng)
    cam = look_at((E0, N0, H0), (E0, N0 + 60, H0), 400, 200, 160)
    dm = build_depth_map(cam, PointSurface(np.vstack([near, far]), crs=cam.crs))
    # the wall's right edge in the image, along the middle row
    row = 100
    depth_row = dm.depth[row]
    near_cols = np.flatnonzero(depth_row < 50)
    edge = int(near_cols.max())
    x = np.array([edge - 0.4, edge - 0.2, float(edge)])      # within half a pixel of the edge
    y = np.full(x.size, float(row))
    nodes = {"x": x, "y": y, "u": np.full(x.size, 0.6), "v": np.zeros(x.size),
             "sigma": np.full(x.size, 0.05), "status": np.array(["ok"] * x.size, dtype=object)}
    # the 0.6 px shift takes every end point past the edge, onto the far slope
    res_plane = project_nodes(nodes, dm, method="plane")
    res_depth = project_nodes(nodes, dm, method="depth")
    # on the wall (40 m away, 400 px focal): 0.6 px ≈ 0.6 · 40 / 400 m = 60 mm east
    want = 0.6 * 40.0 / 400.0 * 1000.0
    ok = res_plane.status == "ok"
    assert ok.all()
    assert np.allclose(res_plane.de_mm, want, rtol=0.05)
    assert np.all(np.abs(res_plane.dn_mm) < 2.0)
    # sampling the depth map there mixes the wall with the slope 100 m behind: metres
    assert np.nanmax(res_depth.mag_mm) > 10 * want
    with pytest.raises(ValueError, match="method"):
        project_nodes(nodes, replace(dm), method="nearest")
