"""Reference surfaces: a TLS-like LAS/LAZ scan and a GeoTIFF DEM per surface epoch."""

from __future__ import annotations

import math

import numpy as np

from ._geometry import PinholeCamera, cast_rays, look_at, warm_start
from ._motion import displacement_local, material_point

__all__ = ["simulate_scan", "write_las", "dem_grid", "crs_wkt"]

#: The laser scanner stands a few metres beside the camera.
SCANNER_OFFSET_LOCAL = (6.0, -2.0, 1.6)


def crs_wkt(crs: str) -> str:
    """WKT of a CRS through GDAL (rasterio), which finds its own PROJ database."""
    from rasterio.crs import CRS

    return CRS.from_user_input(crs).to_wkt()


def simulate_scan(model, epoch: int, t_days: float, n_points: int, seed: int):
    """Points of a scan from the scanner position on a regular angular grid.

    The scan sees the surface of ``epoch`` at time ``t_days`` (the material heightfield moved by
    ``D``); points behind ridges are missing as in a real TLS scan; 3 mm range noise.

    Returns
    -------
    xyz_local : (N, 3) float64; intensity : (N,) uint16
    """
    T, cam = model.terrain, model.camera
    C = cam.C + np.array(SCANNER_OFFSET_LOCAL)
    target = C + cam.R[2] * 350.0
    R = look_at(C, target)
    # angular grid wide enough to cover the photo's view, ~n_points hits
    hfov = 2 * math.atan(cam.width / 2 / cam.K[0, 0]) * 1.15
    vfov = 2 * math.atan(cam.height / 2 / cam.K[1, 1]) * 1.15
    ratio = vfov / hfov
    nx = int(math.sqrt(n_points / (0.8 * ratio)))
    ny = int(nx * ratio)
    f = (nx / 2) / math.tan(hfov / 2)
    K = np.array([[f, 0, (nx - 1) / 2], [0, f, (ny - 1) / 2], [0, 0, 1.0]])
    scanner = PinholeCamera(K=K, dist=np.zeros(5), R=R, C=C, width=nx, height=ny)
    rays, lam, hit = _scan_hits(model, scanner, epoch)
    rng = np.random.default_rng([seed, 7, epoch])
    X = C + lam[hit, None] * rays[hit]
    if t_days > 0:
        # move the material surface to time t (tangent-plane step as in the renderer)
        n = T.normal(X[:, 0], X[:, 1], epoch)
        r = rays[hit]
        d = displacement_local(T, X[:, 0], X[:, 1], t_days, model.scene.t_collapse)
        nr = np.einsum("ij,ij->i", n, r)
        for _ in range(3):
            dl = np.einsum("ij,ij->i", n, d) / nr
            X0 = X + dl[:, None] * r - d
            d = displacement_local(T, X0[:, 0], X0[:, 1], t_days, model.scene.t_collapse)
        X = X + (np.einsum("ij,ij->i", n, d) / nr)[:, None] * r
        r_hit = r
    else:
        r_hit = rays[hit]
    X = X + r_hit * rng.normal(0.0, 0.003, len(X))[:, None]
    grey = model.scene.texture.sample(X)[0] if model.scene.texture is not None else 0 * X[:, 0]
    intensity = np.clip(20000 + 6000 * grey, 0, 65535).astype(np.uint16)
    return X, intensity


def _scan_hits(model, scanner, epoch: int):
    """Rays, ranges and hits of the scanner's grid on the material heightfield of ``epoch``.

    Epoch 1 reuses epoch 0's hits outside the collapse bowl (the same surface there, see
    ``Scene.reference``) and casts again only the rays that hit inside it (cached per
    scanner grid size on the scene).
    """
    T = model.terrain
    cache = model.scene._refs
    key = ("scan", scanner.width, scanner.height)
    if key not in cache:
        rays = scanner.rays(scanner.pixel_grid(), distorted=False)
        lam0 = warm_start(T, 0, scanner, distorted=False)
        cache[key] = (rays,) + tuple(cast_rays(T, 0, scanner.C, rays, lam0))
    rays, lam, hit = cache[key]
    if epoch == 0:
        return rays, lam, hit
    lam, hit = lam.copy(), hit.copy()
    X = scanner.C + np.nan_to_num(lam)[:, None] * rays
    redo = np.zeros(hit.size, bool)
    redo[hit] = T.in_scar_cells(X[hit, 0], X[hit, 1])
    idx = np.flatnonzero(redo)
    if idx.size:
        lam[idx], hit[idx] = cast_rays(T, 1, scanner.C, rays[idx], cache[key][1][idx])
    return rays, lam, hit


def write_las(path, xyz_world: np.ndarray, intensity: np.ndarray, crs: str,
              gps_time: float) -> None:
    """LAS 1.4 point format 6 (LAZ if the name ends in .laz), mm scale, WKT CRS in a VLR."""
    import laspy

    header = laspy.LasHeader(point_format=6, version="1.4")
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.floor(xyz_world.min(axis=0))
    header.vlrs.append(laspy.vlrs.known.WktCoordinateSystemVlr(crs_wkt(crs)))
    header.global_encoding.wkt = True
    las = laspy.LasData(header)
    las.x = xyz_world[:, 0]
    las.y = xyz_world[:, 1]
    las.z = xyz_world[:, 2]
    las.intensity = intensity
    las.classification = np.full(len(xyz_world), 2, dtype=np.uint8)
    las.gps_time = np.full(len(xyz_world), gps_time)
    las.write(str(path))


def dem_grid(model, epoch: int, t_days: float, step_m: float = 0.5, pad_m: float = 5.0):
    """A north-up DEM (float32 heights, site CRS) of the surface of ``epoch`` at ``t_days``.

    The grid covers the slope (local x ∈ [-40, 340], y ∈ [-60, 260]) rotated into E/N.

    Returns
    -------
    z : (rows, cols) float32 (NaN outside the model), geotransform (GDAL order)
    """
    T = model.terrain
    corners = np.array([[x, y, 0.0] for x in (-40.0, 340.0) for y in (-60.0, 260.0)])
    W = T.to_world(corners)
    e0 = math.floor((W[:, 0].min() - pad_m) / step_m) * step_m
    e1 = math.ceil((W[:, 0].max() + pad_m) / step_m) * step_m
    n0 = math.floor((W[:, 1].min() - pad_m) / step_m) * step_m
    n1 = math.ceil((W[:, 1].max() + pad_m) / step_m) * step_m
    cols = int(round((e1 - e0) / step_m))
    rows = int(round((n1 - n0) / step_m))
    E = e0 + step_m * (np.arange(cols) + 0.5)
    N = n1 - step_m * (np.arange(rows) + 0.5)
    EE, NN = np.meshgrid(E, N)
    L = T.to_local(np.column_stack([EE.ravel(), NN.ravel(), np.zeros(EE.size)]))
    x, y = L[:, 0], L[:, 1]
    if t_days > 0:
        x0, y0, d = material_point(T, x, y, t_days, model.scene.t_collapse)
    else:
        x0, y0, d = x, y, np.zeros((x.size, 3))
    z = T.height(x0, y0, epoch) + d[:, 2] + model.params.origin[2]
    z[~T.inside(x, y)] = np.nan
    gt = (e0, step_m, 0.0, n1, 0.0, -step_m)
    return z.reshape(rows, cols).astype(np.float32), gt
