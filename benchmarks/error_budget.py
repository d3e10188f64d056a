"""Error budget of one pair on the synthetic sample site: where the 3D error comes from.

The photos of a pair are rendered in memory from the site's generator (no site folder
needed), with one source of error switched on at a time, correlated with ``match_grid`` (the
site's DIC settings: 40 px patches every 20 px, ±16 px search) on the landslide's AOI, and the
pixel displacements projected on the **true** depth map with the **true** camera (so that
calibration and the reference scan are out of the way; the first row measures what the
projection itself costs). Errors are against the truth:

* px: ``|(u, v) − mean of the true (u, v) over the patch|`` (a patch measures the mean motion of
  its texture; the node-centre truth differs from it by the ``centre vs patch`` row);
* mm: ``|X(p + u) − X(p) − D(X(p))|`` with ``X`` the true surface at the reference time on the
  undistorted pixel grid and ``D`` :func:`true_displacement` (material point seen by the node
  centre, Lagrangian, from the reference time).

Rows, each adding one source to the row above (cumulative), for each pair:

==========================  ==========================================================
``projection``              the true pixel displacement (node centre) projected: the
                            monocular projection on the reference surface itself
``centre vs patch``         the node-centre truth against the patch mean (what a patch
                            can resolve of a non-uniform motion)
``clean``                   clean renders (constant diffuse light, no noise), undistorted
                            pixel grid: the renderer and the correlation
``+ sun``                   the pair's sun (both photos forced clear: direct light, cast
                            shadows, the daylight level)
``+ vegetation``            the pair's vegetation state (its phase changes every photo)
``+ weather``               the pair's weather (overcast/fog/rain/snow as scheduled)
``+ noise + JPEG``          sensor noise and JPEG (quality 92) as written in the site
``+ lens``                  rendered on the photo's (distorted) grid and undistorted with the
                            true camera (``undistort_image``, bilinear)
``… no vegetation nodes``   the last row over the nodes whose patch has no vegetation
``+ lens, cubic …``         (not cumulative) ``+ lens`` with a bicubic undistortion
==========================  ==========================================================

Camera shake is not in the table (the true shake is removed: ``shake = 0``); the stabilisation
is measured by ``core/stabilise``'s own benchmarks.

Usage::

    python benchmarks/error_budget.py [--settings sample_project/sample.toml]
                                      [--size medium] [--seed 2024] [--days 30]
                                      [--out benchmarks/results/error_budget.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROWS = ("projection", "centre vs patch", "clean", "+ sun", "+ vegetation", "+ weather",
        "+ noise + JPEG", "+ lens", "… no vegetation nodes")
#: Not cumulative: the ``+ lens`` row with a bicubic instead of a bilinear undistortion.
EXTRA = ("+ lens, cubic undistortion",)


def _pairs(params, items):
    """The pairs of the budget: (name, ref index, later index).

    The reference is the GCP photo (first day, clear, steady); ``long``: the same local time
    on the latest clear, fog-free day before the collapse at least 12 days later (like the
    demo pair); ``long, other hour``: the latest clear photo at least 12 days later taken at
    another time of day (10:00 or later); ``1 day``: the same local time the next day, whatever
    its weather;
    ``same light``: the same local time on the next day with the same weather as the
    reference.
    """
    tz = params.tz
    ref = next(i for i, it in enumerate(items) if it["gcp_photo"])
    t_ref = items[ref]["time"]
    hhmm = t_ref.astimezone(tz).strftime("%H%M")
    same = [i for i, it in enumerate(items)
            if it["time"].astimezone(tz).strftime("%H%M") == hhmm and i != ref]
    tc = params.collapse_time
    ok = [i for i in same if (tc is None or items[i]["time"] < tc)]
    clear = [i for i in ok if items[i]["cond"]["weather"] == "clear"
             and not items[i]["cond"]["fog_m"] and items[i]["cond"]["snow_cover"] == 0]
    longs = [i for i in clear
             if (items[i]["time"] - t_ref).total_seconds() >= 12 * 86400]
    other = [i for i, it in enumerate(items)
             if (tc is None or it["time"] < tc) and it["cond"]["weather"] == "clear"
             and not it["cond"]["fog_m"] and it["cond"]["snow_cover"] == 0
             and it["time"].astimezone(tz).hour >= 10
             and it["time"].astimezone(tz).strftime("%H%M") != hhmm
             and (it["time"] - t_ref).total_seconds() >= 12 * 86400]
    out = []
    if longs:
        out.append(("long", ref, longs[-1]))
    if other:
        out.append(("long, other hour", ref, other[-1]))
    if ok:
        out.append(("1 day", ref, ok[0]))
    if clear and clear[0] != (ok[0] if ok else None):
        out.append(("same light", ref, clear[0]))
    return out


def _stats(err):
    err = np.asarray(err, dtype=np.float64)
    err = err[np.isfinite(err)]
    if err.size == 0:
        return {"n": 0, "median": float("nan"), "p90": float("nan"), "rms": float("nan")}
    return {"n": int(err.size), "median": float(np.median(err)),
            "p90": float(np.percentile(err, 90)), "rms": float(np.sqrt(np.mean(err ** 2)))}


class Budget:
    """The truth of one pair and the renders of its variants."""

    def __init__(self, params, items, i_ref, i_def, dic_params):
        from diphorm.core.synthetic._model import site_model
        from diphorm.core.synthetic._motion import landslide_weight
        from diphorm.core.synthetic._terrain import MATERIALS
        from diphorm.core.synthetic._truth import true_displacement_local

        self.params, self.items, self.i_ref, self.i_def = params, items, i_ref, i_def
        self.model = m = site_model(params)
        self.scene, self.cam, self.dic = m.scene, m.camera, dic_params
        sc, cam = self.scene, self.cam
        sc.ensure_texture()
        W, H = cam.width, cam.height
        self.t_ref, self.t_def = items[i_ref]["time"], items[i_def]["time"]
        ref = sc.reference(0, False)
        hit = ref["hit"]
        _, Xe, _, _ = sc.surface_state(ref, params.days_since_t0(self.t_ref))
        d = true_displacement_local(m, Xe, self.t_def, self.t_ref)
        p0, _ = cam.project(Xe, False)
        p1, _ = cam.project(Xe + d, False)
        U = np.full((H * W, 2), np.nan)
        U[hit] = p1 - p0
        self.U = U.reshape(H, W, 2)
        X = np.full((H * W, 3), np.nan)
        X[hit] = Xe
        self.X = X.reshape(H, W, 3)
        aoi = np.zeros(H * W, bool)
        aoi[hit] = landslide_weight(Xe[:, 0], Xe[:, 1]) > 0.02
        self.aoi = aoi.reshape(H, W)
        veg = np.zeros(H * W, bool)
        veg[hit] = m.terrain.material(Xe[:, 0], Xe[:, 1], 0) == MATERIALS["vegetation"]
        self.veg = veg.reshape(H, W)

    # ------------------------------------------------------------------ images
    def image(self, i, variant):
        import cv2

        from diphorm.core.synthetic._render import Conditions

        sc, it = self.scene, self.items[i]
        cond = dict(it["cond"], shake=(0.0, 0.0, 0.0))
        if variant == "clean":
            return sc.render_grey(it["time"], distorted=False) * np.float32(400.0)
        ref_cond = self.items[self.i_ref]["cond"]
        base = dict(weather="clear", fog_m=None, rain=0.0, snow_cover=0.0, obstruction=None,
                    veg_phase=ref_cond["veg_phase"], noise=False, glare=False)
        lens = variant.startswith("+ lens")
        if variant in ("+ vegetation", "+ weather", "+ noise + JPEG") or lens:
            base["veg_phase"] = cond["veg_phase"]
        if variant in ("+ weather", "+ noise + JPEG") or lens:
            base.update({k: cond[k] for k in ("weather", "fog_m", "rain", "snow_cover")})
            base["glare"] = True
        if variant == "+ noise + JPEG" or lens:
            base["noise"] = True
        distorted = lens
        bgr = sc.render(it["time"], Conditions(**base), distorted=distorted, seed=i)
        if variant == "+ noise + JPEG" or lens:
            ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 92])
            bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        if distorted:
            from diphorm.core.camera._undistort import undistort_image

            bgr = undistort_image(bgr, self.true_camera(),
                                  interpolation="cubic" if "cubic" in variant else "linear")
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY).astype(np.float32)

    def true_camera(self):
        from diphorm.core.camera import Camera

        cam = self.cam
        R_w, C_w = self.model.world_pose()
        return Camera.from_centre(cam.K, cam.dist, R_w, C_w, cam.width, cam.height,
                                  crs=self.params.crs, label="true")

    # ------------------------------------------------------------------ errors
    def _sample(self, field, x, y):
        """Bilinear sample of an (H, W, C) float field at (x, y); NaN propagates."""
        H, W = field.shape[:2]
        x = np.clip(x, 0, W - 1.001)
        y = np.clip(y, 0, H - 1.001)
        j, i = np.floor(x).astype(int), np.floor(y).astype(int)
        tx, ty = (x - j)[:, None], (y - i)[:, None]
        a = field[i, j] * (1 - tx) + field[i, j + 1] * tx
        b = field[i + 1, j] * (1 - tx) + field[i + 1, j + 1] * tx
        return a * (1 - ty) + b * ty

    def _patch_mean(self, field, x, y):
        k = self.dic.patch
        top = np.floor(y - (k - 1) / 2.0 + 0.5).astype(int)
        left = np.floor(x - (k - 1) / 2.0 + 0.5).astype(int)
        out = []
        valid = np.isfinite(field[..., 0]).astype(np.float64)
        S = np.pad(valid, ((1, 0), (1, 0))).cumsum(0).cumsum(1)
        n = S[top + k, left + k] - S[top, left + k] - S[top + k, left] + S[top, left]
        for c in range(field.shape[2]):
            S = np.pad(np.nan_to_num(field[..., c]), ((1, 0), (1, 0))).cumsum(0).cumsum(1)
            out.append((S[top + k, left + k] - S[top, left + k] - S[top + k, left]
                        + S[top, left]) / np.maximum(n, 1))
        return np.stack(out, axis=1), n

    def _has_veg(self, x, y):
        k = self.dic.patch
        top = np.floor(y - (k - 1) / 2.0 + 0.5).astype(int)
        left = np.floor(x - (k - 1) / 2.0 + 0.5).astype(int)
        S = np.pad(self.veg.astype(np.float64), ((1, 0), (1, 0))).cumsum(0).cumsum(1)
        return (S[top + k, left + k] - S[top, left + k] - S[top + k, left] + S[top, left]) > 0

    def mm_error(self, x, y, uv):
        """3D error (mm) of pixel displacements projected on the true surface."""
        from diphorm.core.synthetic._truth import true_displacement_local

        X0 = self._sample(self.X, x, y)
        X1 = self._sample(self.X, x + uv[:, 0], y + uv[:, 1])
        d = true_displacement_local(self.model, X0, self.t_def, self.t_ref)
        return 1000.0 * np.linalg.norm(X1 - X0 - d, axis=1), 1000.0 * np.linalg.norm(d, axis=1)

    def nodes(self):
        """Node centres of the DIC grid inside the AOI (as match_grid lays them out)."""
        from diphorm.core.dic._match import grid_layout

        H, W = self.aoi.shape
        tops, lefts = grid_layout(H, W, self.dic)
        half = (self.dic.patch - 1) / 2.0
        y = np.repeat(tops, lefts.size) + half
        x = np.tile(lefts, tops.size) + half
        inside = self.aoi[np.floor(y + 0.5).astype(int), np.floor(x + 0.5).astype(int)]
        return x[inside], y[inside]

    def run(self, rows=ROWS):
        from diphorm.core.dic import match_grid

        out = {}
        x, y = self.nodes()
        centre = self._sample(self.U, x, y)
        mean, _ = self._patch_mean(self.U, x, y)
        good = np.all(np.isfinite(centre), axis=1) & np.all(np.isfinite(mean), axis=1)
        e_mm, mag = self.mm_error(x[good], y[good], centre[good])
        out["projection"] = dict(px=_stats(np.zeros(good.sum())), mm=_stats(e_mm),
                                 truth_px=float(np.median(np.hypot(*mean[good].T))),
                                 truth_mm=float(np.median(mag)))
        e_px = np.hypot(*(centre[good] - mean[good]).T)
        e_mm, _ = self.mm_error(x[good], y[good], mean[good])
        out["centre vs patch"] = dict(px=_stats(e_px), mm=_stats(e_mm))
        for row in rows[2:-1] + EXTRA:
            t0 = time.process_time()
            A, B = self.image(self.i_ref, row), self.image(self.i_def, row)
            r = match_grid(A, B, self.dic, mask=self.aoi)
            ok = r.ok
            xs, ys, uv = r.x[ok], r.y[ok], np.column_stack([r.u[ok], r.v[ok]])
            m, _ = self._patch_mean(self.U, xs, ys)
            e_px = np.hypot(*(uv - m).T)
            e_mm, _ = self.mm_error(xs, ys, uv)
            out[row] = dict(px=_stats(e_px), mm=_stats(e_mm), ok=int(ok.sum()),
                            nodes=int((r.status != "masked").sum()),
                            cpu_s=round(time.process_time() - t0, 1))
            if row == rows[-2]:
                nv = ~self._has_veg(xs, ys)
                out[rows[-1]] = dict(px=_stats(e_px[nv]), mm=_stats(e_mm[nv]), ok=int(nv.sum()))
            print(f"  {row:24s} px median {out[row]['px']['median']:.4f}  mm median "
                  f"{out[row]['mm']['median']:.2f}", file=sys.stderr, flush=True)
        return out


def main(argv=None) -> int:
    from diphorm.core.dic._params import DicParams
    from diphorm.core.synthetic import load_generator_settings, site_params
    from diphorm.core.synthetic._weather import schedule

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settings", type=Path, default=None,
                    help="generator settings TOML (e.g. sample_project/sample.toml); "
                         "overrides --size/--days")
    ap.add_argument("--size", default="medium")
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--days", type=int, default=30)
    ap.add_argument("--out", type=Path,
                    default=Path(__file__).resolve().parent / "results" / "error_budget.json")
    args = ap.parse_args(argv)
    if args.settings is not None:
        params = load_generator_settings(args.settings)
    else:
        params = site_params(args.size, days=args.days, seed=args.seed)
    args.size, args.seed = params.size, params.seed
    items = schedule(params)
    dic = DicParams(patch=40, spacing=20, search=16)
    results = {"site": {"size": args.size, "seed": args.seed, "width": params.width,
                        "height": params.height}, "pairs": {}}
    t_start = time.perf_counter()
    for name, i, j in _pairs(params, items):
        a, b = items[i], items[j]
        print(f"pair {name}: {a['name']} ({a['cond']['weather']}) → {b['name']} "
              f"({b['cond']['weather']})", file=sys.stderr, flush=True)
        res = Budget(params, items, i, j, dic).run()
        res["photos"] = [a["name"], b["name"]]
        res["weather"] = [a["cond"]["weather"], b["cond"]["weather"]]
        res["days"] = round((b["time"] - a["time"]).total_seconds() / 86400.0, 2)
        results["pairs"][name] = res
    results["seconds"] = round(time.perf_counter() - t_start, 1)
    # table
    pairs = list(results["pairs"])
    head = "| source (cumulative) | " + " | ".join(
        f"{p}: px med / p90 | {p}: mm med / p90" for p in pairs) + " |"
    print(f"\nError budget, {args.size} site ({params.width} × {params.height} px), seed "
          f"{args.seed}; DIC 40 px patches every 20 px; true camera and true depth map")
    for p in pairs:
        r = results["pairs"][p]
        print(f"  {p}: {r['photos'][0]} → {r['photos'][1]} ({r['days']} days, "
              f"{r['weather'][0]} → {r['weather'][1]}), true motion median "
              f"{r['projection']['truth_px']:.3f} px = {r['projection']['truth_mm']:.1f} mm")
    print(head)
    print("|---|" + "---|---|" * len(pairs))
    for row in ROWS + EXTRA:
        cells = []
        for p in pairs:
            r = results["pairs"][p][row]
            cells.append(f"{r['px']['median']:.3f} / {r['px']['p90']:.3f}")
            cells.append(f"{r['mm']['median']:.1f} / {r['mm']['p90']:.1f}")
        print(f"| {row} | " + " | ".join(cells) + " |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2))
    print(f"\nJSON: {args.out} ({results['seconds']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
