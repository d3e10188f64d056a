"""Vector layers: the one GeoPackage writer of the core, and the PointZ layer of projected nodes.

Every GeoPackage DIPHORM writes goes through :func:`write_gpkg` (or :func:`to_gpkg` for a
writer that manages its own temporary file): it asks GDAL for GeoPackage **1.2**
(``PRAGMA user_version = 10200``). GDAL ≥ 3.9 (the core environment's wheels) writes 1.4 by
default, which GDAL 3.6 — QGIS 3.22 on Debian 12 — opens with the warning "may only be
partially supported"; 1.2 is what GDAL 3.6 writes itself and reads cleanly.

Works with geopandas 0.12 + fiona (Debian 12) and geopandas 1.x + pyogrio: only
``GeoDataFrame.to_file(..., driver="GPKG", layer=...)`` and ``geopandas.read_file`` are used.
Nodes without a 3D position (status ``no_depth``…) keep their row with an empty geometry.
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = [
    "GPKG_VERSION",
    "GPKG_USER_VERSION",
    "NODES3D_LAYER",
    "gpkg_user_version",
    "read_nodes3d_gpkg",
    "to_gpkg",
    "write_gpkg",
    "write_nodes3d_gpkg",
]

NODES3D_LAYER = "nodes3d"
#: GeoPackage version asked of GDAL (dataset creation option ``VERSION``).
GPKG_VERSION = "1.2"
#: ``PRAGMA user_version`` of a GeoPackage 1.2 file.
GPKG_USER_VERSION = 10200


def to_gpkg(frame, path, layer: str) -> None:
    """Write one GeoDataFrame as ``layer`` of the GeoPackage ``path`` (GeoPackage 1.2).

    Other layers of an existing file are kept (a layer of the same name is replaced), so
    several calls build a multi-layer file. No temporary file: see :func:`write_gpkg`.
    """
    frame.to_file(path, driver="GPKG", layer=layer, VERSION=GPKG_VERSION)


def gpkg_user_version(path) -> int:
    """``PRAGMA user_version`` of a GeoPackage (10200 for 1.2, 10400 for 1.4)."""
    con = sqlite3.connect(f"file:{Path(path)}?mode=ro", uri=True)
    try:
        return int(con.execute("PRAGMA user_version").fetchone()[0])
    finally:
        con.close()


def write_gpkg(path, layers: dict) -> Path:
    """Write GeoDataFrames as the layers of one GeoPackage 1.2, atomically.

    Parameters
    ----------
    path : str or Path
        Target file; replaced as a whole (written under a temporary name, then renamed).
    layers : dict
        Layer name → GeoDataFrame (in insertion order).

    Returns
    -------
    Path
        The path written.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.stem}.tmp{os.getpid()}.gpkg")
    if tmp.exists():
        tmp.unlink()
    try:
        for name, gdf in layers.items():
            to_gpkg(gdf, tmp, name)
        tmp.replace(p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return p


def write_nodes3d_gpkg(path, nodes3d, crs: str | None = None, layer: str = NODES3D_LAYER) -> Path:
    """Write :class:`~diphorm.core.projection.Nodes3D` as a PointZ layer (E, N, H) in ``crs``.

    Attributes: ``x, y, u, v, ncc, sigma, status, E, N, H, de_mm, dn_mm, dz_mm, dh_mm, mag_mm,
    azimuth_deg, plunge_deg, theta_deg, gsd_m, sigma_mm``; E, N, H are float64.
    """
    import geopandas as gpd
    import pandas as pd
    from shapely.geometry import Point

    crs = crs or nodes3d.crs
    if crs is None:
        raise InputError("the projected nodes have no CRS: give the site's CRS")
    cols = nodes3d.columns()
    df = pd.DataFrame({k: (np.asarray(v).astype(str) if k == "status"
                           else np.asarray(v, dtype=np.float64)) for k, v in cols.items()})
    E, N, H = (np.asarray(cols[k], dtype=np.float64) for k in ("E", "N", "H"))
    good = np.isfinite(E) & np.isfinite(N) & np.isfinite(H)
    geoms = [Point(e, n, h) if g else None for e, n, h, g in zip(E, N, H, good)]
    gdf = gpd.GeoDataFrame(df, geometry=geoms, crs=crs)
    return write_gpkg(path, {layer: gdf})


def read_nodes3d_gpkg(path, layer: str = NODES3D_LAYER):
    """Read the layer back as a GeoDataFrame."""
    import geopandas as gpd

    p = Path(path)
    if not p.is_file():
        raise InputError(f"node layer not found: {p}")
    return gpd.read_file(p, layer=layer)
