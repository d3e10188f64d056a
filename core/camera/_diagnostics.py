"""Can this calibration be trusted? Residuals, GCP sanity checks, a residual plot, a map layer.

Pixels are ``(x, y) = (col, row)`` with the top-left pixel centre at ``(0, 0)``; world
coordinates are float64 in the site CRS (metres).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..crs import same_crs
from ..errors import CalibrationError, InputError
from ._model import Camera

__all__ = [
    "GcpResidual",
    "check_gcp_geometry",
    "field_of_view_deg",
    "gcp_residuals",
    "plot_residuals",
    "rmse_px",
    "same_crs",
    "view_angles_deg",
    "write_camera_layer",
    "write_residual_layer",
]


@dataclass
class GcpResidual:
    """Residual of one GCP after calibration.

    ``du_px, dv_px`` = projected − observed pixel (x = col, y = row); ``err_px`` their norm;
    ``err_m`` the distance (metres) between the GCP and the ray of its observed pixel;
    ``range_m`` the distance camera centre → GCP; ``inlier`` False for a rejected outlier.
    """

    id: str
    view: int
    x: float
    y: float
    z: float
    u: float
    v: float
    u_fit: float
    v_fit: float
    du_px: float
    dv_px: float
    err_px: float
    err_m: float
    range_m: float
    inlier: bool = True

    def to_dict(self) -> dict:
        return asdict(self)


def gcp_residuals(camera: Camera, ids: Sequence[str], xyz, uv, view: int = 0,
                  inlier=None) -> list[GcpResidual]:
    """Per-GCP residuals of ``camera`` for world points ``xyz`` (N, 3) seen at ``uv`` (N, 2).

    ``uv`` are pixels of the original (distorted) photo.
    """
    X = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    P = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    fit, _ = camera.project(X)
    d = fit - P
    err_px = np.hypot(d[:, 0], d[:, 1])
    rays = camera.rays(P, distorted=True)
    rel = X - camera.centre
    along = np.sum(rel * rays, axis=1)
    err_m = np.linalg.norm(rel - along[:, None] * rays, axis=1)
    rng = np.linalg.norm(rel, axis=1)
    flags = np.ones(len(X), bool) if inlier is None else np.asarray(inlier, bool)
    return [
        GcpResidual(str(ids[i]), view, *map(float, X[i]), *map(float, P[i]), *map(float, fit[i]),
                    float(d[i, 0]), float(d[i, 1]), float(err_px[i]), float(err_m[i]),
                    float(rng[i]), bool(flags[i]))
        for i in range(len(X))
    ]


def rmse_px(residuals: Sequence[GcpResidual], inliers_only: bool = True) -> float:
    """Root-mean-square reprojection error (norm of the 2-D residual), pixels."""
    e = [r.err_px for r in residuals if r.inlier or not inliers_only]
    return float(np.sqrt(np.mean(np.square(e)))) if e else float("nan")


def view_angles_deg(R) -> tuple[float, float, float]:
    """Azimuth, elevation and roll of a world→camera rotation, degrees.

    Azimuth of the optical axis clockwise from grid north (+y of the CRS), in [0, 360);
    elevation above the horizontal (positive looking up); roll: rotation of the image about
    the optical axis, positive when the image's +x (right) edge is raised (0 = level horizon).
    """
    R = np.asarray(R, dtype=np.float64)
    d = R[2]
    az = math.degrees(math.atan2(d[0], d[1])) % 360.0
    el = math.degrees(math.asin(max(-1.0, min(1.0, d[2]))))
    up_img = -R[1]  # image "up" (−y) in world coordinates
    roll = math.degrees(math.atan2(R[0][2], up_img[2]))
    return az, el, roll


def field_of_view_deg(camera: Camera) -> tuple[float, float]:
    """Horizontal and vertical field of view through the principal point, degrees."""
    n = camera.normalised(
        [[-0.5, camera.K[1, 2]], [camera.width - 0.5, camera.K[1, 2]],
         [camera.K[0, 2], -0.5], [camera.K[0, 2], camera.height - 0.5]], distorted=True)
    h = math.degrees(math.atan(-n[0, 0]) + math.atan(n[1, 0]))
    v = math.degrees(math.atan(-n[2, 1]) + math.atan(n[3, 1]))
    return h, v


def check_gcp_geometry(ids: Sequence[str], xyz, uv, width: int, height: int,
                       names: Sequence[str] | None = None, planar_ok: bool = True) -> list[str]:
    """Check GCPs before a calibration; return warnings, raise on what cannot work.

    Raises
    ------
    CalibrationError
        A GCP outside the image (``u`` outside [−0.5, width − 0.5] or ``v`` outside
        [−0.5, height − 0.5]), GCPs nearly collinear in 3-D or in the image, or — when
        ``planar_ok`` is False (intrinsics refinement) — nearly coplanar in 3-D.
    """
    X = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    P = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    names = list(names) if names is not None else [f"GCP '{i}'" for i in ids]
    out = (P[:, 0] < -0.5) | (P[:, 0] > width - 0.5) | (P[:, 1] < -0.5) | (P[:, 1] > height - 0.5)
    if np.any(out):
        bad = "; ".join(f"{names[i]} at u={P[i, 0]:.1f}, v={P[i, 1]:.1f}"
                        for i in np.flatnonzero(out))
        raise CalibrationError(
            f"GCP outside the {width}×{height} image: {bad}. u, v must be the column and row of"
            " the GCP in the original photo (pixels, top-left pixel centre 0,0); fix or remove it"
        )
    warnings = []
    for arr, what, tol in ((X, "world position", 1e-3), (P, "pixel", 0.5)):
        dd = np.linalg.norm(arr[:, None, :] - arr[None, :, :], axis=2)
        i, j = np.nonzero(np.triu(dd < tol, k=1))
        for a, b in zip(i, j):
            warnings.append(f"{names[a]} and {names[b]} have the same {what}: duplicated GCP?")
    sx = np.linalg.svd(X - X.mean(axis=0), compute_uv=False)
    sp = np.linalg.svd(P - P.mean(axis=0), compute_uv=False)
    if len(X) >= 3 and (sx[1] < 1e-3 * sx[0] or sp[1] < 1e-3 * sp[0]):
        raise CalibrationError(
            f"the {len(X)} GCPs are nearly collinear (in the world or in the image): a camera pose"
            " cannot be determined; add GCPs away from the line"
        )
    if len(X) >= 4 and sx[2] < 0.02 * sx[0]:
        msg = (f"the {len(X)} GCPs are nearly coplanar (thickness/extent ="
               f" {sx[2] / sx[0]:.3f}): the pose is fine, the focal length is poorly determined")
        if not planar_ok:
            raise CalibrationError(
                msg + "; refining intrinsics needs GCPs at different depths (non-planar), or"
                " start from known intrinsics (--intrinsics) without --refine"
            )
        warnings.append(msg)
    return warnings


# ---------------------------------------------------------------------- plot


def plot_residuals(path, camera: Camera, residuals: Sequence[GcpResidual], image=None,
                   scale: float | None = None, title: str | None = None) -> Path:
    """Residual plot PNG: each GCP's observed pixel and an arrow to its reprojection.

    Parameters
    ----------
    image : ndarray (H, W) or (H, W, 3) BGR, optional
        The photo drawn underneath (as read by OpenCV).
    scale : float, optional
        Arrow exaggeration; default makes the largest arrow ~5 % of the image width.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    w, h = camera.width, camera.height
    fig = Figure(figsize=(10, 10 * h / w + 0.6), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_axes([0.02, 0.02, 0.96, 0.9])
    if image is not None:
        img = np.asarray(image)
        if img.ndim == 3:
            img = img[:, :, 2::-1]  # BGR → RGB
        ax.imshow(img, cmap="gray", extent=(-0.5, w - 0.5, h - 0.5, -0.5))
    ok = [r for r in residuals if r.inlier]
    bad = [r for r in residuals if not r.inlier]
    emax = max([r.err_px for r in residuals] + [1e-9])
    k = scale if scale is not None else 0.05 * w / emax
    for group, colour in ((ok, "yellow"), (bad, "red")):
        if not group:
            continue
        u = np.array([r.u for r in group])
        v = np.array([r.v for r in group])
        du = np.array([r.du_px for r in group])
        dv = np.array([r.dv_px for r in group])
        ax.plot(u, v, "o", mfc="none", mec=colour, ms=6)
        ax.quiver(u, v, du * k, dv * k, color=colour, angles="xy", scale_units="xy", scale=1,
                  width=0.002)
        for r in group:
            ax.annotate(f"{r.id} {r.err_px:.1f}px", (r.u, r.v), xytext=(4, 4),
                        textcoords="offset points", color=colour, fontsize=7)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_aspect("equal")
    rm = rmse_px(residuals)
    fig.suptitle(title or f"{camera.label}: RMSE {rm:.2f} px on {len(ok)} GCPs"
                 f" ({len(bad)} rejected, red); arrows ×{k:.0f}", fontsize=10)
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.stem}.tmp{os.getpid()}.png")
    fig.savefig(tmp)
    tmp.replace(p)
    return p


# ---------------------------------------------------------------------- map layer


def _camera_geometries(camera: Camera, range_m: float):
    """Centre point, FOV wedge polygon (horizontal footprint) and view lines, site CRS."""
    from shapely.geometry import LineString, Point, Polygon

    C = camera.centre
    w, h = camera.width, camera.height
    # Rays through the image border (original photo), sampled along all four edges.
    t = np.linspace(0.0, 1.0, 9)
    edge = np.vstack([
        np.column_stack([-0.5 + t * w, np.full_like(t, -0.5)]),
        np.column_stack([np.full_like(t, w - 0.5), -0.5 + t * h]),
        np.column_stack([w - 0.5 - t * w, np.full_like(t, h - 0.5)]),
        np.column_stack([np.full_like(t, -0.5), h - 0.5 - t * h]),
    ])
    rays = camera.rays(edge, distorted=True)
    horiz = rays[:, :2] / np.linalg.norm(rays[:, :2], axis=1, keepdims=True)
    axis_h = camera.view_direction[:2] / np.linalg.norm(camera.view_direction[:2])
    ang = np.arctan2(axis_h[0] * horiz[:, 1] - axis_h[1] * horiz[:, 0], horiz @ axis_h)
    a0, a1 = ang.min(), ang.max()
    base = math.atan2(axis_h[1], axis_h[0])
    arc = np.linspace(a0, a1, 25) + base
    wedge = [(C[0], C[1])] + [(C[0] + range_m * math.cos(a), C[1] + range_m * math.sin(a))
                              for a in arc]
    centre_pt = Point(*C)
    fov = Polygon(wedge + [(C[0], C[1])])
    pp = camera.K[:2, 2]
    line_px = [pp, [-0.5, pp[1]], [w - 0.5, pp[1]]]
    line_rays = camera.rays(line_px, distorted=True)
    lines = [LineString([tuple(C), tuple(C + range_m * r / max(np.linalg.norm(r[:2]), 1e-9))])
             for r in line_rays]
    return centre_pt, fov, lines


def write_camera_layer(path, camera: Camera, residuals: Sequence[GcpResidual] | None = None,
                       range_m: float | None = None) -> Path:
    """Write the camera as GeoPackage layers in its CRS, to check it against the site map.

    Layers: ``camera`` (3-D point at the centre with label, azimuth, elevation, roll, fields of
    view, RMSE), ``camera_fov`` (polygon: the horizontal field-of-view wedge out to
    ``range_m``), ``camera_view`` (3-D lines: optical axis and left/right image-edge rays,
    horizontal length ``range_m``) and, when ``residuals`` are given, ``gcp_residuals``
    (3-D points at the GCPs with their residuals in px and m).

    ``range_m`` defaults to 1.2 × the farthest GCP (or 500 m without GCPs).
    """
    import geopandas as gpd

    if not camera.crs:
        raise InputError(
            f"camera '{camera.label}' has no CRS: a map layer needs one; calibrate with --crs"
        )
    if range_m is None:
        rr = [r.range_m for r in residuals or []]
        range_m = 1.2 * max(rr) if rr else 500.0
    centre_pt, fov, lines = _camera_geometries(camera, float(range_m))
    az, el, roll = view_angles_deg(camera.R)
    hfov, vfov = field_of_view_deg(camera)
    attrs = {
        "label": camera.label, "x": float(camera.centre[0]), "y": float(camera.centre[1]),
        "z": float(camera.centre[2]), "azimuth_deg": az, "elevation_deg": el,
        "roll_deg": roll, "hfov_deg": hfov, "vfov_deg": vfov,
        "rmse_px": float(camera.rmse_px) if camera.rmse_px is not None else None,
    }
    layers = {
        "camera": gpd.GeoDataFrame([attrs], geometry=[centre_pt], crs=camera.crs),
        "camera_fov": gpd.GeoDataFrame([{"label": camera.label, "range_m": float(range_m),
                                              "hfov_deg": hfov}], geometry=[fov], crs=camera.crs),
        "camera_view": gpd.GeoDataFrame(
            [{"label": camera.label, "ray": name} for name in ("axis", "left", "right")],
            geometry=lines, crs=camera.crs),
    }
    if residuals:
        layers["gcp_residuals"] = _residual_frame(camera, residuals)
    return _write_gpkg(path, layers)


def _residual_frame(camera: Camera, residuals: Sequence[GcpResidual]):
    import geopandas as gpd
    from shapely.geometry import Point

    rows = [r.to_dict() for r in residuals]
    for row in rows:
        row["inlier"] = int(row["inlier"])
    return gpd.GeoDataFrame(rows, geometry=[Point(r.x, r.y, r.z) for r in residuals],
                            crs=camera.crs)


def write_residual_layer(path, camera: Camera, residuals: Sequence[GcpResidual],
                         layer: str = "gcp_residuals") -> Path:
    """GCP residuals as a 3-D point layer (GeoPackage) in the camera's CRS.

    Fields: id, view, x, y, z, u, v, u_fit, v_fit, du_px, dv_px, err_px, err_m, range_m,
    inlier (1/0).
    """
    if not camera.crs:
        raise InputError(f"camera '{camera.label}' has no CRS: a map layer needs one")
    return _write_gpkg(path, {layer: _residual_frame(camera, residuals)})


def _write_gpkg(path, layers: dict) -> Path:
    """Write GeoDataFrames as layers of one GeoPackage, atomically (temporary name, rename)."""
    from ..io.layers import write_gpkg

    return write_gpkg(path, layers)
