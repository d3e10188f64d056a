"""Map-view GeoTIFF of a period's displacement (paper §4, Fig. 9/12 in map view).

Six float32 bands, in mm and mm/day, on a grid aligned with the reference DEM (same cell lines,
a cell of ``factor`` DEM cells) so the raster stacks with it in QGIS; site CRS; nodata
:data:`NODATA`; a Cloud-Optimised GeoTIFF (tiled, deflate) written with GDAL's COG driver.
Values are the node values linearly interpolated on their triangulation, only where a node lies
within ``max_distance_m`` (never extrapolated).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError
from ._grid import Grid, aligned_grid, grid_from_raster, interpolate_to_grid

__all__ = ["MAP_BANDS", "NODATA", "map_view_arrays", "write_cog", "write_map_raster"]

#: (column of the period table, band description) of the map-view raster, in band order.
MAP_BANDS = (
    ("de_mm", "dE_mm"),
    ("dn_mm", "dN_mm"),
    ("dz_mm", "dZ_mm"),
    ("dh_mm", "horizontal_mm"),
    ("mag_mm", "magnitude_mm"),
    ("vel_mm_d", "velocity_mm_d"),
)
#: Nodata value of every product raster.
NODATA = -9999.0


def write_cog(path, data: np.ndarray, geotransform: Sequence[float], crs, nodata: float = NODATA,
              descriptions: Sequence[str] | None = None, tags: dict | None = None) -> Path:
    """Write ``(B, H, W)`` float data as a Cloud-Optimised GeoTIFF (deflate, 256-px tiles).

    NaN becomes ``nodata``. Written under a temporary name and renamed.
    """
    import rasterio
    import rasterio.shutil
    from rasterio.io import MemoryFile
    from rasterio.transform import Affine

    arr = np.asarray(data, dtype=np.float32)
    if arr.ndim == 2:
        arr = arr[None]
    arr = np.where(np.isfinite(arr), arr, np.float32(nodata)).astype(np.float32)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    profile = dict(driver="GTiff", width=arr.shape[2], height=arr.shape[1], count=arr.shape[0],
                   dtype="float32", transform=Affine.from_gdal(*geotransform), nodata=nodata)
    if crs is not None:
        profile["crs"] = crs
    try:
        with MemoryFile() as mem:
            with mem.open(**profile) as dst:
                dst.write(arr)
                for i, d in enumerate(descriptions or (), start=1):
                    dst.set_band_description(i, d)
                if tags:
                    dst.update_tags(**{k: str(v) for k, v in tags.items()})
            with mem.open() as src:
                rasterio.shutil.copy(src, tmp, driver="COG", COMPRESS="DEFLATE", BLOCKSIZE=256,
                                     PREDICTOR="YES", OVERVIEWS="AUTO")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def map_view_arrays(period, grid: Grid, max_distance_m: float) -> np.ndarray:
    """The six bands of :data:`MAP_BANDS` on ``grid`` → ``(6, rows, cols)`` float64 (NaN = none).

    ``period`` has node map coordinates ``x, y`` (m) and the columns of :data:`MAP_BANDS`
    (a :func:`~diphorm.core.analysis.period_displacement` table merged with the node positions).
    """
    cols = [c for c, _ in MAP_BANDS]
    missing = [c for c in ["x", "y"] + cols if c not in period.columns]
    if missing:
        raise ValueError(f"period table lacks column(s) {', '.join(missing)}")
    vals = period[cols].to_numpy(np.float64).T
    return interpolate_to_grid(period["x"].to_numpy(np.float64), period["y"].to_numpy(np.float64),
                               vals, grid, max_distance_m)


def write_map_raster(path, period, dem, crs, max_distance_m: float, factor: int = 1,
                     crop: bool = True, tags: dict | None = None) -> tuple[Path, Grid]:
    """Write the map-view GeoTIFF of one period.

    Parameters
    ----------
    path : str or Path
        Target ``.tif``.
    period : DataFrame
        One row per node: ``x, y`` (site CRS, m) and ``de_mm, dn_mm, dz_mm, dh_mm, mag_mm,
        vel_mm_d`` (:func:`~diphorm.core.analysis.period_displacement` merged with the node
        positions); rows with NaN values (rejected nodes) are ignored.
    dem : str, Path or Grid
        The reference DEM (GeoTIFF) or its grid: the raster's cells lie on its cell lines.
    crs : str
        Site CRS written into the file.
    max_distance_m : float
        Largest distance from a cell centre to the nearest node with a value (m).
    factor : int
        Cell size in DEM cells (1 = the DEM's resolution).
    crop : bool
        Cover only the nodes' extent plus ``max_distance_m`` (on the DEM's lines) instead of
        the whole DEM.
    tags : dict, optional
        Extra GeoTIFF metadata (period dates…); ``units`` and ``max_distance_m`` are added.

    Returns
    -------
    (Path, Grid)
    """
    if crs is None:
        raise InputError("a map-view raster needs the site CRS")
    dem_grid = dem if isinstance(dem, Grid) else grid_from_raster(dem)
    bounds = None
    if crop:
        ok = np.isfinite(period[["x", "y"]].to_numpy(np.float64)).all(axis=1)
        if not ok.any():
            raise InputError("no node has a map position: nothing to rasterise")
        xy = period.loc[ok, ["x", "y"]].to_numpy(np.float64)
        d = float(max_distance_m)
        bounds = (xy[:, 0].min() - d, xy[:, 1].min() - d, xy[:, 0].max() + d,
                  xy[:, 1].max() + d)
    grid = aligned_grid(dem_grid, factor, bounds)
    bands = map_view_arrays(period, grid, max_distance_m)
    meta = {"units": "mm (bands 1-5), mm/day (band 6)", "max_distance_m": max_distance_m,
            "software": "DIPHORM"}
    meta.update(tags or {})
    out = write_cog(path, bands, grid.geotransform, crs, NODATA,
                    [d for _, d in MAP_BANDS], meta)
    return out, grid


def write_map_style(path, vmax_mm: float) -> Path:
    """``<raster>.qml`` beside a map-view GeoTIFF: band 5 (magnitude, mm) in a colour ramp
    from 0 to ``vmax_mm`` (QGIS loads it as the layer's default style instead of showing the
    first three bands as RGB). The ramp's stops scale from the shipped style's 0–1000 mm."""
    import re

    from ._vectors import STYLES_DIR

    src = STYLES_DIR / "map_magnitude.qml"
    if not src.is_file():
        return None
    vmax = float(vmax_mm) if vmax_mm and vmax_mm > 0 else 1000.0
    text = src.read_text(encoding="utf-8")

    def scale(m):
        v = float(m.group(2)) * vmax / 1000.0
        return f'{m.group(1)}="{v:.6g}"'

    text = re.sub(r'(classificationMax|maximumValue)="([0-9.eE+-]+)"', scale, text)

    def item(m):
        line = re.sub(r'(value)="([0-9.eE+-]+)"', scale, m.group(0))
        v = float(re.search(r'value="([0-9.eE+-]+)"', line).group(1))
        return re.sub(r'label="[^"]*"', f'label="{v:.0f} mm"', line)

    text = re.sub(r"<item [^>]*/>", item, text)
    out = Path(path).with_suffix(".qml")
    out.write_text(text, encoding="utf-8")
    return out

