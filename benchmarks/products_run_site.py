"""The ROI phases and the RTS comparison of a *real* run's series against the synthetic truth.

After ``diphorm run SITE`` on a synthetic site (the bundled sample site), from its store:

* **ROI phases.** Each ROI's cumulative curve (:func:`~diphorm.core.analysis.roi_curve`, what
  ``diphorm export --what rois`` draws) and its piecewise-linear fit, against the same curve
  and fit built from the truth at the same usable (node, date) pairs of the run: the true
  displacement of the material at each node's position since the first photo (a node that
  restarted with the new surface epoch: its truth before the restart plus the truth of the
  material at its new position since then, as the run carries it on). Breakpoints must match
  within ±2 days and phase velocities within ±10 % (the issue's tolerances); the true
  collapse time is printed beside them (the zones' one breakpoint of the generator; an
  accelerating zone's curve is convex, so its fit may take more).
* **RTS.** ``diphorm compare SITE``'s numbers (the store's series, the site's RTS series, the
  magnitude, radius as ``diphorm evaluate``'s) beside the same comparison against the true
  target positions (``truth/rts_true.csv``) and ``diphorm evaluate``'s per-target RMSE of the
  3D vector and bias of the magnitude.

Prints two tables and writes ``products_run_site.json`` into OUT.

    python benchmarks/products_run_site.py SITE OUT
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import time
from pathlib import Path

import numpy as np
import pandas as pd


def truth_series(site, store, cam, series):
    """The run's usable series rows with their true displacement (mm) instead of measured."""
    from diphorm.core.analysis import USABLE_STATUSES
    from diphorm.core.store import _monitoring as ms
    from diphorm.core.synthetic import true_displacement

    s = series[series["status"].isin(USABLE_STATUSES)].copy()
    s = s[np.isfinite(s[["de_mm", "dn_mm", "dz_mm"]].to_numpy()).all(axis=1)]
    e0 = ms.first_epoch(store, cam)
    tables = {e: ms.node_table(store, cam, e) for e in sorted(set(series["epoch"]))}
    t0 = series["time_utc"].min().to_pydatetime()
    times = sorted(series["time_utc"].unique())
    restart_t = series[series["restart"]].groupby("node_id")["time_utc"].min()
    out = []
    for t in times:
        g = s[s["time_utc"] == t]
        if g.empty:
            continue
        tt = pd.Timestamp(t).to_pydatetime()
        ids = g["node_id"].to_numpy()
        D = np.full((len(g), 3), np.nan)
        r_at = restart_t.reindex(ids).to_numpy()
        before = pd.isna(r_at) | (pd.to_datetime(r_at, utc=True) > pd.Timestamp(t))
        X0 = np.column_stack([tables[e0][k][ids] for k in ("x", "y", "z")])
        if before.any():
            D[before] = true_displacement(site.root, X0[before], tt) * 1000.0
        for k in np.flatnonzero(~before):
            nid = ids[k]
            tr = pd.Timestamp(r_at[k]).to_pydatetime()
            ep = g["epoch"].iloc[k]
            X1 = np.array([tables[ep][c][nid] for c in ("x", "y", "z")])
            prev = series[(series["node_id"] == nid) & (series["time_utc"] < pd.Timestamp(tr))]
            last = prev["time_utc"].max()
            if pd.isna(last):
                continue
            d_before = true_displacement(site.root, X0[k][None], last.to_pydatetime())[0]
            d_after = true_displacement(site.root, X1[None], tt, tr)[0]
            D[k] = (d_before + d_after) * 1000.0
        h = g.copy()
        h[["de_mm", "dn_mm", "dz_mm"]] = D
        h["restart"] = False            # the truth is already continuous
        out.append(h)
    truth = pd.concat(out, ignore_index=True)
    truth = truth[np.isfinite(truth[["de_mm", "dn_mm", "dz_mm"]].to_numpy()).all(axis=1)]
    truth["mag_mm"] = np.linalg.norm(truth[["de_mm", "dn_mm", "dz_mm"]].to_numpy(), axis=1)
    return truth, t0


def roi_table(site, series, nodes, truth, tc_days, zones_truth):
    """Per ROI: the run's fit (BIC) against the generator's phases (one breakpoint at the
    collapse for a zone whose rate changes there, none otherwise) and, over each true phase
    (before / after the collapse), the fit's mean velocity ``(F(b) − F(a)) / (b − a)`` against
    the truth curve's least-squares slope at the same nodes and dates."""
    from diphorm.core.analysis import fit_piecewise_linear, nodes_in_rois, roi_curve
    from diphorm.core.pipeline._export import read_rois

    rois, idf = read_rois(site)
    member = nodes_in_rois(nodes, rois, id_field=idf)
    zones = dict(zip(rois[idf].astype(str), rois["zone"] if "zone" in rois else [""] * len(rois)))
    t_origin = series["time_utc"].min()
    res = {}
    for rid in sorted(set(member["roi"])):
        curves = {}
        for name, s in (("run", series), ("truth", truth)):
            c = roi_curve(s, member, rid)
            days = (c["time_utc"] - t_origin).dt.total_seconds().to_numpy() / 86400.0
            y = c["disp_mm"].to_numpy(float)
            ok = np.isfinite(y)
            curves[name] = (days[ok], y[ok])
        t, y = curves["run"]
        if t.size < 6:
            continue
        fit = fit_piecewise_linear(t, y)
        zone = str(zones.get(rid, ""))
        z = zones_truth.get(zone, {})
        changes = bool(z) and not (z["rate_mm_day"] == z["rate_at_collapse_mm_day"]
                                   == z["rate_after_mm_day"])
        true_bps = [tc_days] if changes else []
        bp_err = [round(float(np.min(np.abs(fit.breakpoints - b))), 2)
                  if fit.breakpoints.size else None for b in true_bps]
        extra = len(fit.breakpoints) - len(true_bps)
        tt, yt = curves["truth"]
        phases = []
        for a, b in ((t[0], tc_days), (tc_days, t[-1])):
            m = (tt >= a - 1e-6) & (tt <= b + 1e-6)
            if m.sum() < 2:
                continue
            v_true = float(np.polyfit(tt[m], yt[m], 1)[0])
            lo, hi = max(a, t[0]), min(b, t[-1])
            v_fit = float((fit.predict(np.array([hi]))[0] - fit.predict(np.array([lo]))[0])
                          / (hi - lo))
            err = 100.0 * (v_fit - v_true) / abs(v_true) if abs(v_true) > 0.05 else None
            phases.append({"from_day": round(float(lo), 2), "to_day": round(float(hi), 2),
                           "fit_mm_d": round(v_fit, 3), "true_mm_d": round(v_true, 3),
                           "error_pct": None if err is None else round(err, 1)})
        ok_bp = all(e is not None and e <= 2.0 for e in bp_err)
        ok_v = all(p["error_pct"] is None or abs(p["error_pct"]) <= 10.0 for p in phases)
        res[rid] = {"zone": zone, "true_breakpoints_days": [round(b, 2) for b in true_bps],
                    "fit_breakpoints_days": [round(float(b), 2) for b in fit.breakpoints],
                    "breakpoint_error_days": bp_err, "extra_breakpoints": max(0, extra),
                    "fit_velocities_mm_d": [round(float(v), 3) for v in fit.velocities],
                    "phases": phases, "breakpoints_ok": ok_bp, "velocities_ok": ok_v}
    return res


def rts_table(site, store, cam, series, nodes, radius_m):
    from diphorm.core.analysis import compare_with_targets
    from diphorm.core.io.rts import read_rts_series, read_rts_targets
    from diphorm.core.pipeline import evaluate_site

    tg = site.targets
    targets = read_rts_targets(tg["points"], id_field=tg.get("id_field", "id"), crs=site.crs)
    noisy = read_rts_series(tg["series"], timezone=site.timezone)
    true = read_rts_series(site.root / site.truth["rts"], timezone=site.timezone)
    c_noisy = compare_with_targets(series, nodes, targets, noisy, radius_m=radius_m)
    c_true = compare_with_targets(series, nodes, targets, true, radius_m=radius_m)
    ev = evaluate_site(site, store, cam, radius_m=radius_m)
    rows = {}
    pairs = c_true.pairs
    for tid in sorted(set(c_noisy.metrics) | set(ev["targets"])):
        e = ev["targets"].get(tid, {})
        p = pairs[pairs["target_id"] == tid]
        vec = None
        if len(p):
            err = (p[["diphorm_de_mm", "diphorm_dn_mm", "diphorm_dz_mm"]].to_numpy()
                   - p[["rts_de_mm", "rts_dn_mm", "rts_dz_mm"]].to_numpy())
            vec = round(float(np.sqrt(np.mean(np.sum(err ** 2, axis=1)))), 2)
        rows[tid] = {"compare_vs_series": c_noisy.metrics.get(tid),
                     "compare_vs_truth": c_true.metrics.get(tid),
                     # the same pairs as a 3D vector error (evaluate's measure)
                     "compare_vs_truth_3d_rmse_mm": vec,
                     "evaluate": {k: e.get(k) for k in ("survived", "nodes", "rmse_mm",
                                                        "bias_mm", "n")}}
    return rows


def main(argv=None) -> int:
    from diphorm.core.cli.compare import store_series
    from diphorm.core.site import load_site
    from diphorm.core.store import open_site_store

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site")
    ap.add_argument("out")
    a = ap.parse_args(argv)
    t_start = time.perf_counter()
    site = load_site(a.site)
    truth_meta = json.loads((site.root / site.truth["metadata"]).read_text())
    cam, series, nodes = store_series(site)
    with open_site_store(site, create=False) as store:
        truth, t0 = truth_series(site, store, cam, series)
        spacing_px = float(site.dic.get("spacing", 40))
        radius = max(5.0, spacing_px * float(np.nanmedian(nodes["gsd_m"])))
        rts = rts_table(site, store, cam, series, nodes, radius)
    tc = dt.datetime.fromisoformat(truth_meta["collapse_utc"].replace("Z", "+00:00"))
    tc_days = (pd.Timestamp(tc) - series["time_utc"].min()).total_seconds() / 86400.0
    rois = roi_table(site, series, nodes, truth, tc_days, truth_meta.get("zones", {}))
    out = {"site": str(site.root), "camera": cam, "collapse_day": round(tc_days, 2),
           "radius_m": round(radius, 2), "rois": rois, "rts": rts,
           "seconds": round(time.perf_counter() - t_start, 1)}
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / "products_run_site.json").write_text(json.dumps(out, indent=2, default=str))

    print(f"ROI phases of the run's fit (days since the first photo; true collapse at day "
          f"{tc_days:.2f}) against the truth at the same nodes and dates")
    print(f"{'ROI':<6}{'zone':<9}{'true bp':<9}{'fit bp':<16}{'bp err':<8}"
          f"{'before: fit / true mm/d (err %)':<34}{'after: fit / true mm/d (err %)':<34}ok")
    for rid, r in rois.items():
        ph = [f"{p['fit_mm_d']:.2f} / {p['true_mm_d']:.2f} ({p['error_pct']})"
              for p in r["phases"]] + ["-", "-"]
        print(f"{rid:<6}{r['zone']:<9}{str(r['true_breakpoints_days']):<9}"
              f"{str(r['fit_breakpoints_days']):<16}{str(r['breakpoint_error_days']):<8}"
              f"{ph[0]:<34}{ph[1]:<34}{r['breakpoints_ok']}/{r['velocities_ok']}")

    def m(x):
        if not x or not x.get("n"):
            return "-"
        return f"{x['rmse_mm']:.1f}/{x['bias_mm']:+.1f}/{x['n']}"

    print(f"\nRTS targets (radius {radius:.1f} m): RMSE/bias/n (mm)")
    print(f"{'target':<8}{'compare vs series':>20}{'compare vs truth':>20}{'its 3D RMSE':>13}"
          f"{'evaluate (3D RMSE/bias/n)':>28}  survived")
    for tid, r in rts.items():
        e = r["evaluate"]
        ev = (f"{e['rmse_mm']:.1f}/{e['bias_mm']:+.1f}/{e['n']}" if e.get("rmse_mm") is not None
              else "-")
        v3 = r.get("compare_vs_truth_3d_rmse_mm")
        print(f"{tid:<8}{m(r['compare_vs_series']):>20}{m(r['compare_vs_truth']):>20}"
              f"{'-' if v3 is None else f'{v3:.1f}':>13}{ev:>28}  {e.get('survived')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
