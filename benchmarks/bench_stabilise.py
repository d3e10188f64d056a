"""Cost of the stabilisation on an 18 MP pair, and the large-shake path vs a dense search.

(a) **Cost beyond the correlation**: a 5184 × 3456 px 1/f texture seen by a camera turned by
(0.02°, 0.06°, −0.03°) (a 2.5 px shake at the centre, like the sample site's pair; f = 5579 px,
a 24 mm lens on APS-C). The anchors are the left 30 % of the photo, the AOI the rest. Timed
separately: the anchors' and the AOI's correlation (``match_grid``, what any stabilisation
needs), and what the stabilisation adds: the coarse estimate on reduced images, the model fit
(rotation) and the removal position by position (``remove_motion``).

(b) **Large shake**: the same texture turned by a pan/tilt of (24, −18) px at the centre
(30 px) plus a 0.1° roll. The anchors are measured (1) through the coarse path (coarse
estimate, then ±4 px search around each node's prediction) and (2) by a dense ±40 px search
(no prediction), each followed by the rotation fit. Reported: time and the error of the fitted
camera motion against the true one (max over the image corners and centre, px).

    .venv-core/bin/python benchmarks/bench_stabilise.py [--repeat 2] [--size 5184x3456]

Writes benchmarks/results/bench_stabilise.json. Timings on a shared 2-core machine vary by 2×.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def turned(img, K, angles_deg):
    """The photo of a camera turned by ``angles_deg`` (later pixel p shows ref at H⁻¹ p)."""
    import cv2

    R = cv2.Rodrigues(np.radians(angles_deg))[0]
    Hm = K @ R @ np.linalg.inv(K)
    out = cv2.warpPerspective(img, Hm, (img.shape[1], img.shape[0]), flags=cv2.INTER_CUBIC,
                              borderMode=cv2.BORDER_REFLECT)
    return out, Hm


def best(fn, repeat):
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, min(times)


def motion_error(motion, Hm, w, h):
    from diphorm.core.stabilise import homography_apply

    xs = np.array([0.0, w - 1.0, 0.0, w - 1.0, (w - 1) / 2.0])
    ys = np.array([0.0, 0.0, h - 1.0, h - 1.0, (h - 1) / 2.0])
    du, dv = motion.predict(xs, ys)
    tx, ty = homography_apply(Hm, xs, ys)
    return float(np.max(np.hypot(du - (tx - xs), dv - (ty - ys))))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--size", default="5184x3456")
    args = ap.parse_args(argv)
    w, h = map(int, args.size.lower().split("x"))

    from diphorm.core.dic import DicParams, match_grid
    from diphorm.core.dic._synthetic import fractal_texture
    from diphorm.core.stabilise import (
        StabiliseParams,
        coarse_motion,
        estimate_motion,
        motion_gradient,
        remove_motion,
        stabilise_pair,
    )
    from diphorm.core.stabilise._pair import WARP_VARIATION_PX

    f = 24.0 / 22.3 * w
    K = np.array([[f, 0, (w - 1) / 2 + 3.1], [0, f, (h - 1) / 2 - 2.4], [0, 0, 1.0]])
    t0 = time.perf_counter()
    ref = np.clip(fractal_texture((h, w), seed=5), 0, 255).astype(np.float32)
    print(f"texture {w}×{h}: {time.perf_counter() - t0:.1f} s", flush=True)
    stable = np.zeros((h, w), bool)
    stable[:, : int(0.3 * w)] = True
    aoi = ~stable
    dp = DicParams()  # 40 px patches and grid, ±16 px search
    results = {"size": [w, h], "machine": platform.processor() or platform.machine()}

    # ---------------------------------------------------------------- (a) cost
    later, Hm = turned(ref, K, (0.02, 0.06, -0.03))
    anchors, t_anchor = best(lambda: match_grid(ref, later, dp, mask=stable), args.repeat)
    nodes, t_aoi = best(lambda: match_grid(ref, later, dp, mask=aoi), args.repeat)
    coarse, t_coarse = best(lambda: coarse_motion(ref, later, stable, K), args.repeat)
    motion, t_fit = best(lambda: estimate_motion(anchors, K, "rotation", image_size=(w, h)),
                         args.repeat)
    _, t_remove = best(lambda: remove_motion(nodes, motion), args.repeat)
    extra = t_coarse + t_fit + t_remove
    a = {"anchors": int(anchors.ok.sum()), "aoi_nodes": int(nodes.ok.sum()),
         "t_correlate_anchors_s": t_anchor, "t_correlate_aoi_s": t_aoi,
         "t_coarse_s": t_coarse, "t_fit_s": t_fit, "t_remove_s": t_remove,
         "t_beyond_correlation_s": extra, "residual_rms_px": motion.residual_rms_px,
         "motion_error_px": motion_error(motion, Hm, w, h),
         "variation_half_patch_px": motion_gradient(motion, (w, h)) * dp.patch / 2}
    results["cost"] = a
    print("\n(a) cost of the stabilisation on top of the correlation "
          f"({a['anchors']} anchors, {a['aoi_nodes']} AOI nodes)")
    print(f"  correlation: anchors {t_anchor:.2f} s, AOI {t_aoi:.2f} s")
    print(f"  coarse estimate {t_coarse:.3f} s + rotation fit {t_fit:.3f} s + removal "
          f"{t_remove:.3f} s = {extra:.3f} s (target ≤ 0.3 s)")
    print(f"  fit: residual {motion.residual_rms_px:.4f} px RMS; camera motion error "
          f"{a['motion_error_px']:.4f} px; variation across half a patch "
          f"{a['variation_half_patch_px']:.4f} px (warp pass "
          f"{'on' if a['variation_half_patch_px'] > WARP_VARIATION_PX else 'off'} in "
          "stabilise_pair)")

    # ---------------------------------------------------------------- (b) large shake
    pan = np.degrees(np.arctan(24.0 / f))
    tilt = np.degrees(np.arctan(18.0 / f))
    later, Hm = turned(ref, K, (tilt, pan, 0.1))

    def fit(a):
        return estimate_motion(a, K, "rotation", image_size=(w, h), max_shift_px=100)

    def coarse_path():
        c = coarse_motion(ref, later, stable, K)
        return fit(match_grid(ref, later, DicParams(search=4, percentile=100.0), mask=stable,
                              initial=c.predict))

    def dense(levels):
        return lambda: fit(match_grid(ref, later, DicParams(search=40, percentile=100.0,
                                                            coarse_levels=levels), mask=stable))

    paths = {"coarse + ±4 px search": coarse_path,
             "dense ±40 px (half-res search)": dense(1),
             "dense ±40 px (exhaustive)": dense(0)}
    b = {"shift_px": None, "paths": {}}
    for name, fn in paths.items():
        m, t = best(fn, args.repeat if "exhaustive" not in name else 1)
        b["shift_px"] = m.shift_px
        b["paths"][name] = {"seconds": t, "n_used": m.n_used,
                            "residual_rms_px": m.residual_rms_px,
                            "motion_error_px": motion_error(m, Hm, w, h)}
        first = m
    # the remap pass that follows any of them when the motion varies across a patch
    sp = StabiliseParams(max_shift_px=100)
    m_full, t_full = best(lambda: stabilise_pair(ref, later, K, stable, sp,
                                                 DicParams(search=4)), args.repeat)
    b["with_remap_pass"] = {"seconds": t_full, "residual_rms_px": m_full.residual_rms_px,
                            "motion_error_px": motion_error(m_full, Hm, w, h),
                            "variation_half_patch_px": motion_gradient(first, (w, h)) * 20}
    results["large_shake"] = b
    print(f"\n(b) a {b['shift_px']:.1f} px shake (30 px pan/tilt at the centre + 0.1° roll): "
          "anchors + rotation fit")
    print(f"  {'path':32s} {'seconds':>8s} {'anchors':>8s} {'resid px':>9s} {'err px':>8s}")
    for name, r in b["paths"].items():
        print(f"  {name:32s} {r['seconds']:8.2f} {r['n_used']:8d} {r['residual_rms_px']:9.4f} "
              f"{r['motion_error_px']:8.4f}")
    r = b["with_remap_pass"]
    print(f"  {'coarse path + remap pass':32s} {r['seconds']:8.2f} {'':8s} "
          f"{r['residual_rms_px']:9.4f} {r['motion_error_px']:8.4f}")
    print(f"  (the motion varies by {r['variation_half_patch_px']:.3f} px across half a patch: "
          "stabilise_pair remaps the later photo and measures the anchors again)")
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_stabilise.json").write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
