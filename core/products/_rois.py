"""ROI products of a period: CSV tables, a GeoPackage (polygons with their statistics and the
mean-direction arrows, Fig. 16) and the PNG figures (curves with phases, monthly violins)."""

from __future__ import annotations

import csv
import os
import warnings
from pathlib import Path

import numpy as np

__all__ = ["roi_arrow_frame", "write_roi_products"]


def roi_arrow_frame(stats, crs, exaggeration: float = 1.0):
    """Mean-direction arrows: LineString Z from each ROI's node centroid ``x, y, z`` along its
    mean vector × ``exaggeration`` (site CRS, m); the statistics as attributes."""
    import geopandas as gpd
    from shapely.geometry import LineString

    P = stats[["x", "y", "z"]].to_numpy(np.float64)
    D = stats[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64) * (exaggeration / 1000.0)
    good = np.isfinite(P).all(axis=1) & np.isfinite(D).all(axis=1)
    geoms = [LineString([tuple(p), tuple(p + d)]) if g else None for p, d, g in zip(P, D, good)]
    data = _attributes(stats)
    data["exaggeration"] = float(exaggeration)
    return gpd.GeoDataFrame(data, geometry=geoms, crs=crs)


def _attributes(stats):
    import pandas as pd

    data = stats.drop(columns=[c for c in ("x", "y", "z") if c in stats.columns]).copy()
    for c in ("date_from", "date_to"):
        if c in data.columns:
            data[c] = pd.to_datetime(data[c], utc=True)
    return data.reset_index(drop=True)


def _write_csv(path: Path, header, rows) -> Path:
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
    os.replace(tmp, path)
    return path


def _fmt(v):
    import pandas as pd

    if isinstance(v, pd.Timestamp):
        return v.strftime("%Y-%m-%dT%H:%M:%SZ") if not pd.isna(v) else ""
    if isinstance(v, (float, np.floating)):
        return "" if not np.isfinite(v) else f"{float(v):.4f}"
    return v


def write_roi_products(out_dir, stats, rois, crs, id_field: str = "roi", curves=None,
                       fits=None, t0=None, distributions=None, exaggeration: float = 1.0,
                       prefix: str = "roi") -> dict:
    """Write the ROI products of one period into ``out_dir``.

    Parameters
    ----------
    stats : DataFrame
        :func:`~diphorm.core.analysis.roi_statistics` (with the centroids ``x, y, z``).
    rois : GeoDataFrame
        The ROI polygons (``id_field`` names them); written with their own CRS (None for
        image-space polygons).
    crs : str
        Site CRS of the arrows.
    curves, fits, t0 : optional
        ROI → :func:`~diphorm.core.analysis.roi_curve`; ROI → ``PiecewiseLinearFit`` in days
        since ``t0`` (UTC): the curve CSV, the phase CSV and the curve figure.
    distributions : dict, optional
        :func:`~diphorm.core.analysis.monthly_distributions`: the violin figure.

    Returns
    -------
    dict
        Name → path: ``stats_csv, gpkg`` and, when given the inputs, ``curves_csv, phases_csv,
        curves_png, violins_png``.
    """
    import pandas as pd

    from ..io.layers import write_gpkg
    from ._figures import plot_roi_curves, plot_violins

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {}
    cols = list(stats.columns)
    paths["stats_csv"] = _write_csv(out / f"{prefix}_stats.csv", cols,
                                    [[_fmt(v) for v in r] for r in stats.itertuples(index=False)])
    poly = rois[[id_field, rois.geometry.name]].rename(columns={id_field: "roi"})
    poly["roi"] = poly["roi"].astype(str)
    poly = poly.merge(_attributes(stats), on="roi", how="left")
    layers = {f"{prefix}_stats": poly, f"{prefix}_arrows": roi_arrow_frame(stats, crs,
                                                                            exaggeration)}
    with warnings.catch_warnings():  # image-space ROIs have no CRS, on purpose
        warnings.simplefilter("ignore", UserWarning)
        paths["gpkg"] = write_gpkg(out / f"{prefix}s.gpkg", layers)
    if curves:
        rows = []
        for roi, c in curves.items():
            for r in c.itertuples(index=False):
                rows.append([roi, _fmt(pd.Timestamp(r.time_utc)), r.n, _fmt(r.de_mm),
                             _fmt(r.dn_mm), _fmt(r.dz_mm), _fmt(r.mag_mm), _fmt(r.disp_mm)])
        paths["curves_csv"] = _write_csv(out / f"{prefix}_curves.csv",
                                         ["roi", "time_utc", "n", "de_mm", "dn_mm", "dz_mm",
                                          "mag_mm", "disp_mm"], rows)
        paths["curves_png"] = plot_roi_curves(out / f"{prefix}_curves.png", curves, fits, t0)
    if fits and t0 is not None:
        rows = []
        t0 = pd.Timestamp(t0)
        for roi, f in fits.items():
            for k, s in enumerate(f.segments(), start=1):
                rows.append([roi, k, _fmt(t0 + pd.to_timedelta(s["t_from"], unit="D")),
                             _fmt(t0 + pd.to_timedelta(s["t_to"], unit="D")),
                             _fmt(s["velocity_mm_d"]), _fmt(s["velocity_sigma_mm_d"])])
        paths["phases_csv"] = _write_csv(out / f"{prefix}_phases.csv",
                                         ["roi", "phase", "date_from", "date_to",
                                          "velocity_mm_d", "velocity_sigma_mm_d"], rows)
    if distributions:
        paths["violins_png"] = plot_violins(out / f"{prefix}_violins.png", distributions)
    return paths
