"""Post-filters and similarity measures of the correlation against the synthetic site's truth.

Not a test: prints tables and writes JSON. Needs a synthetic site (``diphorm sample DIR``; the
small one takes ~2–6 min) with its truth (``truth/depth/e0/xyz.tif``, the true camera
``cameras/cam1.json``, ``truth/conditions.csv``, ``truth/labels.csv``).

For each pair (the reference is the first good photo of surface epoch e0, the later photos
are chosen as below, all with camera shake ≤ ``--max-shake`` px so that the truth needs no
stabilisation), both photos are undistorted with the true camera and correlated on the AOI
(the site's ``[dic]`` patch, spacing and search); the true pixel displacement of each node
is the projection of its ground point (from the true XYZ map) moved by
``core.synthetic.true_displacement`` between the two photo times.

``--table filters`` (pairs: every good, clear or overcast photo of e0): the nodes that leave
the matching ``ok`` (before any post-filter) are filtered by the paper's global 99th
percentile of the modulus (``percentile``), the normalised median test (``outlier``) and both.
For each: the share of the truly fast nodes (top 5 % of the true displacement modulus among
them) that stay ``ok``, and the share of the bad vectors (error > ``--bad-px``) caught.

``--table similarity`` (pairs: the reference against photos of other hours — moving shadows
at 13:30, low sun/glare at 16:30 — and good photos for comparison): plain NCC against the
gradient-based similarity (``DicParams.similarity``): share of ok nodes, median and 90th
percentile error of the ok nodes, share of ok nodes that are bad.

    .venv-core/bin/python benchmarks/bench_dic_site.py SITE [--table filters|similarity]

Writes benchmarks/results/bench_dic_site_<table>.json.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _bilinear(a: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Bilinear sample of (H, W, C) at (x, y), NaN when a corner is NaN or outside."""
    h, w = a.shape[:2]
    x0 = np.floor(x).astype(int)
    y0 = np.floor(y).astype(int)
    inside = (x0 >= 0) & (y0 >= 0) & (x0 + 1 < w) & (y0 + 1 < h)
    x0c, y0c = np.clip(x0, 0, w - 2), np.clip(y0, 0, h - 2)
    fx, fy = (x - x0c)[:, None], (y - y0c)[:, None]
    out = ((1 - fx) * (1 - fy) * a[y0c, x0c] + fx * (1 - fy) * a[y0c, x0c + 1]
           + (1 - fx) * fy * a[y0c + 1, x0c] + fx * fy * a[y0c + 1, x0c + 1])
    out[~inside] = np.nan
    return out


class Site:
    def __init__(self, root: Path):
        import cv2

        from diphorm.core.camera import Camera
        from diphorm.core.io.rasters import read_raster
        from diphorm.core.site import load_site

        self.root = root
        self.site = load_site(root / "site.toml")
        self.camera = Camera.load(root / "cameras" / "cam1.json")
        bands, _ = read_raster(root / "truth" / "depth" / "e0" / "xyz.tif")
        self.xyz = np.moveaxis(np.asarray(bands, dtype=np.float64), 0, -1)
        self.t_epoch = self.site.surfaces[0].valid_from
        aoi = cv2.imread(str(root / "masks" / "cam1_aoi.png"), cv2.IMREAD_UNCHANGED)
        self.aoi = (aoi > 0) if aoi.ndim == 2 else (aoi > 0).any(axis=2)
        labels = {r["image"]: r for r in csv.DictReader(open(root / "truth" / "labels.csv"))}
        self.photos = []
        for r in csv.DictReader(open(root / "truth" / "conditions.csv")):
            r.update(labels[r["image"]])
            r["time"] = dt.datetime.fromisoformat(r["datetime_utc"].replace("Z", "+00:00"))
            self.photos.append(r)
        self.images = root / self.site.sources[0].path
        self.dic = self.site.dic

    def grey(self, name: str) -> np.ndarray:
        import cv2

        from diphorm.core.camera import undistort_image

        img = cv2.imread(str(self.images / name), cv2.IMREAD_GRAYSCALE)
        return undistort_image(img, self.camera, interpolation="cubic")

    def truth_px(self, x, y, t_ref, t_def) -> np.ndarray:
        from diphorm.core.synthetic import true_displacement

        X = _bilinear(self.xyz, x, y)
        ok = np.isfinite(X).all(axis=1)
        out = np.full((x.size, 2), np.nan)
        dA = true_displacement(self.root, X[ok], t_ref, self.t_epoch)
        dB = true_displacement(self.root, X[ok], t_def, self.t_epoch)
        pa, _ = self.camera.project(X[ok] + dA, distort=False)
        pb, _ = self.camera.project(X[ok] + dB, distort=False)
        out[ok] = pb - pa
        return out


def _candidates(site: Site, max_shake: float, kind: str):
    e0 = [p for p in site.photos if p["surface"] == "e0"]
    good = [p for p in e0 if int(p["rating"]) == 5 and float(p["shake_px"]) <= max_shake]
    ref = good[0]
    if kind == "filters":
        later = good[1:]
    else:
        later = [p for p in e0 if p is not ref and float(p["shake_px"]) <= max_shake
                 and p["reason"] in ("shadow", "glare", "ok")]
    return ref, later


def correlate(site: Site, ref, dfm, **kw):
    from diphorm.core.dic import DicParams, match_grid

    params = DicParams(patch=int(site.dic.get("patch", 40)),
                       spacing=int(site.dic.get("spacing", 40)),
                       search=int(site.dic.get("search", 16)),
                       ncc_min=float(site.dic.get("ncc_min", 0.7)), **kw)
    r = match_grid(site.grey(ref["image"]), site.grey(dfm["image"]), params, mask=site.aoi)
    truth = site.truth_px(r.x, r.y, ref["time"], dfm["time"])
    return r, truth


def table_filters(site: Site, args) -> dict:
    from diphorm.core.dic import DicParams, apply_filters
    from diphorm.core.dic._result import OK

    ref, later = _candidates(site, args.max_shake, "filters")
    variants = {"p99": dict(percentile=99.0, median_threshold=0.0),
                "median": dict(percentile=100.0, median_threshold=args.median_threshold),
                "both": dict(percentile=99.0, median_threshold=args.median_threshold)}
    totals = {k: np.zeros(4, int) for k in variants}  # fast kept, fast, bad caught, bad
    pairs = []
    for dfm in later:
        r, truth = correlate(site, ref, dfm, percentile=100.0, median_threshold=0.0)
        measured = (r.status_code == OK) & np.isfinite(truth).all(axis=1)
        true_mod = np.hypot(truth[:, 0], truth[:, 1])
        err = np.hypot(r.u - truth[:, 0], r.v - truth[:, 1])
        fast = measured & (true_mod >= np.percentile(true_mod[measured], 95))
        bad = measured & (err > args.bad_px)
        row = {"later": dfm["image"], "days": (dfm["time"] - ref["time"]).total_seconds() / 86400,
               "ok_before": int(measured.sum()), "fast": int(fast.sum()), "bad": int(bad.sum()),
               "true_px_p95": float(np.percentile(true_mod[measured], 95)),
               "true_px_max": float(true_mod[measured].max())}
        for name, kw in variants.items():
            st = r.status_code.copy()
            st[~measured & (st == OK)] = -1  # nodes without truth take no part
            apply_filters(r.u, r.v, st, r.shape, DicParams(**kw))
            kept = st == OK
            row[name] = {"fast_kept": int((fast & kept).sum()),
                         "bad_caught": int((bad & ~kept).sum()),
                         "good_rejected": int((measured & ~bad & ~kept).sum())}
            totals[name] += [(fast & kept).sum(), fast.sum(), (bad & ~kept).sum(), bad.sum()]
        pairs.append(row)
        print(f"  {dfm['image']}: {row['ok_before']} ok, {row['fast']} fast "
              f"(true ≥ {row['true_px_p95']:.2f} px), {row['bad']} bad", file=sys.stderr)
    print(f"\nfilters on {len(pairs)} pairs of {site.root.name} (reference {ref['image']}); "
          f"bad = error > {args.bad_px} px; median test threshold {args.median_threshold}, "
          f"ε 0.1 px")
    print(f"{'filter':<8} {'fast nodes kept ok':>20} {'bad vectors caught':>20} "
          f"{'good nodes rejected':>20}")
    summary = {}
    for name in variants:
        fk, f, bc, b = totals[name].tolist()
        gr = sum(p[name]["good_rejected"] for p in pairs)
        good = sum(p["ok_before"] - p["bad"] for p in pairs)
        summary[name] = {"fast_kept": fk, "fast": f, "bad_caught": bc, "bad": b,
                         "good_rejected": gr, "good": good}
        print(f"{name:<8} {fk:>6}/{f:<6} {100 * fk / max(f, 1):5.1f} % "
              f"{bc:>6}/{b:<6} {100 * bc / max(b, 1):5.1f} % "
              f"{gr:>6}/{good:<6} {100 * gr / max(good, 1):5.2f} %")
    return {"reference": ref["image"], "bad_px": args.bad_px,
            "median_threshold": args.median_threshold, "pairs": pairs, "summary": summary}


def table_similarity(site: Site, args) -> dict:
    from diphorm.core.dic import SIMILARITIES

    ref, later = _candidates(site, args.max_shake, "similarity")
    rows = []
    for dfm in later:
        row = {"later": dfm["image"], "reason": dfm["reason"],
               "shadow_fraction": float(dfm["shadow_fraction"]), "weather": dfm["weather"]}
        for sim in SIMILARITIES:
            r, truth = correlate(site, ref, dfm, similarity=sim)
            have = np.isfinite(truth).all(axis=1) & (r.status != "masked")
            ok = r.ok & have
            err = np.hypot(r.u - truth[:, 0], r.v - truth[:, 1])[ok]
            row[sim] = {"ok_share": float(ok.sum() / max(have.sum(), 1)),
                        "err_median_px": float(np.median(err)) if err.size else None,
                        "err_p90_px": float(np.percentile(err, 90)) if err.size else None,
                        "bad_share_of_ok": float(np.mean(err > args.bad_px)) if err.size
                        else None}
        rows.append(row)
        print(f"  {dfm['image']} ({dfm['reason']})", file=sys.stderr)
    print(f"\nsimilarity on {len(rows)} pairs of {site.root.name} (reference {ref['image']}); "
          f"bad = error > {args.bad_px} px")
    head = " ".join(f"{s + ' ok%':>10} {'med px':>7} {'p90 px':>7} {'bad%':>5}"
                    for s in SIMILARITIES)
    print(f"{'later photo':<26} {'what':<7} {head}")
    for row in rows:
        cells = []
        for s in SIMILARITIES:
            c = row[s]
            med = f"{c['err_median_px']:7.3f}" if c["err_median_px"] is not None else "    n/a"
            p90 = f"{c['err_p90_px']:7.3f}" if c["err_p90_px"] is not None else "    n/a"
            bad = (f"{100 * c['bad_share_of_ok']:5.1f}" if c["bad_share_of_ok"] is not None
                   else "  n/a")
            cells.append(f"{100 * c['ok_share']:10.1f} {med} {p90} {bad}")
        print(f"{row['later']:<26} {row['reason']:<7} {' '.join(cells)}")
    return {"reference": ref["image"], "bad_px": args.bad_px, "pairs": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site", type=Path)
    ap.add_argument("--table", choices=("filters", "similarity"), default="filters")
    ap.add_argument("--bad-px", type=float, default=0.5,
                    help="error above which a vector is bad (px, default 0.5)")
    ap.add_argument("--median-threshold", type=float, default=2.0)
    ap.add_argument("--max-shake", type=float, default=0.2,
                    help="largest camera shake of a photo used (px, truth/conditions.csv)")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args(argv)
    site = Site(args.site)
    out = table_filters(site, args) if args.table == "filters" else table_similarity(site, args)
    path = args.out or ROOT / "benchmarks" / "results" / f"bench_dic_site_{args.table}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1, default=str))
    print(f"\nwritten {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
