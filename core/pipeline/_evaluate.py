"""``diphorm evaluate``: a synthetic site's record against its truth (issue 10's yardstick).

For sites that carry a truth (``[truth]`` in ``site.toml``: the synthetic ones):

* **RTS targets** — DIPHORM's cumulative 3D displacement at each target (the weighted mean of
  the measured nodes within ``radius_m`` of it, map distance) against the target's true
  displacement over the same dates: ``rmse_mm`` (RMS of the 3D vector error), ``bias_mm``
  (mean error of the magnitude), ``gsd_mm`` (median GSD of the nodes used), ``n`` (dates).
  A target destroyed during the record is reported as not surviving and left out of the totals.
  The series' values count whatever their usable status (``ok``, ``interpolated``,
  ``transient``: a date bridged in time is what the products show, so it is measured too); a
  node whose record begins after the target's first date (its first photos transient) is left
  out of that target, not compared from its own start (the truth would then cover another span).
* **Target weights** (``weights``): ``"sigma"`` (default) — the inverse distance times the
  inverse variance ``1/(σ_0² + σ_k²)`` of the node's series between the target's first date and
  the compared one: the series says which of its few nodes near a target it trusts (a patch
  reaching into vegetation, a snow patch on one date), and a mean of measurements of unequal
  precision weighs them so. ``"equal"`` — the inverse distance only.
* **ROIs** — per phase (before and after the collapse the truth records), the mean velocity of
  the ROI (magnitude of the mean displacement of its nodes over the phase, mm/day, the plain
  mean of the products' ROI statistics) against the same quantity from the truth at the same
  nodes: error in %. (Weighting the ROI means by the series' σ made the post-collapse phase
  worse on the bundled site: the marginal σ of a date says little about one phase's precision.)
  Each phase also says what it asks of the correlation, in pixels of its nodes' median GSD
  (``gsd_mm``): ``true_mm`` (the true displacement of the ROI mean over the phase),
  ``error_mm`` / ``error_px`` (the vector error of the measured one), ``tolerance_px`` (10 % of
  ``true_mm``: issue 10's target) and ``scatter_px`` — the RMS over the phase's dates of the
  error of the ROI mean since the phase's start, the noise of which the phase's error is one
  draw. A tolerance well below the scatter (the slow toe, the 5 grazing nodes of the upper ROI
  on the bundled site) is below what the ROI resolves: a result inside it is luck, not skill.
* **Stable control zone** — the ROI whose ``zone`` is ``stable`` (ground the truth says does not
  move), without the anchor nodes used for stabilisation: the median apparent motion at the end
  of the record, ``stable_mm`` and in pixels ``stable_px`` (mm / GSD).
"""

from __future__ import annotations

import csv
import datetime as dt
import json
from pathlib import Path

import numpy as np

from ..errors import ConfigError, InputError

__all__ = ["evaluate_site", "WEIGHTS"]


def _parse(t: str) -> dt.datetime:
    return dt.datetime.fromisoformat(t.replace("Z", "+00:00"))


def _true_targets(path: Path):
    """``{id: (times (float s), xyz (n, 3))}`` of the truth's hourly target positions."""
    out: dict = {}
    with open(path, newline="") as fh:
        for r in csv.DictReader(fh):
            out.setdefault(r["target_id"], []).append(
                (_parse(r["datetime"]).timestamp(), float(r["E"]), float(r["N"]), float(r["H"])))
    return {k: (np.array([v[0] for v in vs]), np.array([v[1:] for v in vs]))
            for k, vs in out.items()}


#: Weightings of the spatial means (see the module text).
WEIGHTS = ("sigma", "equal")


def _inverse_variance(sig_a, sig_b) -> np.ndarray:
    """``1/(σ_a² + σ_b²)`` (the two ends' 1σ, taken as independent: the conservative bound);
    1 for all when any variance is missing or zero (no information)."""
    var = np.square(sig_a) + np.square(sig_b)
    if not (np.isfinite(var).all() and (var > 0).all()):
        return np.ones(np.shape(var))
    return 1.0 / var


def _phase_scatter_mm(root, disp, good, tdt, a: int, b: int, ids, pos) -> float:
    """RMS over the dates ``a+1 … b`` of a phase of the error of a ROI's mean displacement
    since ``a`` (mm): the noise of the ROI mean against the truth, of which the phase's
    velocity error is one draw (at ``b``). Nodes not good at a date leave that date's mean."""
    from ..synthetic import true_displacement

    errs = []
    for k in range(a + 1, b + 1):
        m = good[k, ids]
        if not m.any():
            continue
        tru = true_displacement(root, pos[m], tdt[k], tdt[a]) * 1000.0
        f = np.isfinite(tru).all(axis=1)
        if not f.any():
            continue
        e = np.mean(disp[k, ids[m][f]] - disp[a, ids[m][f]], axis=0) - np.mean(tru[f], axis=0)
        errs.append(float(np.sum(e ** 2)))
    return float(np.sqrt(np.mean(errs))) if errs else float("nan")


def _interp_xyz(ts, xyz, t):
    if t < ts[0] - 1800 or t > ts[-1] + 1800:
        return None
    return np.array([np.interp(t, ts, xyz[:, c]) for c in range(3)])


def evaluate_site(site, store, camera: str | None = None, radius_m: float | None = None,
                  weights: str = "sigma") -> dict:
    """Compare the stored record of one camera with the site's truth (see the module text)."""
    from ..store import _monitoring as ms
    from ..synthetic import true_displacement

    if weights not in WEIGHTS:
        raise ValueError(f"weights must be one of {', '.join(WEIGHTS)}, got {weights!r}")

    if not site.truth:
        raise ConfigError(f"{site.file}: the site has no [truth] table: evaluate compares a "
                          "synthetic site's record with its truth")
    cam = site.camera(camera).id if camera else site.cameras[0].id
    times, disp, status, restart, sig = ms.series_arrays(store, cam)
    if len(times) < 2:
        raise InputError(f"the store of {site.root} has no series for camera {cam}: run "
                         "`diphorm run` first")
    ep = ms.first_epoch(store, cam)
    nodes = ms.node_table(store, cam, ep)
    xyz = np.column_stack([nodes["x"], nodes["y"], nodes["z"]])
    gsd_mm = nodes["gsd_m"] * 1000.0
    anchor = nodes["anchor"] > 0
    tdt = [_parse(t) for t in times]
    tsec = np.array([t.timestamp() for t in tdt])
    # interpolated values count (a transient date's too: the products show them); a record that
    # begins later (its first dates transient) has no value there, NaN
    good = np.isin(status, ("ok", "interpolated", "transient")) & np.isfinite(disp).all(axis=2)
    cont = ~restart                              # nodes with one record from the first date
    # where a node restarted (a new surface epoch changed its ground), and its new position
    restart_at = np.full(len(cont), len(times) + 1)
    xyz_new = xyz.copy()
    gsd_new = gsd_mm.copy()
    for k in range(1, len(times)):
        newly = (status[k] != "missing") & restart & (restart_at > len(times))
        ep_k = ms.epoch_at(store, cam, times[k])
        if ep_k and ep_k != ep and newly.any():
            restart_at[newly] = k
            t_new = ms.node_table(store, cam, ep_k)
            xyz_new[newly] = np.column_stack([t_new["x"], t_new["y"], t_new["z"]])[newly]
            gsd_new[newly] = t_new["gsd_m"][newly] * 1000.0
            break
    meta = {}
    if site.truth.get("metadata"):
        meta = json.loads((site.root / site.truth["metadata"]).read_text())
    spacing_px = float(site.dic.get("spacing", 40))
    if radius_m is None:
        radius_m = max(5.0, spacing_px * float(np.nanmedian(nodes["gsd_m"])))

    # ---- RTS targets
    targets = {}
    rts_path = site.truth.get("rts")
    if rts_path:
        truth = _true_targets(site.root / rts_path)
        for tid, (ts, txyz) in sorted(truth.items()):
            survived = ts[-1] >= tsec[-1] - 3600
            d2 = np.hypot(xyz[:, 0] - txyz[0, 0], xyz[:, 1] - txyz[0, 1])
            near = np.flatnonzero((d2 <= radius_m) & cont & good.any(axis=0))
            rec = {"survived": bool(survived), "nodes": int(near.size),
                   "radius_m": round(radius_m, 2)}
            if near.size == 0:
                rec["note"] = f"no measured node within {radius_m:.1f} m"
                targets[tid] = rec
                continue
            w = 1.0 / np.maximum(d2[near], 0.5)
            # baseline: the first date the target exists
            k0 = int(np.searchsorted(tsec, ts[0] - 1800))
            p0 = _interp_xyz(ts, txyz, tsec[k0]) if k0 < len(tsec) else None
            errs, mags_m, mags_t = [], [], []
            for k in range(k0 + 1, len(tsec)):
                pk = _interp_xyz(ts, txyz, tsec[k])
                if pk is None or p0 is None:
                    continue
                ok = good[k, near] & good[k0, near]
                if not ok.any():
                    continue
                dd = disp[k, near[ok]] - disp[k0, near[ok]]
                wk = w[ok]
                if weights == "sigma":
                    wk = wk * _inverse_variance(sig[k, near[ok]], sig[k0, near[ok]])
                meas = (dd * wk[:, None]).sum(axis=0) / wk.sum()
                tru = (pk - p0) * 1000.0
                errs.append(meas - tru)
                mags_m.append(np.linalg.norm(meas))
                mags_t.append(np.linalg.norm(tru))
            if not errs:
                rec["note"] = "no common dates"
                targets[tid] = rec
                continue
            e = np.array(errs)
            g = float(np.nanmedian(gsd_mm[near]))
            rec.update(rmse_mm=round(float(np.sqrt(np.mean(np.sum(e ** 2, axis=1)))), 2),
                       bias_mm=round(float(np.mean(np.array(mags_m) - np.array(mags_t))), 2),
                       gsd_mm=round(g, 1), n=len(errs),
                       true_final_mm=round(float(mags_t[-1]), 1),
                       measured_final_mm=round(float(mags_m[-1]), 1))
            rec["rmse_gsd"] = round(rec["rmse_mm"] / g, 3)
            rec["bias_gsd"] = round(rec["bias_mm"] / g, 3)
            targets[tid] = rec

    # ---- ROIs: mean velocity per phase
    rois = {}
    stable_mm = stable_px = None
    collapse = _parse(meta["collapse_utc"]).timestamp() if meta.get("collapse_utc") else None
    phases = [(0, len(tsec) - 1)]
    if collapse is not None and tsec[0] < collapse < tsec[-1]:
        kc = int(np.searchsorted(tsec, collapse))
        phases = [(0, kc - 1), (kc, len(tsec) - 1)]
    if site.rois:
        from shapely.geometry import Point

        from ._export import read_rois

        gdf, idf = read_rois(site)
        finite = np.isfinite(xyz[:, :2]).all(axis=1)
        # shapely 1.8 makes Point(nan, nan) an empty point whose .x raises: test finite ones
        pts = [Point(a, b) if f else None for (a, b), f in zip(xyz[:, :2], finite)]
        for _, row in gdf.iterrows():
            rid = str(row[idf])
            inside = np.array([p is not None and row.geometry.contains(p) for p in pts])
            sel = np.flatnonzero(inside & ~anchor & (nodes["control"] == 0)
                                 & good.any(axis=0))
            rec_nodes = sel.size
            zone = str(row.get("zone", ""))
            rec = {"zone": zone, "nodes": int(rec_nodes), "phases": []}
            if zone == "stable":
                # the control nodes held out of the motion fit (run.control_roi), else the
                # zone's nodes that are not anchors
                ctrl = np.flatnonzero(inside & (nodes["control"] > 0) & good.any(axis=0))
                sel = ctrl if ctrl.size else sel
                rec["nodes"] = int(sel.size)
            if zone == "stable" and sel.size:
                sel = sel[cont[sel]]
                end = good[-1, sel]
                mags = np.linalg.norm(disp[-1, sel[end]], axis=1)
                stable_mm = round(float(np.median(mags)), 2)
                stable_px = round(float(np.median(mags / gsd_mm[sel[end]])), 3)
                rec["stable_mm"], rec["stable_px"] = stable_mm, stable_px
            for a, b in phases:
                if b <= a:
                    continue
                # nodes measured at both ends of the phase within one record (a node that
                # restarted at the collapse has its new record in the phase after it)
                sel_p = np.flatnonzero(inside & ~anchor & good[a] & good[b]
                                       & (restart_at <= a) | inside & ~anchor & good[a]
                                       & good[b] & (restart_at > b))
                if sel_p.size == 0:
                    continue
                days = (tsec[b] - tsec[a]) / 86400.0
                pos = np.where((restart_at[sel_p] <= a)[:, None] & (restart_at[sel_p] > 0)[:, None],
                               xyz_new[sel_p], xyz[sel_p])
                # the Eulerian node sees the material at its pixel at the phase's start
                tru = true_displacement(site.root, pos, tdt[b], tdt[a]) * 1000.0
                keep = np.isfinite(tru).all(axis=1)
                if not keep.any():
                    continue
                ids = sel_p[keep]
                # the measurement and the truth averaged over the same nodes, the same way
                d_meas = np.mean(disp[b, ids] - disp[a, ids], axis=0)
                d_true = np.mean(tru[keep], axis=0)
                meas = np.linalg.norm(d_meas) / days
                v_true = np.linalg.norm(d_true) / days
                err = 100.0 * (meas - v_true) / v_true if v_true > 0.05 else None
                g = float(np.nanmedian(np.where(restart_at[ids] <= a, gsd_new[ids],
                                                gsd_mm[ids])))
                scatter = _phase_scatter_mm(site.root, disp, good, tdt, a, b, ids, pos[keep])
                rec["phases"].append({
                    "from": times[a], "to": times[b], "nodes": int(keep.sum()),
                    "velocity_mm_d": round(float(meas), 3),
                    "true_velocity_mm_d": round(float(v_true), 3),
                    "error_pct": None if err is None else round(float(err), 1),
                    "gsd_mm": round(g, 1),
                    "true_mm": round(float(np.linalg.norm(d_true)), 2),
                    "error_mm": round(float(np.linalg.norm(d_meas - d_true)), 2),
                    "error_px": round(float(np.linalg.norm(d_meas - d_true)) / g, 4),
                    "tolerance_px": round(0.1 * float(np.linalg.norm(d_true)) / g, 4),
                    "scatter_px": round(scatter / g, 4)})
            rois[rid] = rec
    return {"camera": cam, "dates": len(times), "from": times[0], "to": times[-1],
            "weights": weights,
            "targets": targets, "rois": rois, "stable_mm": stable_mm, "stable_px": stable_px}
