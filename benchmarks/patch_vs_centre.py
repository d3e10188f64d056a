"""Why an ROI seen at grazing incidence under-estimates its motion: the patch, the centre and the renderer.

For the nodes of one ROI of a synthetic site (default: the bundled site's upper ROI, ROI1, the
nodes with θ < 70°) and one interval, three px displacements are compared:

* **centre** — the true motion of the material at the node's centre, projected to px: what the
  projection attributes the node's displacement to;
* **patch** — the true px motion of every pixel of the node's 40 px patch, averaged with the
  weights the correlation gives them (the reference's structure tensor ∇f∇fᵀ: to first order a
  translation-only match of a patch whose pixels move by p_i measures
  ``(Σ ∇f∇fᵀ)⁻¹ Σ ∇f∇fᵀ p_i``);
* **measured** — ``match_grid`` between two clean diffuse renders of the undistorted image (no
  weather, no light change, no noise, no JPEG), once as the site renders its photos (one ray per
  pixel: the texture is point-sampled) and once supersampled ``--ss``×``--ss`` and averaged
  (the pixel's area integrated, as a sensor does), each with and without the run's shading
  removal (σ ``--shading`` px).

The measured against the patch value is the correlation's own error; the patch against the
centre value is what a 40 px patch cannot resolve (the true px motion varies across it); the
point-sampled against the supersampled measurement is the renderer's aliasing.

Usage: python benchmarks/patch_vs_centre.py SITE [--roi ROI1] [--ss 3] [--days 17]
       [--cache renders.npz]
A run of the bundled site's store is needed (``scripts/demo``: its nodes). The supersampled
renders take ~9× the photo's rendering time each (≈ 3–7 min for the bundled site on this
machine); ``--cache`` keeps them. Prints a table; writes benchmarks/results/patch_vs_centre.json.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sqlite3
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _renders(site: Path, t0, t1, ss: int, cache: Path | None):
    import cv2

    from diphorm.core.synthetic._geometry import PinholeCamera
    from diphorm.core.synthetic._model import site_model
    from diphorm.core.synthetic._render import Scene
    from diphorm.core.synthetic._truth import params_of

    if cache is not None and cache.is_file():
        d = np.load(cache)
        return {k: d[k] for k in d.files}
    params = params_of(site)
    scene = site_model(params).scene
    cam = scene.camera
    out = {"g0": scene.render_grey(t0, distorted=False),
           "g1": scene.render_grey(t1, distorted=False)}
    K = cam.K.copy()
    K[0, 0] *= ss
    K[1, 1] *= ss
    K[0, 2] = ss * (cam.K[0, 2] + 0.5) - 0.5        # pixel centres: x' + 0.5 = ss (x + 0.5)
    K[1, 2] = ss * (cam.K[1, 2] + 0.5) - 0.5
    big = PinholeCamera(K=K, dist=cam.dist, R=cam.R, C=cam.C, width=ss * cam.width,
                        height=ss * cam.height)
    fine = Scene(params, scene.terrain, big, scene.latlon, scene.gamma_deg)
    scene.ensure_texture()
    fine.texture, fine.gsd_median_m = scene.texture, scene.gsd_median_m    # the same ground
    for k, t in (("h0", t0), ("h1", t1)):
        out[k] = cv2.resize(fine.render_grey(t, distorted=False), (cam.width, cam.height),
                            interpolation=cv2.INTER_AREA)
    if cache is not None:
        np.savez(cache, **out)
    return out


def _nodes(site: Path, roi: str, theta_max: float):
    import geopandas as gpd
    from shapely.geometry import Point

    with sqlite3.connect(site / "diphorm.gpkg") as c:
        rows = c.execute("SELECT node_id, col, row, x, y, theta_deg FROM nodes WHERE epoch = 'e0' "
                         "AND x IS NOT NULL AND theta_deg < ? ORDER BY node_id",
                         (theta_max,)).fetchall()
    rois = gpd.read_file(site / "rois.gpkg", layer="rois")
    poly = rois[rois["roi"] == roi].geometry.iloc[0]
    return [(int(n), c, r, th) for n, c, r, x, y, th in rows if poly.contains(Point(x, y))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site", type=Path)
    ap.add_argument("--roi", default="ROI1")
    ap.add_argument("--ss", type=int, default=3, help="supersampling factor per axis")
    ap.add_argument("--days", type=float, default=17.0, help="interval, days")
    ap.add_argument("--shading", type=float, default=2.0, help="shading removal σ, px")
    ap.add_argument("--cache", type=Path, default=None, help="npz keeping the four renders")
    args = ap.parse_args(argv)

    from diphorm.core.dic import DicParams, match_grid
    from diphorm.core.pipeline._unit import remove_shading
    from diphorm.core.synthetic._model import site_model
    from diphorm.core.synthetic._truth import params_of, true_displacement_local

    site = args.site
    params = params_of(site)
    model = site_model(params)
    scene, cam = model.scene, model.scene.camera
    t0 = dt.datetime.combine(dt.date.fromisoformat(params.start), dt.time(9, 30),
                             dt.timezone.utc)
    t1 = t0 + dt.timedelta(days=args.days)
    nodes = _nodes(site, args.roi, 70.0)
    if not nodes:
        raise SystemExit(f"patch_vs_centre: no node of {args.roi} with θ < 70° in the store")
    tic = time.perf_counter()
    R = _renders(site, t0, t1, args.ss, args.cache)
    print(f"renders: {time.perf_counter() - tic:.0f} s ({args.ss}×{args.ss} supersampled)")

    ref = scene.reference(0, False)
    H, W = cam.height, cam.width
    X = ref["X"].reshape(H, W, 3).copy()
    X[~ref["hit"].reshape(H, W)] = np.nan
    gy, gx = np.gradient(R["h0"].astype(np.float64))
    p = DicParams(patch=40, spacing=20, search=6)
    scale = 200.0 / float(np.percentile(R["g0"], 99))   # radiance → grey levels
    measured = {}
    for name, a, b in (("point", "g0", "g1"), (f"ss{args.ss}", "h0", "h1")):
        for sh in (0.0, args.shading):
            A, B = R[a] * scale, R[b] * scale
            if sh:
                A, B = remove_shading(A, sh), remove_shading(B, sh)
            res = match_grid(A, B, p)
            at = {(round(float(x), 1), round(float(y), 1)): i
                  for i, (x, y) in enumerate(zip(res.x, res.y))}
            idx = [at.get((round(c, 1), round(r, 1))) for _, c, r, _ in nodes]
            measured[name + ("+shading" if sh else "")] = [
                None if i is None or res.status[i] != "ok" else float(np.hypot(res.u[i], res.v[i]))
                for i in idx]
    rows = []
    for k, (nid, col, row, th) in enumerate(nodes):
        r0, c0 = int(round(row - 19.5)), int(round(col - 19.5))
        patch = X[r0:r0 + 40, c0:c0 + 40].reshape(-1, 3)
        ok = np.isfinite(patch).all(axis=1)
        P = patch[ok]
        D = true_displacement_local(model, P, t1, t0)
        pi = cam.project(P + D, False)[0] - cam.project(P, False)[0]
        sx = gx[r0:r0 + 40, c0:c0 + 40].ravel()[ok]
        sy = gy[r0:r0 + 40, c0:c0 + 40].ravel()[ok]
        S = np.array([[sx * sx, sx * sy], [sx * sy, sy * sy]])
        pw = np.linalg.solve(S.sum(-1), np.einsum("ijn,nj->i", S, pi))
        rc, cc = int(row), int(col)
        Pc = 0.25 * (X[rc, cc] + X[rc + 1, cc] + X[rc, cc + 1] + X[rc + 1, cc + 1])
        Dc = true_displacement_local(model, Pc[None], t1, t0)
        q = (cam.project(Pc[None] + Dc, False)[0] - cam.project(Pc[None], False)[0])[0]
        rows.append({"node": nid, "theta_deg": round(th, 1), "centre_px": float(np.hypot(*q)),
                     "patch_px": float(np.hypot(*pw)),
                     **{m: v[k] for m, v in measured.items()}})
    cols = ["centre_px", "patch_px", *measured]
    print(f"{args.roi}: {len(rows)} nodes, {args.days:g} days from {t0:%Y-%m-%d %H:%M} UTC, "
          "|px displacement|")
    print("node  θ°    " + "  ".join(f"{c.replace('_px', ''):>14}" for c in cols))
    for r in rows:
        print(f"{r['node']:<5} {r['theta_deg']:4.1f}  " + "  ".join(
            f"{r[c]:14.4f}" if r[c] is not None else f"{'—':>14}" for c in cols))
    summary = {}
    for c in cols:
        both = [(r[c], r["centre_px"], r["patch_px"]) for r in rows if r[c] is not None]
        if both:
            v, ce, pa = (np.array(x) for x in zip(*both))
            summary[c] = {"vs_centre_pct": round(100 * (v.mean() / ce.mean() - 1), 1),
                          "vs_patch_pct": round(100 * (v.mean() / pa.mean() - 1), 1)}
    print("mean over the nodes (%):  " + "  ".join(f"{c.replace('_px', ''):>14}" for c in cols))
    for k in ("vs_centre_pct", "vs_patch_pct"):
        print(f"  {k.split('_')[1]:<22}" + "  ".join(f"{summary[c][k]:+14.1f}" for c in cols))
    print(f"(shading: the run's shading removal, σ {args.shading:g} px; ss{args.ss}: "
          f"{args.ss}×{args.ss} rays per pixel averaged; point: one ray per pixel, as the site)")
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "patch_vs_centre.json").write_text(json.dumps(
        {"roi": args.roi, "from": t0.isoformat(), "days": args.days, "ss": args.ss,
         "nodes": rows, "summary": summary}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
