"""Camera-motion models on the sample site: 3D error against truth, pair by pair (issue 9).

Follows ``sample_project/run_demo.py``'s chain (calibrate from the GCPs, depth map of the first
surface epoch, undistort, correlate on the AOI with the stable mask, project, compare with the
truth) and, for each later photo, correlates it with the reference four ways:

* ``none`` — no stabilisation;
* ``translation`` — the first version's model (median translation of the anchors);
* ``rotation`` — the homography K R K⁻¹ fitted on the anchors (``--camera``);
* ``true_shake`` — the photo's true shake (``truth/conditions.csv``) removed as K R K⁻¹: the
  floor of the pair (what a perfect stabilisation gives).

Usage::

    python benchmarks/stabilise_sample_pairs.py --site /tmp/motion_site \\
        [--later CAM1_20231011_103000.jpg ...] [--min-shake-px 0.5] [--out DIR]

Without ``--later`` every photo of the surface epoch rated ≥ 3 whose true shake exceeds
``--min-shake-px`` is used. Prints a table and writes ``pairs.json`` in the output folder.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent


def _demo():
    spec = importlib.util.spec_from_file_location("run_demo", REPO / "sample_project" /
                                                  "run_demo.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def true_motion(K, ref_row, later_row):
    """CameraMotion of the true shakes: later ~ K R_l R_rᵀ K⁻¹ ref."""
    import cv2

    from diphorm.core.stabilise import CameraMotion

    def rot(row):
        return cv2.Rodrigues(np.array([float(row[f"shake_r{a}_rad"]) for a in "xyz"]))[0]

    R = rot(later_row) @ rot(ref_row).T
    rv = cv2.Rodrigues(R)[0].ravel()
    H = K @ R @ np.linalg.inv(K)
    d = np.degrees(rv)
    return CameraMotion(model="rotation", params={"rx_deg": d[0], "ry_deg": d[1],
                                                  "rz_deg": d[2]},
                        param_sigma={"rx_deg": 0.0, "ry_deg": 0.0, "rz_deg": 0.0}, H=H,
                        n_used=0, n_rejected=0, residual_rms_px=0.0, shift_px=0.0,
                        vector=rv, covariance=np.zeros((3, 3)), K=K,
                        conditioning=((K[0, 2], K[1, 2]), 1000.0))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, required=True)
    ap.add_argument("--reference", default="CAM1_20231010_103000.jpg")
    ap.add_argument("--later", nargs="*", default=None)
    ap.add_argument("--min-shake-px", type=float, default=0.5)
    ap.add_argument("--min-rating", type=int, default=3)
    ap.add_argument("--surface", type=int, default=0,
                    help="surface epoch (index in site.toml) of the reference and the pairs")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--methods", default="none,translation,rotation,true_shake")
    args = ap.parse_args(argv)
    demo = _demo()
    site_dir = args.site
    out = args.out or site_dir / "products" / "stabilise_pairs"
    out.mkdir(parents=True, exist_ok=True)

    from diphorm.core.camera import Camera, undistort_image
    from diphorm.core.dic import DicParams
    from diphorm.core.io.images import read_image
    from diphorm.core.io.nodes import write_nodes
    from diphorm.core.site import load_site
    from diphorm.core.stabilise import (
        StabiliseParams,
        correlate_stabilised,
        describe_motion,
        stabilise_pair,
    )

    site = load_site(site_dir / "site.toml")
    cam = site.cameras[0]
    images = site_dir / site.sources[0].path if site.sources else cam.images
    ref = images / args.reference
    with open(site_dir / "truth" / "conditions.csv", newline="") as f:
        cond = {r["image"]: r for r in csv.DictReader(f)}
    with open(site_dir / site.truth["labels"], newline="") as f:
        rating = {r["image"]: int(r["rating"]) for r in csv.DictReader(f)}
    e = args.surface
    start = site.surfaces[e].valid_from
    end = site.surfaces[e + 1].valid_from if len(site.surfaces) > e + 1 else None
    if args.later:
        later_names = list(args.later)
    else:
        later_names = sorted(
            n for n, r in cond.items()
            if n != args.reference and float(r["shake_px"]) > args.min_shake_px
            and rating.get(n, 0) >= args.min_rating
            and demo.photo_time(images / n, site.timezone) >= start
            and (end is None or demo.photo_time(images / n, site.timezone) < end))
    # calibration and depth map, as the demo (once)
    if not (out / "camera.json").is_file():
        demo.run("camera", "import", cam.metashape, "--out", out / "camera_metashape.json")
        demo.run("calibrate", "--image", ref, "--gcps", cam.gcps, "--crs", site.crs,
                 "--intrinsics", out / "camera_metashape.json", "--out", out / "camera.json")
    depth = out / f"depth_e{e}"
    if not depth.is_dir():
        demo.run("depthmap", "--camera", out / "camera.json", "--surface",
                 site.surfaces[e].file, "--out", depth)
    camera = Camera.load(out / "camera.json")
    K = camera.K
    ref_u = undistort_image(read_image(ref, grey=False), camera)
    aoi = read_image(cam.masks["aoi"], grey=True) > 0
    stable = read_image(cam.masks["stable"], grey=True) > 0
    dp = DicParams(patch=site.dic.get("patch", 40), spacing=site.dic.get("spacing", 40),
                   search=site.dic.get("search", 16), ncc_min=site.dic.get("ncc_min", 0.7),
                   percentile=site.dic.get("percentile", 99.0))
    methods = args.methods.split(",")
    t_ref = demo.photo_time(ref, site.timezone)
    rows = []
    for name in later_names:
        later_u = undistort_image(read_image(images / name, grey=False), camera)
        t_def = demo.photo_time(images / name, site.timezone)
        row = {"later": name, "true_shake_px": float(cond[name]["shake_px"]),
               "rating": rating.get(name)}
        for method in methods:
            t0 = time.perf_counter()
            if method == "none":
                from diphorm.core.dic import match_grid

                res, motion = match_grid(ref_u, later_u, dp, mask=aoi), None
            elif method == "true_shake":
                motion = true_motion(K, cond[args.reference], cond[name])
                res = correlate_stabilised(ref_u, later_u, motion, dp, aoi)
            else:
                motion = stabilise_pair(ref_u, later_u, camera if method == "rotation" else None,
                                        stable, StabiliseParams(model=method, max_shift_px=50),
                                        dp)
                res = correlate_stabilised(ref_u, later_u, motion, dp, aoi)
            secs = time.perf_counter() - t0
            stem = f"{Path(name).stem}_{method}"
            write_nodes(out / f"{stem}.csv", res)
            demo.run("project", "--nodes", out / f"{stem}.csv", "--depth", depth,
                     "--theta-max", site.projection.get("theta_max_deg", 70.0),
                     "--out", out / f"{stem}.gpkg")
            chk = demo.compare_with_truth(site_dir, out / f"{stem}.gpkg", t_ref, t_def)
            row[method] = {"error_mm_median": chk["error_mm_median"],
                           "error_mm_p90": chk["error_mm_p90"], "ok": chk["ok"],
                           "true_mag_mm_median": chk["true_mag_mm_median"],
                           "seconds": round(secs, 2),
                           "motion": describe_motion(motion) if motion is not None and
                           method != "true_shake" else None}
        rows.append(row)
        print(json.dumps(row), flush=True)
    (out / "pairs.json").write_text(json.dumps(rows, indent=1))
    print(f"\n{'later photo':28s} {'shake px':>8s} " + " ".join(f"{m:>18s}" for m in methods))
    for r in rows:
        cells = " ".join(f"{r[m]['error_mm_median']:8.1f} /{r[m]['error_mm_p90']:7.1f}"
                         for m in methods)
        print(f"{r['later']:28s} {r['true_shake_px']:8.2f} {cells}")
    print("(median / p90 of the 3D error against truth, mm)")
    if "rotation" in methods and "true_shake" in methods:
        ratio = [r["rotation"]["error_mm_median"] / r["true_shake"]["error_mm_median"]
                 for r in rows]
        print(f"rotation / true-shake floor (median error): max {max(ratio):.2f}, "
              f"median {np.median(ratio):.2f} over {len(rows)} pairs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
