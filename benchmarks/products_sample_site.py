"""Every product of issue 11 on a synthetic site, from a node series built from its truth.

Until the monitoring run writes the store, this script stands in for it: nodes every
``--spacing`` px of the undistorted image on the true depth map of epoch e0, their true
cumulative displacement at every usable photo (rating ≥ 3) before the collapse, plus Gaussian
noise of ``--noise-mm`` per component. Then: the map-view GeoTIFF (checked against the node
values), arrows and node-series GeoPackages, the image-view raster and contours, ROI
statistics / curves / phases / violins, the RTS comparison (against the noisy RTS series and
against the true RTS positions), the IDW difference raster, the early-warning state of every
ROI, and the report. Prints a table and writes ``summary.json`` into OUT.

    python benchmarks/products_sample_site.py SITE OUT [--noise-mm 1] [--spacing 16]
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd


def _node_series(site_dir: Path, spacing: int, noise_mm: float, seed: int):
    from diphorm.core.io.rasters import read_raster
    from diphorm.core.synthetic import true_displacement

    xyz, _ = read_raster(site_dir / "truth/depth/e0/xyz.tif")
    H, W = xyz.shape[1:]
    rows, cols = np.mgrid[spacing // 2:H:spacing, spacing // 2:W:spacing]
    rows, cols = rows.ravel(), cols.ravel()
    P = xyz[:, rows, cols].T.astype(np.float64)
    ok = np.isfinite(P).all(axis=1)
    rows, cols, P = rows[ok], cols[ok], P[ok]
    nodes = pd.DataFrame({"node_id": np.arange(len(P)) + 1, "x": P[:, 0], "y": P[:, 1],
                          "z": P[:, 2], "col": cols.astype(float), "row": rows.astype(float)})
    truth = json.loads((site_dir / "truth/site_truth.json").read_text())
    t_collapse = pd.Timestamp(truth["collapse_utc"])
    lab = {r["image"]: int(r["rating"]) for r in csv.DictReader(open(site_dir /
                                                                      "truth/labels.csv"))}
    times = [pd.Timestamp(r["datetime_utc"]) for r in csv.DictReader(
        open(site_dir / "truth/conditions.csv")) if lab[r["image"]] >= 3]
    times = [t for t in times if t < t_collapse]
    rng = np.random.default_rng(seed)
    frames = []
    for t in times:
        D = true_displacement(site_dir, P, t.to_pydatetime()) * 1000.0
        D = D + rng.normal(0.0, noise_mm, D.shape)
        frames.append(pd.DataFrame({
            "node_id": nodes["node_id"], "camera": "cam1", "time_utc": t, "de_mm": D[:, 0],
            "dn_mm": D[:, 1], "dz_mm": D[:, 2], "sigma_mm": noise_mm, "ncc": 0.9,
            "theta_deg": np.nan, "gsd_m": np.nan, "status": "ok", "interpolated": False,
            "epoch": "e0"}))
    series = pd.concat(frames, ignore_index=True)
    series["time_utc"] = pd.to_datetime(series["time_utc"], utc=True)
    return nodes, series, (H, W), t_collapse


def main(argv=None) -> int:
    import geopandas as gpd

    from diphorm.core import analysis as A  # noqa: N812
    from diphorm.core import products as Pr  # noqa: N812
    from diphorm.core.io.alerts import write_alert_json
    from diphorm.core.io.rasters import read_raster
    from diphorm.core.io.rts import read_rts_series, read_rts_targets
    from diphorm.core.site import load_site

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site")
    ap.add_argument("out")
    ap.add_argument("--noise-mm", type=float, default=1.0)
    ap.add_argument("--spacing", type=int, default=16)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    site_dir = Path(a.site)
    site = load_site(site_dir)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    nodes, series, shape, t_collapse = _node_series(site_dir, a.spacing, a.noise_mm, a.seed)
    t0, t1 = series["time_utc"].min(), series["time_utc"].max()
    # the node series as CSV, the input of `diphorm compare --nodes`
    series.merge(nodes[["node_id", "x", "y", "z"]], on="node_id").assign(
        time_utc=series["time_utc"].dt.strftime("%Y-%m-%dT%H:%M:%SZ")).to_csv(
        out / "node_series.csv", index=False, float_format="%.4f")
    res = {"nodes": len(nodes), "dates": int(series["time_utc"].nunique()),
           "period": [str(t0), str(t1)], "noise_mm": a.noise_mm}

    # ---------------------------------------------------------------- map view
    period = A.period_displacement(series, t0, t1).merge(nodes, on="node_id")
    spacing_m = float(np.median(np.linalg.norm(np.diff(
        period.sort_values("node_id")[["x", "y"]].to_numpy(), axis=0), axis=1)))
    max_d = 2.5 * spacing_m
    dem = site_dir / "surfaces/dem_e0.tif"
    map_tif, grid = Pr.write_map_raster(out / "map_period.tif", period, dem, site.crs,
                                        max_distance_m=max_d, factor=2,
                                        tags={"date_from": str(t0), "date_to": str(t1)})
    bands, meta = read_raster(map_tif)
    bands = np.where(bands == meta["nodata"], np.nan, bands).astype(np.float64)
    at = Pr.sample_grid(bands, grid, period["x"], period["y"])
    errs = {c: float(np.nanmax(np.abs(at[b] - period[c].to_numpy())))
            for b, (c, _) in enumerate(Pr.MAP_BANDS)}
    res["map"] = {"file": str(map_tif), "cell_m": grid.step, "shape": list(grid.shape),
                  "max_distance_m": round(max_d, 3),
                  "max_abs_error_at_nodes_mm": {k: round(v, 4) for k, v in errs.items()},
                  "nodes_without_value": int(np.isnan(at[4]).sum())}

    # ---------------------------------------------------------------- vectors, image view
    res["arrows"] = str(Pr.write_arrows(out / "arrows.gpkg", period, nodes, site.crs, 200.0))
    res["node_series"] = str(Pr.write_node_series(out / "node_series.gpkg", series, nodes,
                                                  site.crs))
    img_tif, _ = Pr.write_image_view_raster(out / "image_view.tif", period, shape,
                                            2.0 * a.spacing, step=2)
    mmax = float(np.nanmax(period["mag_mm"]))
    levels = np.arange(20.0, mmax, 20.0)
    res["image_view"] = str(img_tif)
    res["contours"] = str(Pr.write_image_contours(out / "contours.gpkg", period, shape,
                                                  2.0 * a.spacing, levels))

    # ---------------------------------------------------------------- ROIs
    rois = gpd.read_file(site.rois["file"], layer=site.rois.get("layer", "rois"))
    idf = site.rois.get("id_field", "roi")
    member = A.nodes_in_rois(nodes, rois, idf)
    stats = A.roi_statistics(period, member, nodes)
    curves, fits = {}, {}
    for r in stats["roi"]:
        c = A.roi_curve(series, member, r)
        curves[r] = c
        td = (c["time_utc"] - t0).dt.total_seconds() / 86400.0
        fits[r] = A.fit_piecewise_linear(td, c["disp_mm"], max_segments=4)
    dist = A.monthly_distributions(series, member, tz=site.timezone)
    roi_paths = Pr.write_roi_products(out, stats, rois.rename(columns={idf: "roi"}), site.crs,
                                      curves=curves, fits=fits, t0=t0, distributions=dist,
                                      exaggeration=200.0)
    truth = json.loads((site_dir / "truth/site_truth.json").read_text())
    zone_rate = {z: v["rate_mm_day"] for z, v in truth["zones"].items()}
    res["rois"] = {r["roi"]: {"n": int(r["n"]), "vel_mm_d": round(r["vel_mm_d"], 3),
                              "nominal_rate_mm_d": zone_rate.get(
                                  rois.set_index(idf).loc[r["roi"], "zone"]),
                              "azimuth_deg": round(r["azimuth_deg"], 1),
                              "plunge_deg": round(r["plunge_deg"], 1),
                              "phases_mm_d": [round(float(v), 3)
                                              for v in fits[r["roi"]].velocities]}
                   for _, r in stats.iterrows()}

    # ---------------------------------------------------------------- RTS
    tg = read_rts_targets(site.targets["points"], site.targets.get("id_field", "id"),
                          crs=site.crs)
    rts = read_rts_series(site.targets["series"])
    rts_true = read_rts_series(site_dir / "truth/rts_true.csv")
    cmp_noisy = A.compare_with_targets(series, nodes, tg, rts, radius_m=5.0)
    cmp_true = A.compare_with_targets(series, nodes, tg, rts_true, radius_m=5.0)
    cmp_dir = A.compare_with_targets(series, nodes, tg, rts, radius_m=5.0,
                                     direction=(float(stats.set_index("roi").loc[
                                         "ROI2", "azimuth_deg"]), 43.0))
    fig14 = Pr.plot_rts_comparison(out / "rts_comparison.png", cmp_noisy.pairs,
                                   cmp_noisy.metrics)
    res["rts"] = {"vs_rts_series": cmp_noisy.metrics["overall"],
                  "vs_rts_truth": cmp_true.metrics["overall"],
                  "along_ROI2_azimuth_inc43_vs_series": cmp_dir.metrics["overall"],
                  "targets_compared": sum(1 for k, m in cmp_noisy.metrics.items()
                                          if k != "overall" and m["n"])}
    tv = A.target_period_values(rts, tg, t0, t1)
    idw = Pr.write_idw_comparison(out, bands, grid, tv, site.crs, power=2.0, radius=40.0)
    res["idw_difference"] = idw["statistics"]

    # ---------------------------------------------------------------- warning
    th = A.WarningThresholds()
    alerts = [A.evaluate_roi_warning(r, c["time_utc"], c["disp_mm"], th, site=site.name)
              for r, c in curves.items()]
    write_alert_json(out / "alerts.json", alerts)
    res["alerts"] = {al["roi"]: {"level": al["level"], "velocity_mm_d": al["velocity_mm_d"],
                                 "acceleration_mm_d2": al["acceleration_mm_d2"],
                                 "forecast": al["forecast"]} for al in alerts}

    # ---------------------------------------------------------------- report
    phases = [{"ROI": r, "phase": k + 1, **s} for r, f in fits.items()
              for k, s in enumerate(f.segments())]
    content = Pr.ReportContent(
        title="DIPHORM displacement report", site=site.name,
        period=f"{t0:%Y-%m-%d %H:%M} – {t1:%Y-%m-%d %H:%M} UTC",
        summary=(f"{len(nodes)} nodes, {res['dates']} dates. Largest node displacement "
                 f"{mmax:.0f} mm. Node series built from the synthetic truth with "
                 f"{a.noise_mm} mm noise (a stand-in for the monitoring run)."),
        cameras=[{"id": c.id, "file": Path(c.file).name} for c in site.cameras],
        figures=[("Cumulative ROI displacement and phase velocities", roi_paths["curves_png"]),
                 ("Monthly node displacement per ROI", roi_paths["violins_png"]),
                 ("DIPHORM against the total-station targets", fig14)],
        tables=[("ROI statistics", stats.drop(columns=["date_from", "date_to", "x", "y", "z"])
                 [["roi", "n", "mean_mm", "azimuth_deg", "plunge_deg", "median_mm", "p01_mm",
                   "p99_mm", "std_mm", "vel_mm_d"]]),
                ("Phase velocities", pd.DataFrame(phases)),
                ("RTS comparison (magnitude, radius 5 m)",
                 [{"target": k, **v} for k, v in cmp_noisy.metrics.items()])],
        alerts=alerts,
        gaps=[{"date_from": str(t_collapse), "date_to": "", "reason": "collapse: new surface "
               "epoch e1 (not in this report)"}],
        method=("Daily photos of fixed calibrated cameras are correlated on a regular grid "
                "(NCC ≥ 0.70, 99th-percentile filter), projected on the depth map of the "
                "reference surface and accumulated into node series (paper §2–3)."),
        uncertainties=("Each vector carries its 1σ; ROI velocities are given with the 1σ of "
                       "the piecewise-linear fit."))
    rep = Pr.write_report(out, content)
    res["report"] = {k: str(v) for k, v in rep.items()}
    res["seconds"] = round(time.perf_counter() - t_start, 1)
    (out / "summary.json").write_text(json.dumps(res, indent=2, default=str))
    print(f"{'item':<42}value")
    print(f"{'nodes / dates':<42}{res['nodes']} / {res['dates']}")
    print(f"{'map: max |raster − node| (mm), magnitude':<42}"
          f"{res['map']['max_abs_error_at_nodes_mm']['mag_mm']}")
    for k in ("vs_rts_series", "vs_rts_truth", "along_ROI2_azimuth_inc43_vs_series"):
        m = res["rts"][k]
        print(f"{'RTS ' + k:<42}RMSE {m['rmse_mm']:.2f} bias {m['bias_mm']:+.2f} "
              f"r {m['r']:.3f} n {m['n']}")
    for r, v in res["rois"].items():
        print(f"{'ROI ' + r + ' vel / nominal (mm/d)':<42}{v['vel_mm_d']} / "
              f"{v['nominal_rate_mm_d']}  phases {v['phases_mm_d']}")
    print(f"{'IDW difference (mm) mean / rmse':<42}{res['idw_difference']['mean_mm']:.2f} / "
          f"{res['idw_difference']['rmse_mm']:.2f}")
    print(f"{'seconds':<42}{res['seconds']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
