"""Projection stage: 2D pixel displacements → 3D displacements on the depth map (paper §2.2, §3.3).

For a node at ``(x, y)`` (pixels of the undistorted reference image, ``(col, row)``, top-left pixel
centre ``(0, 0)``) that moved by ``(u, v)`` pixels (``u`` along +x, ``v`` along +y), the 3D
displacement is ``X(x + u, y + v) − X(x, y)``, both points taken bilinearly in the depth map of
the reference epoch: the ground point seen at the end position minus the one seen at the start.

* Status: a node whose status is ``ok`` becomes ``theta`` when the angle θ between the surface
  normal and the line of sight at ``(x, y)`` exceeds ``theta_max_deg`` (default 70°, the paper's
  threshold), and ``no_depth`` when the depth map has no valid surface at the start or end
  position (no scan, sky, occluded). Other statuses (``low_ncc``, ``percentile``…) are kept and
  their 3D vectors still computed, so that nothing is silently lost.
* Uncertainty: ``sigma_mm = 1000 · sigma_px · gsd_m`` — the 1σ of the 3D displacement along any
  direction in the surface, for an image-matching 1σ of ``sigma_px`` per image axis, with the GSD
  along the surface at the node (θ included). The depth map's own error is not part of it.
* Components, millimetres: ``de_mm``, ``dn_mm``, ``dz_mm`` (east, north, up of the site CRS),
  ``dh_mm`` (horizontal), ``mag_mm``; ``azimuth_deg`` (of the horizontal component, clockwise from
  grid north, 0–360) and ``plunge_deg`` (positive downwards, −90…90).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .surface import DepthMap

__all__ = ["NODE3D_FIELDS", "PROJECTION_METHODS", "Nodes3D", "project_nodes"]

#: Attribute names of a projected node, in the order of the GeoPackage layer.
NODE3D_FIELDS = (
    "x", "y", "u", "v", "ncc", "sigma", "status", "E", "N", "H", "de_mm", "dn_mm", "dz_mm",
    "dh_mm", "mag_mm", "azimuth_deg", "plunge_deg", "theta_deg", "gsd_m", "sigma_mm",
)


@dataclass
class Nodes3D:
    """Projected nodes: one row per input node (rows are never removed).

    Pixel columns ``x, y, u, v`` (px), ``ncc``, ``sigma`` (px), ``status``; world position of the
    node ``E, N, H`` (site CRS, metres, float64); the displacement components (mm); θ (deg),
    GSD (m/px) and ``sigma_mm`` at the node.
    """

    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    v: np.ndarray
    ncc: np.ndarray
    sigma: np.ndarray
    status: np.ndarray
    E: np.ndarray
    N: np.ndarray
    H: np.ndarray
    de_mm: np.ndarray
    dn_mm: np.ndarray
    dz_mm: np.ndarray
    dh_mm: np.ndarray
    mag_mm: np.ndarray
    azimuth_deg: np.ndarray
    plunge_deg: np.ndarray
    theta_deg: np.ndarray
    gsd_m: np.ndarray
    sigma_mm: np.ndarray
    crs: str | None = None
    metadata: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.x)

    def columns(self) -> dict:
        """``{name: array}`` in :data:`NODE3D_FIELDS` order."""
        return {k: getattr(self, k) for k in NODE3D_FIELDS}

    def counts(self) -> dict:
        names, n = np.unique(self.status.astype(str), return_counts=True)
        return {str(a): int(b) for a, b in zip(names, n)}

    def summary(self) -> dict:
        ok = self.status == "ok"
        return {
            "nodes": len(self),
            "ok": int(ok.sum()),
            "statuses": self.counts(),
            "median_mag_mm": float(np.median(self.mag_mm[ok])) if ok.any() else None,
            "median_sigma_mm": float(np.median(self.sigma_mm[ok])) if ok.any() else None,
        }


def _tangent_plane_end(depth_map: DepthMap, x, y, xe, ye, start) -> np.ndarray:
    """Where the ray of ``(xe, ye)`` meets the tangent plane of the surface at ``start``."""
    n = depth_map.sample_normal(x, y)
    with np.errstate(invalid="ignore", divide="ignore"):
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        ray = depth_map.rays_cam(xe, ye) @ depth_map.camera.R      # world direction
        C = depth_map.camera.centre
        t = np.einsum("ij,ij->i", n, start - C) / np.einsum("ij,ij->i", n, ray)
        end = C + t[:, None] * ray
    end[~np.isfinite(t) | (t <= 0)] = np.nan
    return end


def _column(nodes, name: str, default=None) -> np.ndarray:
    if hasattr(nodes, name):
        val = getattr(nodes, name)
    else:
        try:
            val = nodes[name]
        except (KeyError, TypeError, IndexError):
            if default is None:
                raise ValueError(f"nodes lack the column {name!r}") from None
            return default
    return np.asarray(val)


#: Ways of finding the end point of a displacement (see :func:`project_nodes`).
PROJECTION_METHODS = ("plane", "depth")


def project_nodes(nodes, depth_map: DepthMap, theta_max_deg: float = 70.0,
                  method: str = "plane") -> Nodes3D:
    """Project 2D node displacements onto the depth map.

    Parameters
    ----------
    nodes : DicResult, mapping or DataFrame
        Columns ``x, y, u, v`` (px), and optionally ``ncc``, ``sigma`` (px, 1σ per image axis)
        and ``status`` (``"ok"`` if absent).
    depth_map : DepthMap
        Depth map of the reference image's camera and the surface epoch of the reference date.
    theta_max_deg : float
        Nodes seen more obliquely than this get status ``theta``.
    method : {"plane", "depth"}
        ``plane`` (default): the end point is the ray of ``(x + u, y + v)`` cut by the surface's
        tangent plane at the start point (its depth-map normal) — exact on a plane, second
        order in the displacement on a curved surface, and blind to depth edges near the end
        point (a ridge, a block, a vegetation edge a pixel away would otherwise turn a
        fraction of a pixel into metres). ``depth``: the depth map sampled at the end point
        too (the first version).

    Returns
    -------
    Nodes3D
    """
    x = _column(nodes, "x").astype(np.float64)
    y = _column(nodes, "y").astype(np.float64)
    u = _column(nodes, "u").astype(np.float64)
    v = _column(nodes, "v").astype(np.float64)
    n = len(x)
    if not (len(y) == len(u) == len(v) == n):
        raise ValueError("x, y, u, v must have the same length")
    ncc = _column(nodes, "ncc", np.full(n, np.nan)).astype(np.float64)
    sigma = _column(nodes, "sigma", np.full(n, np.nan)).astype(np.float64)
    status = _column(nodes, "status", np.full(n, "ok")).astype(str).astype("U32")
    if not 0 < theta_max_deg <= 90:
        raise ValueError("theta_max_deg must be in (0, 90]")

    if method not in PROJECTION_METHODS:
        raise ValueError(f"method must be one of {PROJECTION_METHODS}, got {method!r}")
    start = depth_map.sample_xyz(x, y)
    xe = x + np.nan_to_num(u, nan=np.inf)
    ye = y + np.nan_to_num(v, nan=np.inf)
    if method == "depth":
        end = depth_map.sample_xyz(xe, ye)
    else:
        end = _tangent_plane_end(depth_map, x, y, xe, ye, start)
    theta = depth_map.sample("theta_deg", x, y)
    gsd = depth_map.sample("gsd_m", x, y)
    d_mm = (end - start) * 1000.0
    de, dn, dz = d_mm[:, 0], d_mm[:, 1], d_mm[:, 2]
    dh = np.hypot(de, dn)
    mag = np.sqrt(dh * dh + dz * dz)
    with np.errstate(invalid="ignore"):
        azimuth = np.degrees(np.arctan2(de, dn)) % 360.0
        plunge = np.degrees(np.arctan2(-dz, dh))
    sigma_mm = 1000.0 * sigma * gsd

    status = status.copy()
    ok = status == "ok"
    no_depth = ~np.isfinite(mag) | ~np.isfinite(start[:, 0]) | ~np.isfinite(theta)
    status[ok & no_depth] = "no_depth"
    with np.errstate(invalid="ignore"):
        status[ok & ~no_depth & (theta > theta_max_deg)] = "theta"
    return Nodes3D(
        x=x, y=y, u=u, v=v, ncc=ncc, sigma=sigma, status=status,
        E=start[:, 0], N=start[:, 1], H=start[:, 2],
        de_mm=de, dn_mm=dn, dz_mm=dz, dh_mm=dh, mag_mm=mag, azimuth_deg=azimuth,
        plunge_deg=plunge, theta_deg=theta.astype(np.float64), gsd_m=gsd.astype(np.float64),
        sigma_mm=sigma_mm, crs=depth_map.crs,
        metadata={"theta_max_deg": float(theta_max_deg), "camera": depth_map.camera.label},
    )
