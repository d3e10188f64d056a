"""Raster grids aligned with a reference DEM, and scattered node values on such a grid.

A grid is north-up: GDAL geotransform ``(x0, step, 0, y0, 0, -step)`` with ``(x0, y0)`` the
top-left *corner* of the top-left cell; cell ``[row, col]`` has its centre at
``(x0 + (col + 0.5)·step, y0 − (row + 0.5)·step)``. A grid aligned with a DEM has the DEM's
cell lines: its origin is a DEM cell corner and its step an integer multiple of the DEM's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Grid", "aligned_grid", "grid_from_raster", "interpolate_to_grid", "sample_grid"]


@dataclass(frozen=True)
class Grid:
    """A north-up raster grid: GDAL ``geotransform`` and ``shape = (rows, cols)``."""

    geotransform: tuple
    shape: tuple

    @property
    def step(self) -> float:
        return float(self.geotransform[1])

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres ``(X, Y)``, each ``(rows, cols)`` float64 (map units)."""
        x0, s, _, y0, _, _ = self.geotransform
        rows, cols = self.shape
        X = x0 + s * (np.arange(cols) + 0.5)
        Y = y0 - s * (np.arange(rows) + 0.5)
        return np.meshgrid(X, Y)

    def index(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Map coordinates → integer ``(row, col)`` of their cell (may be out of range)."""
        x0, s, _, y0, _, _ = self.geotransform
        col = np.floor((np.asarray(x, float) - x0) / s).astype(np.int64)
        row = np.floor((y0 - np.asarray(y, float)) / s).astype(np.int64)
        return row, col


def _north_up(gt, what: str) -> None:
    if gt[2] != 0 or gt[4] != 0 or gt[1] <= 0 or gt[5] >= 0 or abs(gt[1] + gt[5]) > 1e-9 * gt[1]:
        raise ValueError(f"{what} must be north-up with square cells, got geotransform {gt}")


def grid_from_raster(path) -> Grid:
    """The grid of an existing raster (a reference DEM)."""
    from pathlib import Path

    import rasterio

    from ..errors import InputError

    if not Path(path).is_file():
        raise InputError(f"reference DEM not found: {path}")
    with rasterio.open(path) as src:
        shape = (src.height, src.width)
        gt = tuple(float(v) for v in src.transform.to_gdal())
    _north_up(gt, f"raster {path}")
    return Grid(gt, shape)


def aligned_grid(dem: Grid, factor: int = 1, bounds=None) -> Grid:
    """A grid whose cells are ``factor × factor`` DEM cells, on the DEM's cell lines.

    Parameters
    ----------
    dem : Grid
        The reference DEM's grid (:func:`grid_from_raster`).
    factor : int
        Cell size as a multiple of the DEM's (≥ 1).
    bounds : (xmin, ymin, xmax, ymax), optional
        Map extent to cover; the grid is the smallest one on the DEM's lines (origin on a DEM
        corner, step ``factor`` DEM cells) that contains it. Default: the DEM's extent.
    """
    if int(factor) != factor or factor < 1:
        raise ValueError(f"grid factor must be an integer ≥ 1, got {factor}")
    factor = int(factor)
    x0, s, _, y0, _, _ = dem.geotransform
    _north_up(dem.geotransform, "the reference DEM")
    step = s * factor
    if bounds is None:
        rows, cols = dem.shape
        return Grid((x0, step, 0.0, y0, 0.0, -step),
                    (int(math.ceil(rows / factor)), int(math.ceil(cols / factor))))
    xmin, ymin, xmax, ymax = (float(v) for v in bounds)
    if not (xmax > xmin and ymax > ymin):
        raise ValueError(f"empty bounds {bounds}")
    c0 = math.floor((xmin - x0) / step)
    c1 = math.ceil((xmax - x0) / step)
    r0 = math.floor((y0 - ymax) / step)
    r1 = math.ceil((y0 - ymin) / step)
    return Grid((x0 + c0 * step, step, 0.0, y0 - r0 * step, 0.0, -step),
                (max(1, r1 - r0), max(1, c1 - c0)))


def interpolate_to_grid(x, y, values, grid: Grid, max_distance: float,
                        exact_at_points: bool = True) -> np.ndarray:
    """Scattered values → grid by linear interpolation on their Delaunay triangulation.

    Never extrapolated: a cell gets a value only if its centre lies inside the triangulation
    *and* within ``max_distance`` (map units) of a data point. With ``exact_at_points`` a
    cell that contains data points takes the value of the one nearest its centre (the
    measurement, not an interpolation of its neighbours: on a steep displacement gradient,
    e.g. the edge of a landslide, the two differ); then, with cells smaller than the point
    spacing, the raster at every point equals its value. Without it, a cell containing a
    point but whose centre falls just outside the triangulation still takes the nearest
    point's value (so every point lands in the raster).

    Parameters
    ----------
    x, y : (n,) float
        Point coordinates (map units).
    values : (n,) or (k, n) float
        One or several value layers (NaN where a point has no value: dropped per layer).
    grid : Grid
        Target grid.
    max_distance : float
        Largest distance from a cell centre to its nearest data point (map units).

    Returns
    -------
    (k, rows, cols) float64, NaN where there is no value.
    """
    from scipy.interpolate import LinearNDInterpolator
    from scipy.spatial import cKDTree

    x = np.asarray(x, np.float64)
    y = np.asarray(y, np.float64)
    vals = np.atleast_2d(np.asarray(values, np.float64))
    if vals.shape[1] != x.size or y.size != x.size:
        raise ValueError(f"values {vals.shape} do not match {x.size} points")
    if not max_distance > 0:
        raise ValueError(f"max_distance must be > 0, got {max_distance}")
    X, Y = grid.centres()
    out = np.full((vals.shape[0],) + tuple(grid.shape), np.nan)
    ok_xy = np.isfinite(x) & np.isfinite(y)
    # the same set of points for layers with the same NaN pattern (usually all of them)
    patterns: dict = {}
    for k in range(vals.shape[0]):
        good = ok_xy & np.isfinite(vals[k])
        patterns.setdefault(good.tobytes(), (good, []))[1].append(k)
    # shift to a local origin: large eastings would cost precision in the triangulation
    ox, oy = (float(np.nanmean(x[ok_xy])), float(np.nanmean(y[ok_xy]))) if ok_xy.any() else (0, 0)
    q = np.column_stack([X.ravel() - ox, Y.ravel() - oy])
    for good, layers in patterns.values():
        if good.sum() == 0:
            continue
        p = np.column_stack([x[good] - ox, y[good] - oy])
        v = vals[np.ix_(layers, np.flatnonzero(good))].T
        tree = cKDTree(p)
        # cells farther than max_distance get no value: their search stops there (the
        # nearest point is the same below it; the bound a hair above keeps "≤ max_distance")
        dist, near = tree.query(q, distance_upper_bound=max_distance * (1 + 1e-9))
        near_enough = np.flatnonzero(dist <= max_distance)
        res = np.full((q.shape[0], len(layers)), np.nan)
        if good.sum() >= 3 and near_enough.size:
            try:
                # only where a cell keeps its value (a grid over the photo: ~half of it)
                res[near_enough] = LinearNDInterpolator(p, v)(q[near_enough]).reshape(
                    near_enough.size, len(layers))
            except Exception:  # collinear points (scipy's QhullError): no triangles
                pass
        # cells that contain a point (centre within half a cell diagonal) and lie outside
        # the triangulation: the nearest point's value
        hole = ~np.isfinite(res).all(axis=1) & (dist <= grid.step * math.sqrt(0.5))
        res[hole] = v[near[hole]]
        res[dist > max_distance] = np.nan
        if exact_at_points:
            r, c = grid.index(p[:, 0] + ox, p[:, 1] + oy)
            inside = (r >= 0) & (c >= 0) & (r < grid.shape[0]) & (c < grid.shape[1])
            cell = r[inside] * grid.shape[1] + c[inside]
            d2 = ((p[inside, 0] - q[cell, 0]) ** 2 + (p[inside, 1] - q[cell, 1]) ** 2)
            # per cell, the point nearest its centre: sort by distance, keep the first
            order = np.lexsort((d2, cell))
            first = np.ones(order.size, bool)
            first[1:] = cell[order][1:] != cell[order][:-1]
            pick = order[first]
            res[cell[pick]] = v[np.flatnonzero(inside)[pick]]
        for j, k in enumerate(layers):
            out[k] = res[:, j].reshape(grid.shape)
    return out


def sample_grid(raster: np.ndarray, grid: Grid, x, y, nodata=None) -> np.ndarray:
    """Values of ``raster`` (``(rows, cols)`` or ``(k, rows, cols)``) in the cells containing
    ``(x, y)``; NaN outside the grid or at ``nodata``."""
    arr = np.asarray(raster, np.float64)
    squeeze = arr.ndim == 2
    arr = arr[None] if squeeze else arr
    r, c = grid.index(x, y)
    inside = (r >= 0) & (c >= 0) & (r < grid.shape[0]) & (c < grid.shape[1])
    out = np.full((arr.shape[0], r.size), np.nan)
    out[:, inside] = arr[:, r[inside], c[inside]]
    if nodata is not None and np.isfinite(nodata):
        out[out == nodata] = np.nan
    return out[0] if squeeze else out
