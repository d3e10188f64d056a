"""Figures of the record (matplotlib, Agg; no pyplot state): the map view of a period with
arrows (Fig. 16), ROI curves with their phases (Fig. 17), monthly violins (Fig. 18), the RTS
comparison (Fig. 14). Each function writes one PNG (or PDF/SVG by extension) and returns its
path."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["new_figure", "plot_map", "plot_roi_curves", "plot_rts_comparison", "plot_violins",
           "save_figure"]


def new_figure(width_in: float = 8.0, height_in: float = 4.5, layout: str | None = "constrained"):
    """A matplotlib Figure with an Agg canvas (safe in threads, servers and QGIS)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=110, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path) -> Path:
    """Write ``fig`` to ``path`` (format from the extension), atomically."""
    import os

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        fig.savefig(tmp, format=path.suffix.lstrip(".").lower() or "png", bbox_inches="tight")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _dates(times):
    import pandas as pd

    return pd.DatetimeIndex(pd.to_datetime(times, utc=True)).tz_convert(None).to_pydatetime()


def plot_map(path, magnitude_mm: np.ndarray, grid, period=None, rois=None,
             id_field: str = "id", max_arrows: int = 300,
             title: str = "Displacement over the period (map view)"):
    """The period's displacement magnitude on the map raster's grid, the horizontal
    displacement of the nodes as arrows and the ROI outlines (Fig. 16).

    Parameters
    ----------
    magnitude_mm : (rows, cols) float
        Magnitude band (mm, NaN = no value) on ``grid`` (site CRS, north up).
    period : DataFrame, optional
        Nodes ``x, y`` (m) with ``de_mm, dn_mm``: arrows of at most ``max_arrows`` nodes
        (evenly thinned), length in proportion to the horizontal displacement.
    rois : GeoDataFrame, optional
        ROI polygons in the site CRS, labelled with ``id_field``.
    """
    fig = new_figure(8.0, 6.0)
    ax = fig.add_subplot(1, 1, 1)
    x0, s, _, y0, _, _ = grid.geotransform
    rows, cols = grid.shape
    extent = (x0, x0 + s * cols, y0 - s * rows, y0)
    m = np.ma.masked_invalid(np.asarray(magnitude_mm, np.float64))
    top = float(np.nanpercentile(m.compressed(), 98)) if m.count() else 1.0
    im = ax.imshow(m, extent=extent, origin="upper", cmap="viridis", vmin=0.0,
                   vmax=max(top, 1e-3), interpolation="nearest")
    fig.colorbar(im, ax=ax, shrink=0.8, label="displacement magnitude (mm)")
    if period is not None and len(period):
        p = period[np.isfinite(period[["x", "y", "de_mm", "dn_mm"]].to_numpy(float)).all(1)]
        if len(p) > max_arrows:
            p = p.iloc[np.linspace(0, len(p) - 1, max_arrows).astype(int)]
        if len(p):
            ax.quiver(p["x"], p["y"], p["de_mm"], p["dn_mm"], color="white",
                      edgecolor="black", linewidth=0.3, width=0.003, zorder=3)
    if rois is not None:
        for _, r in rois.iterrows():
            geom = r.geometry
            for g in getattr(geom, "geoms", [geom]):
                xs, ys = g.exterior.xy
                ax.plot(xs, ys, color="#d62728", linewidth=0.9, zorder=4)
            c = geom.representative_point()
            ax.annotate(str(r[id_field]), (c.x, c.y), color="#d62728", fontsize=8,
                        ha="center", zorder=5)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("E (m)")
    ax.set_ylabel("N (m)")
    ax.ticklabel_format(useOffset=False, style="plain")
    ax.set_title(title)
    return save_figure(fig, path)


def plot_roi_curves(path, curves: dict, fits: dict | None = None, t0=None,
                    column: str = "disp_mm", title: str = "Cumulative displacement of the ROIs"):
    """Cumulative ROI curves with their piecewise-linear fits and phase velocities (Fig. 17).

    Parameters
    ----------
    curves : dict
        ROI → :func:`~diphorm.core.analysis.roi_curve` table.
    fits : dict, optional
        ROI → :class:`~diphorm.core.analysis.PiecewiseLinearFit` in days since ``t0``.
    t0 : datetime, optional
        Time origin of the fits (UTC).
    """
    import pandas as pd

    fig = new_figure(9, 5)
    ax = fig.add_subplot(1, 1, 1)
    colours = [f"C{i}" for i in range(10)]
    for i, (roi, c) in enumerate(curves.items()):
        col = colours[i % 10]
        ax.plot(_dates(c["time_utc"]), c[column], ".", ms=3, color=col, label=str(roi))
        fit = (fits or {}).get(roi)
        if fit is not None and t0 is not None:
            edges = np.concatenate([[fit.t_start], fit.breakpoints, [fit.t_end]])
            tt = pd.Timestamp(t0) + pd.to_timedelta(edges, unit="D")
            ax.plot(_dates(tt), fit.predict(edges), "-", color=col, lw=1.5)
            for a, b, v in zip(edges[:-1], edges[1:], fit.velocities):
                mid = pd.Timestamp(t0) + pd.to_timedelta(0.5 * (a + b), unit="D")
                ax.annotate(f"{v:.2f} mm/d", (_dates([mid])[0], fit.predict([0.5 * (a + b)])[0]),
                            textcoords="offset points", xytext=(0, 6), ha="center",
                            fontsize=7, color=col)
    ax.set_ylabel("cumulative displacement (mm)" if column == "disp_mm" else column)
    ax.set_xlabel("date (UTC)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    for lab in ax.get_xticklabels():   # (autofmt_xdate clashes with the constrained layout)
        lab.set_rotation(30)
        lab.set_horizontalalignment("right")
    return save_figure(fig, path)


def plot_violins(path, distributions: dict, unit: str = "mm",
                 title: str = "Monthly displacement of the nodes in each ROI"):
    """Violin plots of the monthly node values per ROI (Fig. 18): one panel per ROI."""
    rois = [r for r, months in distributions.items() if any(v.size > 1 for _, v in months)]
    n = max(1, len(rois))
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig = new_figure(4.0 * cols, 3.2 * rows)
    for i, roi in enumerate(rois):
        ax = fig.add_subplot(rows, cols, i + 1)
        months = [(m, v) for m, v in distributions[roi] if v.size > 1]
        ax.violinplot([v for _, v in months], showmedians=True)
        ax.set_xticks(np.arange(1, len(months) + 1))
        ax.set_xticklabels([m for m, _ in months], rotation=45, fontsize=7)
        ax.set_title(str(roi), fontsize=9)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)


def plot_rts_comparison(path, pairs, metrics: dict, unit: str = "mm",
                        title: str = "DIPHORM against the total station"):
    """Fig. 14: per target, the RTS and DIPHORM displacement over time, and a scatter plot.

    ``pairs``: :func:`~diphorm.core.analysis.compare_with_targets` pairs table
    (``target_id, time_utc, rts_mm, diphorm_mm``); ``metrics``: its per-target dict.
    """
    ids = list(dict.fromkeys(pairs["target_id"]))
    n = max(1, len(ids))
    cols = min(4, n)
    rows = int(np.ceil(n / cols)) + 1
    fig = new_figure(3.4 * cols, 2.6 * rows)
    gs = fig.add_gridspec(rows, cols)
    for i, tid in enumerate(ids):
        ax = fig.add_subplot(gs[i // cols, i % cols])
        g = pairs[pairs["target_id"] == tid]
        d = _dates(g["time_utc"])
        ax.plot(d, g["rts_mm"], "-", color="k", lw=1.2, label="RTS")
        ax.plot(d, g["diphorm_mm"], "o", ms=2.5, color="C3", label="DIPHORM")
        m = metrics.get(tid, {})
        rmse = m.get("rmse_mm")
        ax.set_title(f"{tid}  RMSE {rmse if rmse is not None else np.nan:.1f} {unit}",
                     fontsize=8)
        ax.tick_params(labelsize=6)
        for lab in ax.get_xticklabels():
            lab.set_rotation(30)
        if i == 0:
            ax.legend(fontsize=6)
    ax = fig.add_subplot(gs[rows - 1, :])
    ax.plot(pairs["rts_mm"], pairs["diphorm_mm"], ".", ms=3, color="C0")
    both = np.concatenate([pairs["rts_mm"], pairs["diphorm_mm"]]) if len(pairs) else [0, 1]
    lo, hi = float(np.nanmin(both)), float(np.nanmax(both))
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
    ax.set_xlabel(f"RTS ({unit})")
    ax.set_ylabel(f"DIPHORM ({unit})")
    o = {k: (np.nan if v is None else v) for k, v in metrics.get("overall", {}).items()}
    ax.set_title(f"all targets: RMSE {o.get('rmse_mm', np.nan):.2f} {unit}, bias "
                 f"{o.get('bias_mm', np.nan):+.2f} {unit}, r {o.get('r', np.nan):.3f}, "
                 f"n {o.get('n', 0)}", fontsize=9)
    ax.grid(alpha=0.3)
    fig.suptitle(title)
    return save_figure(fig, path)
