"""``diphorm export``: the products of a site's record, from its store (paper §4, §5).

For each camera with a series and the period asked (the whole record by default):

* ``raster`` — the map-view GeoTIFF (dE, dN, dZ, horizontal, magnitude in mm, velocity in
  mm/day) on the reference DEM's grid, values only near measured nodes; and the image-view
  raster and contours over the photo (Fig. 12);
* ``arrows`` — the arrow layer of the period (GeoPackage, site CRS);
* ``series`` — the node time-series layer (PointZ per node and date, DateTime field) for the
  QGIS temporal controller;
* ``rois`` — per ROI the period statistics, the cumulative curve with its piecewise-linear
  phases, monthly violins (CSV, GeoPackage, PNG);
* ``compare`` — the comparison with the RTS targets of the site (``[targets]``);
* ``report`` — HTML + PDF for the authorities with the figures, tables, gaps and method.

Files go to ``OUT/<camera>/<YYYYMMDD>_<YYYYMMDD>/`` (default ``SITE/products``; the period's
first and last dates in the names too), each written to a temporary name and renamed by its
writer.
"""

from __future__ import annotations

import datetime as dt
import logging
import time
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["EXPORTS", "export_site"]

EXPORTS = ("raster", "arrows", "series", "rois", "compare", "report")
#: The order this process makes them in: first those that give the helper process its figures
#: (the node series feeds none), the report last (it shows the rest).
_ORDER = ("raster", "arrows", "rois", "compare", "series", "report")

log = logging.getLogger("diphorm.run")


def _frames(store, camera):
    """A camera's series and its nodes (on each node's current surface epoch) as frames."""
    return _series_frame(store, camera), _node_frame(store, camera)


def _series_frame(store, camera, node_ids=None):
    """The series of a camera (of the nodes ``node_ids`` only, when given) as a frame."""
    from ._series_source import _store_frame

    return _store_frame(store, camera, node_ids)


def _node_frame(store, camera, current=None):
    """A camera's nodes on the surface epoch of their last series date (``current``:
    ``{node_id: epoch}``, read from the store when not given): ``x, y, z, col, row,
    theta_deg, gsd_m, node_id``."""
    import pandas as pd

    from ..store import _monitoring as ms

    if current is None:
        current = ms.last_epoch_of_nodes(store, camera)
    names = ("x", "y", "z", "col", "row", "theta_deg", "gsd_m")
    ids = np.array(sorted(current), dtype=np.int64)
    if ids.size == 0:
        return pd.DataFrame()
    epochs = np.array([current[int(n)] for n in ids], dtype=object)
    cols = {k: np.full(ids.size, np.nan) for k in names}
    keep = np.zeros(ids.size, bool)
    for epoch in dict.fromkeys(epochs.tolist()):
        t = ms.node_table(store, camera, epoch)
        # a node without a row on that epoch is left out
        sel = (epochs == epoch) & (ids < len(t["node_id"]))
        for k in names:
            cols[k][sel] = t[k][ids[sel]]
        keep |= sel
    return pd.DataFrame({**{k: cols[k][keep] for k in names}, "node_id": ids[keep]})


def _with_node_positions(period, nodes):
    """A period table merged with the nodes' positions (``x, y, z, col, row``)."""
    keep = [c for c in ("node_id", "x", "y", "z", "col", "row") if c in nodes.columns]
    return period.merge(nodes[keep], on="node_id", how="left")


def export_site(site, store, out_dir=None, what=EXPORTS, date_from=None, date_to=None,
                camera: str | None = None, progress=None, processes: int = 1) -> dict:
    """Write the products of the record; returns ``{camera: {product: path or paths}}``.

    ``date_from`` / ``date_to``: local days (``datetime.date``) bounding the period; default the
    whole record. ``processes``: 2 has a helper process draw the figures and write the layers
    and rasters that need no store while this one reads it (:mod:`._parts`); 1 (QGIS) does
    everything here. The files are the same.
    """
    from ..store import _monitoring as ms
    from ._parts import PartRunner

    unknown = sorted(set(what) - set(EXPORTS))
    if unknown:
        raise InputError(f"unknown product(s) {', '.join(unknown)}: choose from "
                         f"{', '.join(EXPORTS)}")
    cams = [camera] if camera else ms.cameras_with_series(store)
    if not cams:
        raise InputError(f"the store of {site.root} has no series yet: run `diphorm run` "
                         "first")
    out_root = Path(out_dir) if out_dir else Path(site.root) / "products"
    steps = max(1, len(cams) * len(what))
    done = 0

    def tick():
        nonlocal done
        done += 1
        if progress is not None:
            progress(100.0 * done / steps)

    # (the node series alone has no part: no helper for it)
    with PartRunner(processes if set(what) - {"series"} else 1) as runner:
        return _export_cameras(site, store, cams, what, out_root, date_from, date_to, tick,
                               runner)


def _export_cameras(site, store, cams, what, out_root, date_from, date_to, tick,
                    runner) -> dict:
    """The products of each camera of ``cams``, their parts through ``runner``."""
    import pandas as pd

    from ._series_source import SeriesSource

    results = {}
    for cam in cams:
        started, cpu_started = time.perf_counter(), time.process_time()
        src = SeriesSource(site, store, cam)
        if src.empty:
            continue
        nodes = _node_frame(store, cam, src.current_epochs())
        t_first, t_last = pd.Timestamp(src.times[0]), pd.Timestamp(src.times[-1])
        t_from = _bound(date_from, False, site.tz) or t_first
        t_to = _bound(date_to, True, site.tz) or t_last
        if t_to <= t_from:
            raise InputError(f"the period {t_from} → {t_to} is empty: check --from/--to")
        # the rows in the period of some nodes (all when None): what a product reads
        def sub(node_ids=None, src=src, t_from=t_from, t_to=t_to):
            return src.frame(node_ids, t_from, t_to)

        tag = f"{t_from.tz_convert(site.timezone):%Y%m%d}_{t_to.tz_convert(site.timezone):%Y%m%d}"
        odir = out_root / cam / tag
        odir.mkdir(parents=True, exist_ok=True)
        res: dict = {"folder": str(odir)}
        from ..analysis import period_displacement

        # writers that merge positions
        period = period_displacement(src.period_rows(t_from, t_to), t_from, t_to)
        period_xy = _with_node_positions(period, nodes)        # …and those that take them
        cam_entry = site.camera(cam)
        gsd = float(np.nanmedian(nodes["gsd_m"])) if len(nodes) else 1.0
        spacing_px = float(site.dic.get("spacing", 40))
        spacing_m = spacing_px * gsd
        # the ROI polygons (and their id field), read once for the ROI products and the map
        rois = read_rois(site) if site.rois and {"raster", "rois", "compare"} & set(what) \
            else None
        seconds = {"read": time.perf_counter() - started}
        log.debug("products of %s: series read from %s", cam,
                  "the run's cache" if src.from_cache else "the store")
        for item in [w for w in _ORDER if w in what]:
            t_item = time.perf_counter()
            if item == "raster":
                res.update(_rasters(runner, site, cam_entry, period_xy, odir, tag, t_to,
                                    spacing_px, spacing_m, rois))
            elif item == "arrows":
                runner.submit("arrows", _arrows, period, nodes, site.crs, spacing_m, odir, tag)
            elif item == "series":
                from ..products import write_node_series

                res["series"] = str(write_node_series(odir / f"node_series_{tag}.gpkg", sub(),
                                                      nodes, site.crs))
            elif item == "rois" and site.rois:
                t0 = next(t for t in src.times if t >= t_from)   # the period's first date
                _rois(runner, site, sub, nodes, period, odir, tag, rois, t0)
            elif item == "compare" and site.targets:
                if "map_raster" not in res:       # the IDW goes on the map raster's grid
                    res.update(_map_raster(runner, site, cam_entry, period_xy, odir, tag,
                                           t_to, spacing_m, rois))
                res.update(_compare(runner, site, sub, nodes, odir, tag, spacing_m,
                                    res.get("map_raster"), t_from, t_to))
            elif item == "report":       # drawn once the figures are (a part after them)
                _report(runner, site, store, cam, res, odir, tag, t_from, t_to)
            seconds[item] = time.perf_counter() - t_item
            tick()
        t_wait = time.perf_counter()
        res.update(runner.finish())     # every part: only then are the products written
        seconds["finish"] = time.perf_counter() - t_wait
        log.info("products of %s in %.1f s (%.1f CPU-s here): %s; parts: %s", cam,
                 time.perf_counter() - started, time.process_time() - cpu_started,
                 ", ".join(f"{k} {v:.2f}" for k, v in seconds.items()), runner.timings())
        results[cam] = res
    return results


def _bound(day, end: bool, tz):
    """A local day → the UTC timestamp of its start (or its last second)."""
    import pandas as pd

    if day is None:
        return None
    t = dt.datetime.combine(day, dt.time(23, 59, 59) if end else dt.time(0), tz)
    return pd.Timestamp(t).tz_convert("UTC")


def _map_raster(runner, site, cam, period, odir, tag, t_to, spacing_m, rois=None) -> dict:
    """The period's map-view GeoTIFF on the DEM of the surface valid at its end (none when
    that surface has no DEM), with its QML style; its figure is a part for ``runner``."""
    from ..products import grid_from_raster, write_map_raster
    from ..products._maps import write_map_style

    surf = site.surface_at(t_to.to_pydatetime())
    if surf.dem is None or not Path(surf.dem).is_file():
        return {}
    res = abs(grid_from_raster(surf.dem).step)
    # cells of about half a node spacing, on the DEM's own lines
    factor = max(1, int(round((spacing_m / 2.0) / res))) if res > 0 else 1
    path, _ = write_map_raster(odir / f"map_{tag}.tif", period, surf.dem, site.crs,
                               max_distance_m=1.5 * spacing_m, factor=factor,
                               tags={"period": tag, "camera": cam.id})
    mag = period["mag_mm"].to_numpy(float)
    top = float(np.nanpercentile(mag, 98)) if np.isfinite(mag).any() else 0.0
    write_map_style(path, top)          # magnitude in a colour ramp, 0 … p98 of the nodes
    keep = [c for c in ("x", "y", "de_mm", "dn_mm") if c in period.columns]
    runner.submit("map figure", _map_figure, path, period[keep], odir, tag, rois, figure=True)
    return {"map_raster": str(path)}


def _map_figure(map_path, period, odir, tag, rois=None) -> dict:
    """The map raster's magnitude with the nodes' arrows and the ROI outlines (``rois``: the
    layer and its id field, :func:`read_rois`), as a PNG."""
    from ..io.rasters import read_raster
    from ..products import NODATA, grid_from_raster, plot_map

    rois, id_field = rois or (None, "id")
    bands, meta = read_raster(map_path)
    mag = bands[4].astype(np.float64)
    mag[mag == (NODATA if meta.get("nodata") is None else meta["nodata"])] = np.nan
    return {"map_png": str(plot_map(odir / f"map_{tag}.png", mag, grid_from_raster(map_path),
                                    period, rois=rois, id_field=id_field))}


def _rasters(runner, site, cam, period, odir, tag, t_to, spacing_px, spacing_m, rois=None):
    """The image-view raster and contours (a part: the helper's first, while this process
    writes the map-view raster) and the map-view raster (here)."""
    from ..camera import Camera
    from ..products import MAP_BANDS

    camera = Camera.load(cam.file)
    keep = ["col", "row"] + [c for c, _ in MAP_BANDS]
    runner.submit("image view", _image_view, period[[c for c in keep if c in period.columns]],
                  (camera.height, camera.width), spacing_px, odir, tag, cam.id)
    return _map_raster(runner, site, cam, period, odir, tag, t_to, spacing_m, rois)


def _image_view(period, shape, spacing_px, odir, tag, cam_id) -> dict:
    """The image-view raster and its contours over the photo (Fig. 12)."""
    from ..products import image_view_bands, write_image_contours, write_image_view_raster

    # one interpolation for the raster and the contours (the same 4 px grid)
    bands = image_view_bands(period, shape, 1.5 * spacing_px, step=4)
    path, _ = write_image_view_raster(odir / f"image_view_{tag}.tif", period, shape,
                                      max_distance_px=1.5 * spacing_px, step=4,
                                      tags={"period": tag, "camera": cam_id}, bands=bands)
    out = {"image_raster": str(path)}
    mag = period["mag_mm"].to_numpy(float)
    if np.isfinite(mag).sum() > 3:
        top = float(np.nanpercentile(mag, 95))
        levels = np.unique(np.round(np.linspace(top / 5, top, 5), 1))
        levels = levels[levels > 0]
        if levels.size:
            out["contours"] = str(write_image_contours(
                odir / f"contours_{tag}.gpkg", period, shape, 1.5 * spacing_px, levels,
                bands=bands))
    return out


def _arrows(period, nodes, crs, spacing_m, odir, tag) -> dict:
    """The arrow layer of the period, its arrows exaggerated to be seen on the map."""
    from ..products import write_arrows

    mag = period["mag_mm"].to_numpy(float)
    big = float(np.nanpercentile(mag, 95)) if np.isfinite(mag).any() else 0.0
    # the 95th-percentile arrow about two grid spacings long on the map
    exag = round(2.0 * spacing_m / (big / 1000.0), 0) if big > 0 else 1.0
    return {"arrows": str(write_arrows(odir / f"arrows_{tag}.gpkg", period, nodes, crs,
                                       exaggeration=exag)),
            "arrow_exaggeration": exag}


def read_rois(site):
    """The site's ROI polygons (``[rois]``) and their id field (default ``id``)."""
    import geopandas as gpd

    layer = site.rois.get("layer")
    rois = gpd.read_file(site.rois["file"], layer=layer) if layer else \
        gpd.read_file(site.rois["file"])
    return rois, site.rois.get("id_field", "id")


def _rois(runner, site, rows, nodes, period, odir, tag, rois, t0) -> None:
    """The ROIs' statistics, curves, phases and monthly distributions (here: they need the
    series; ``rows(node_ids)``: the series rows of the period of those nodes), written with
    their figures by a part."""
    from ..analysis import (
        fit_piecewise_linear,
        monthly_distributions,
        nodes_in_rois,
        roi_curves,
        roi_statistics,
    )
    rois, idf = rois
    membership = nodes_in_rois(nodes, rois, id_field=idf)
    stats = roi_statistics(period, membership, nodes)
    curves, fits = {}, {}
    # the ROIs' nodes alone (~4 000 of 44 000 at 18 MP), in arrays: every curve at once
    series = rows(membership["node_id"].unique())
    if len(series) == 0:            # no node in any ROI: no curve, no distribution
        series = rows(nodes["node_id"].to_numpy()[:1])
    for rid, c in roi_curves(_dense_series(series), membership).items():
        if c is None or len(c) < 3:     # no usable node in the ROI (all masked, θ, no data)
            continue
        curves[rid] = c
        days = (c["time_utc"] - t0).dt.total_seconds().to_numpy() / 86400.0
        y = c["disp_mm"].to_numpy(float)
        ok = np.isfinite(y)
        if ok.sum() >= 6:
            fits[rid] = fit_piecewise_linear(days[ok], y[ok])
    dist = monthly_distributions(series, membership, tz=site.timezone)
    runner.submit("roi products", _roi_products, odir, stats, rois, site.crs, idf, curves,
                  fits, t0, dist, figure=True)


def _roi_products(odir, stats, rois, crs, id_field, curves, fits, t0, distributions) -> dict:
    from ..products import write_roi_products

    files = write_roi_products(odir, stats, rois, crs, id_field=id_field, curves=curves,
                               fits=fits, t0=t0, distributions=distributions, prefix="roi")
    return {f"roi_{k}": str(v) for k, v in files.items()}


def _dense_series(series) -> dict:
    """A series frame as the arrays over (date, node) of
    :func:`~diphorm.core.store._monitoring.series_grid` (what
    :func:`~diphorm.core.analysis.roi_curves` takes), ``times`` as UTC timestamps."""
    import pandas as pd

    from ..store._monitoring import dense_grid

    restart = series["restart"] if "restart" in series.columns else np.zeros(len(series))
    grid, _ = dense_grid(series["node_id"].to_numpy(np.int64),
                         pd.to_datetime(series["time_utc"], utc=True).to_numpy(),
                         series[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64),
                         series["mag_mm"].to_numpy(np.float64), series["status"].to_numpy(str),
                         np.asarray(restart, bool))
    grid["times"] = pd.to_datetime(grid["times"], utc=True)
    return grid


def _compare(runner, site, rows, nodes, odir, tag, spacing_m, map_path=None, t_from=None,
             t_to=None):
    """The comparison with the RTS targets (JSON, CSV; the Fig. 14-style PNG a part) and, on
    the map raster's grid, the IDW of the targets' displacements over the period and
    DIPHORM − IDW with its statistics (paper Fig. 9)."""
    import json

    from ..analysis import compare_with_targets
    from ..io.rts import read_rts_series, read_rts_targets

    tg = site.targets
    if not tg.get("series"):
        return {}
    targets = read_rts_targets(tg["points"], id_field=tg.get("id_field", "id"), crs=site.crs)
    rts = read_rts_series(tg["series"], timezone=site.timezone)
    radius = max(5.0, spacing_m)
    # the series of the nodes within the radius of a target (horizontally: a superset of
    # those within it in 3D), the rest is not read
    P = nodes[["x", "y"]].to_numpy(np.float64)
    near = np.zeros(len(nodes), bool)
    for tx, ty in targets[["x", "y"]].to_numpy(np.float64):
        with np.errstate(invalid="ignore"):
            near |= np.hypot(P[:, 0] - tx, P[:, 1] - ty) <= radius
    series = rows(nodes["node_id"].to_numpy()[near | ~np.isfinite(P).all(axis=1)])
    cmp = compare_with_targets(series, nodes, targets, rts, radius_m=radius)
    summary = cmp.to_dict()
    out = {"compare_json": str(odir / f"rts_comparison_{tag}.json")}
    if map_path is not None and t_from is not None:
        idw = _idw(site, map_path, rts, targets, t_from, t_to, odir, tag)
        out.update(idw_tif=str(idw["idw_tif"]), idw_difference_tif=str(idw["diff_tif"]))
        summary["idw"] = {"power": 2.0, "radius_m": None, "period": [str(t_from), str(t_to)],
                          "raster": str(idw["idw_tif"]), "difference": str(idw["diff_tif"]),
                          "difference_statistics": idw["statistics"]}
    _replace(out["compare_json"], lambda tmp: tmp.write_text(json.dumps(summary, indent=2,
                                                                         default=str)))
    csv = odir / f"rts_comparison_{tag}.csv"
    _replace(csv, lambda tmp: cmp.pairs.to_csv(tmp, index=False))
    out["compare_csv"] = str(csv)
    runner.submit("rts figure", _rts_figure, odir / f"rts_comparison_{tag}.png", cmp.pairs,
                  cmp.metrics, figure=True)
    return out


def _rts_figure(path, pairs, metrics) -> dict:
    from ..products import plot_rts_comparison

    return {"compare_png": str(plot_rts_comparison(path, pairs, metrics))}


def _replace(path, write) -> None:
    """``write(tmp)`` to a temporary name beside ``path``, renamed to ``path`` once complete."""
    import os

    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _idw(site, map_path, rts, targets, t_from, t_to, odir, tag) -> dict:
    """IDW (power 2, every target) of the targets' magnitudes over the period on the grid of
    the map raster, and DIPHORM's magnitude band − IDW."""
    from ..analysis import target_period_values
    from ..io.rasters import read_raster
    from ..products import NODATA, grid_from_raster, write_idw_comparison

    bands, meta = read_raster(map_path)
    bands = bands.astype(np.float64)
    nodata = meta.get("nodata")
    bands[bands == (NODATA if nodata is None else nodata)] = np.nan
    tv = target_period_values(rts, targets, t_from, t_to)
    tv = tv[np.isfinite(tv["value_mm"].to_numpy(float))]
    if tv.empty:
        raise InputError(f"{site.file}: no RTS target has observations at both ends of the "
                         f"period {t_from} → {t_to}: nothing to interpolate")
    return write_idw_comparison(odir, bands, grid_from_raster(map_path), tv, site.crs,
                                prefix=f"rts_{tag}")


def _report_alerts(store, cam, t_from, t_to) -> list[dict]:
    """The store's alerts of the period worth a reader's eye: every collapse, and each ROI's
    levels above normal or changed (the last of each ROI when it stayed normal is left out)."""
    from ..store import _monitoring as ms

    iso = "%Y-%m-%dT%H:%M:%SZ"
    rows = ms.alerts(store, cam, t_from.strftime(iso), t_to.strftime(iso))
    return [a for a in rows if a.get("kind") == "collapse" or a.get("level") != "normal"
            or a.get("changed")]


def _alert_summary(alerts) -> str:
    from ..analysis import LEVELS

    if not alerts:
        return "No alert in the period."
    collapses = [a for a in alerts if a.get("kind") == "collapse"]
    top = max((a.get("level", "normal") for a in alerts if a.get("kind") != "collapse"),
              key=LEVELS.index, default="normal")
    rois = sorted({a.get("roi") for a in alerts if a.get("kind") != "collapse"
                   and a.get("level") == top})
    text = (f"Highest ROI level: {top}" + (f" ({', '.join(map(str, rois))})." if rois and
                                           top != "normal" else "."))
    if collapses:
        text += (f" {len(collapses)} collapse(s) found in the photos: the surface epoch must "
                 "change (a new reference scan) from "
                 + ", ".join(str(a.get("time_utc", "?"))[:10] for a in collapses) + ".")
    return text


def _report(runner, site, store, cam, res, odir, tag, t_from, t_to) -> None:
    """The report: its content from the store here (gaps, alerts); a part draws it (HTML +
    PDF) once the figures are drawn, with them and the tables the other products wrote."""
    from ..products import ReportContent

    events = store.query("SELECT DISTINCT day, reason FROM run_events WHERE camera = ? "
                         "AND kind = 'gap' ORDER BY day, reason", (cam,))
    gaps = [{"date_from": r["day"], "date_to": r["day"], "reason": r["reason"]} for r in events]
    alerts = _report_alerts(store, cam, t_from, t_to)
    content = ReportContent(
        title="DIPHORM monitoring report",
        site=site.name, period=f"{t_from:%Y-%m-%d} → {t_to:%Y-%m-%d} (UTC)",
        summary=(f"Camera {cam}: cumulative 3D displacement of the landslide surface measured "
                 "from the daily photos (DIPHORM). " + _alert_summary(alerts)
                 + " Products of this period are listed below."),
        gaps=gaps, alerts=alerts,
        method=("Photos are rated for quality, the best of each day is selected, undistorted, "
                "stabilised on stable anchors and correlated on a fixed grid of 40 px patches "
                "(NCC ≥ 0.70, 99th-percentile filter); pixel displacements are projected on "
                "the depth map of the laser scan valid at each date (θ ≤ 70°) and accumulated "
                "by weighted least squares over the network of pairs."),
        uncertainties=("Each node's 1σ (sigma_mm) propagates the correlation's σ through the "
                       "local ground sampling distance; interpolated days are flagged."))
    runner.submit("report", _write_report, odir, content, f"report_{tag}", dict(res),
                  figure=True, after=runner.figures())


def _write_report(odir, content, name, res, inputs=None) -> dict:
    """Write the report of ``content`` with the figures and tables of the products ``res``
    and ``inputs`` (the results of the parts it waited for)."""
    from dataclasses import replace

    from ..products import write_report

    res = {**res, **(inputs or {})}
    content = replace(content, figures=_report_figures(res), tables=_report_tables(res))
    return {f"report_{k}": str(v) for k, v in write_report(odir, content, name=name).items()}


def _report_figures(res) -> list:
    return [(cap, res[k]) for k, cap in (
        ("map_png", "Displacement magnitude of the period (map view) with the horizontal "
                    "displacement of the nodes and the ROIs"),
        ("roi_curves_png", "Cumulative displacement of the ROIs with their phases"),
        ("roi_violins_png", "Monthly distributions of the node displacements per ROI"),
        ("compare_png", "DIPHORM against the RTS targets")) if k in res]


def _report_tables(res) -> list:
    import json

    import pandas as pd

    tables = []
    if "roi_stats_csv" in res:
        st = pd.read_csv(res["roi_stats_csv"])
        keep = [c for c in ("roi", "n", "mean_mm", "azimuth_deg", "plunge_deg", "median_mm",
                            "p01_mm", "p99_mm", "std_mm", "vel_mm_d") if c in st.columns]
        tables.append(("ROI statistics of the period (mm, mm/day, degrees)",
                       st[keep].round(2)))
    if "roi_phases_csv" in res:
        tables.append(("ROI phases (piecewise-linear fit, velocities in mm/day)",
                       pd.read_csv(res["roi_phases_csv"]).round(2)))
    if "compare_json" in res:
        m = json.loads(Path(res["compare_json"]).read_text())
        rows = [{"target": k, **{kk: v.get(kk) for kk in ("rmse_mm", "bias_mm", "r", "n")}}
                for k, v in {**m["targets"], "overall": m["overall"]}.items()]
        tables.append(("DIPHORM against the RTS targets (mm)", rows))
        if m.get("idw"):
            st = m["idw"]["difference_statistics"]
            tables.append(("DIPHORM − IDW of the targets' displacement magnitudes, on the map "
                           "raster's cells (mm)",
                           [{k: st.get(k) for k in ("n", "mean_mm", "std_mm", "rmse_mm",
                                                    "median_mm", "p05_mm", "p95_mm")}]))
    return tables
