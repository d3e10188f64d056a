"""GeoPackage layers of the displacement: arrows of a period and the node time series.

Arrows (paper Fig. 9/16): a LineString Z per node from its position on the reference surface
``(x, y, z)`` to ``(x, y, z) + exaggeration · (de, dn, dz) / 1000`` (site CRS, m), with the
period's attributes. The node time series: a PointZ per node and date with a DateTime field
``time_utc`` for the QGIS temporal controller. Both are GeoPackage 1.2 files
(:func:`~diphorm.core.io.layers.write_gpkg`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = [
    "ARROW_FIELDS",
    "STYLES_DIR",
    "SERIES_FIELDS",
    "arrow_frame",
    "node_series_frame",
    "write_arrows",
    "write_node_series",
]

#: Attributes of the arrow layer, in order.
ARROW_FIELDS = ("node_id", "camera", "date_from", "date_to", "de_mm", "dn_mm", "dz_mm",
                "mag_mm", "vel_mm_d", "ncc", "theta_deg", "gsd_m", "sigma_mm", "status",
                "exaggeration")
#: Attributes of the node time-series layer, in order.
SERIES_FIELDS = ("node_id", "camera", "time_utc", "de_mm", "dn_mm", "dz_mm", "mag_mm",
                 "sigma_mm", "vel_mm_d", "ncc", "theta_deg", "gsd_m", "status", "interpolated",
                 "epoch")


def _with_positions(table, nodes):
    from ..analysis import as_nodes_frame

    pos = as_nodes_frame(nodes)[["node_id", "x", "y", "z"]]
    # a table already merged with positions: the given positions win
    table = table.drop(columns=[c for c in ("x", "y", "z") if c in table.columns])
    out = table.merge(pos, on="node_id", how="left", validate="many_to_one")
    if out["x"].isna().all() and len(out):
        raise InputError("no node of the table has a position: check the node ids")
    return out


def _utc_column(values):
    import pandas as pd

    # tz-aware datetimes become GeoPackage DateTime fields (UTC) with fiona and pyogrio
    return pd.to_datetime(values, utc=True)


def arrow_frame(period, nodes, crs, exaggeration: float = 1.0):
    """Arrows of one period → GeoDataFrame (LineString Z, ``crs``).

    Parameters
    ----------
    period : DataFrame
        :func:`~diphorm.core.analysis.period_displacement` (one row per node).
    nodes : DataFrame or dict
        Node positions ``node_id, x, y, z`` (site CRS, m).
    crs : str
        Site CRS.
    exaggeration : float
        Arrow length per unit of displacement (1 = true length; 1000 draws 1 mm as 1 m).

    Nodes without a value (rejected, NaN) or without a position keep their row with an empty
    geometry and their status.
    """
    import geopandas as gpd
    from shapely.geometry import LineString

    if not exaggeration > 0:
        raise ValueError(f"exaggeration must be > 0, got {exaggeration}")
    t = _with_positions(period, nodes)
    P = t[["x", "y", "z"]].to_numpy(np.float64)
    D = t[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64) * (exaggeration / 1000.0)
    good = np.isfinite(P).all(axis=1) & np.isfinite(D).all(axis=1)
    geoms = [LineString([tuple(p), tuple(p + d)]) if g else None
             for p, d, g in zip(P, D, good)]
    data = {}
    for f in ARROW_FIELDS:
        if f == "exaggeration":
            data[f] = np.full(len(t), float(exaggeration))
        elif f in ("date_from", "date_to"):
            data[f] = _utc_column(t[f])
        else:
            data[f] = t[f].to_numpy()
    return gpd.GeoDataFrame(data, geometry=geoms, crs=crs)


def node_series_frame(series, nodes, crs):
    """The node time series → GeoDataFrame (PointZ at the node's reference position, ``crs``),
    one row per node, camera and date; ``time_utc`` is a DateTime field."""
    import geopandas as gpd

    from ..analysis import as_series_frame

    t = _with_positions(as_series_frame(series), nodes)
    P = t[["x", "y", "z"]].to_numpy(np.float64)
    good = np.isfinite(P).all(axis=1)
    # the points made at once (one row per node and date: ~44 000 per date at 18 MP)
    geoms = gpd.points_from_xy(P[:, 0], P[:, 1], P[:, 2])
    geoms[~good] = None
    data = {f: (_utc_column(t[f]) if f == "time_utc" else
                t[f].astype(np.int32).to_numpy() if f == "interpolated" else t[f].to_numpy())
            for f in SERIES_FIELDS}
    return gpd.GeoDataFrame(data, geometry=geoms, crs=crs)


#: QML styles shipped with the plugin (diphorm_qgis/styles): graduated by ``mag_mm``; arrows
#: drawn with QgsArrowSymbolLayer; the node series with its temporal properties on time_utc.
STYLES_DIR = Path(__file__).resolve().parents[2] / "diphorm_qgis" / "styles"


def _copy_style(path: Path, name: str) -> None:
    """``<file>.qml`` next to the GeoPackage: QGIS loads it as the layer's default style."""
    import shutil

    src = STYLES_DIR / name
    if src.is_file():
        shutil.copyfile(src, path.with_suffix(".qml"))


def write_arrows(path, period, nodes, crs, exaggeration: float = 1.0,
                 layer: str = "arrows", style: bool = True) -> Path:
    """Write :func:`arrow_frame` as a GeoPackage layer (the file is replaced); with ``style``
    also ``<name>.qml`` beside it (arrows graduated by magnitude)."""
    from ..io.layers import write_gpkg

    out = write_gpkg(path, {layer: arrow_frame(period, nodes, crs, exaggeration)})
    if style:
        _copy_style(out, "arrows.qml")
    return out


def write_node_series(path, series, nodes, crs, layer: str = "node_series",
                      style: bool = True) -> Path:
    """Write :func:`node_series_frame` as a GeoPackage layer (the file is replaced); with
    ``style`` also ``<name>.qml`` beside it (temporal controller on ``time_utc``)."""
    from ..io.layers import write_gpkg

    out = write_gpkg(path, {layer: node_series_frame(series, nodes, crs)})
    if style:
        _copy_style(out, "node_series.qml")
    return out
