"""IDW of the RTS target displacements on the DIPHORM raster's grid, and the difference raster
(paper Fig. 9: the targets' interpolated displacement beside DIPHORM's)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["diphorm_measure", "write_idw_comparison"]


def diphorm_measure(map_bands: np.ndarray, direction: tuple | None = None) -> np.ndarray:
    """The compared quantity from the map-view bands (``(6, rows, cols)``, :data:`MAP_BANDS`):
    the magnitude band, or ``dE, dN, dZ`` projected on ``direction = (azimuth, inclination)``."""
    from ..analysis import direction_vector

    b = np.asarray(map_bands, np.float64)
    if direction is None:
        return b[4]
    u = direction_vector(*direction)
    return u[0] * b[0] + u[1] * b[1] + u[2] * b[2]


def write_idw_comparison(out_dir, map_bands: np.ndarray, grid, target_values, crs,
                         direction: tuple | None = None, power: float = 2.0,
                         radius: float | None = None, prefix: str = "rts") -> dict:
    """IDW of the targets' values onto ``grid`` and DIPHORM − IDW, as GeoTIFFs.

    Parameters
    ----------
    map_bands : (6, rows, cols)
        The period's map-view bands on ``grid`` (NaN = no value).
    grid : Grid
        Their grid (:func:`~diphorm.core.products.write_map_raster` returns it).
    target_values : DataFrame
        :func:`~diphorm.core.analysis.target_period_values` over the same period.
    direction, power, radius :
        As in :func:`~diphorm.core.analysis.idw_grid` / the comparison.

    Returns
    -------
    dict
        ``idw_tif, diff_tif`` paths and ``statistics`` of the difference (mm) where both exist.
    """
    from ..analysis import difference_statistics, idw_grid
    from ._maps import write_cog

    out = Path(out_dir)
    idw = idw_grid(target_values["x"], target_values["y"], target_values["value_mm"], grid,
                   power=power, radius=radius)
    ours = diphorm_measure(map_bands, direction)
    diff = np.where(np.isfinite(ours) & np.isfinite(idw), ours - idw, np.nan)
    what = "magnitude" if direction is None else (f"component along azimuth {direction[0]}°, "
                                                  f"inclination {direction[1]}°")
    tags = {"quantity": what, "idw_power": power,
            "idw_radius_m": "all" if radius is None else radius}
    p1 = write_cog(out / f"{prefix}_idw.tif", idw, grid.geotransform, crs,
                   descriptions=["rts_idw_mm"], tags=tags)
    p2 = write_cog(out / f"{prefix}_idw_difference.tif", diff, grid.geotransform, crs,
                   descriptions=["diphorm_minus_rts_idw_mm"], tags=tags)
    return {"idw_tif": p1, "diff_tif": p2, "statistics": difference_statistics(ours, idw)}
