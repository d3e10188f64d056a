"""The main job on the bundled sample site: from photos to metric 3D displacements.

Runs the ``diphorm`` command line step by step, printing each command as a user would type it,
and checks the result against the synthetic site's truth:

1. generate the sample site (``diphorm sample``, from ``sample_project/sample.toml``) unless
   it is already there;
2. import the Metashape camera as the start and calibrate it from the GCPs (``calibrate``);
3. build the depth map of the first surface epoch from its LAZ scan (``depthmap``);
4. pick two photos of that epoch (until the quality stage exists: the photos the truth labels
   rate 5 — the first of the record and the last before the collapse), undistort them
   (``undistort``);
5. correlate them on the AOI (``dic``) and project the pixel displacements to metres on the
   depth map (``project``);
6. compare every ok node with the true 3D displacement and write ``summary.json``.

Usage: python sample_project/run_demo.py [--site DIR] [--out DIR] [--regenerate]
(``scripts/demo`` installs the core environment and runs this.)
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path
from zoneinfo import ZoneInfo

HERE = Path(__file__).resolve().parent
DIPHORM = [sys.executable, "-m", "diphorm.core.cli"]


def run(*args: str, show_progress: bool = False) -> dict:
    """Run one ``diphorm`` command with --json; print it; return its JSON summary.

    ``show_progress``: the command's stderr (its progress on a terminal) goes to ours.
    """
    shown = " ".join(shlex.quote(str(a)) for a in args)
    print(f"\n$ diphorm {shown}", flush=True)
    t0 = time.perf_counter()
    out = subprocess.run([*DIPHORM, *map(str, args), "--json"], stdout=subprocess.PIPE,
                         stderr=None if show_progress else subprocess.PIPE, text=True)
    if out.returncode != 0:
        sys.stderr.write(out.stderr or "")
        raise SystemExit(f"demo: 'diphorm {args[0]}' failed (exit {out.returncode})")
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"  done in {time.perf_counter() - t0:.1f} s")
    return summary


def photo_time(path: Path, tz: str) -> dt.datetime:
    """EXIF DateTimeOriginal (local camera time) → aware UTC datetime."""
    import piexif

    raw = piexif.load(str(path))["Exif"][piexif.ExifIFD.DateTimeOriginal].decode()
    local = dt.datetime.strptime(raw, "%Y:%m:%d %H:%M:%S").replace(tzinfo=ZoneInfo(tz))
    return local.astimezone(dt.timezone.utc)


def pick_pair(site, images: Path) -> tuple[Path, Path]:
    """First and last photo rated 5 by the truth labels inside the first surface epoch."""
    labels = site.root / site.truth["labels"]
    with open(labels, newline="") as f:
        good = sorted(r["image"] for r in csv.DictReader(f) if int(r["rating"]) == 5)
    end = site.surfaces[1].valid_from if len(site.surfaces) > 1 else None
    inside = [images / g for g in good
              if end is None or photo_time(images / g, site.timezone) < end]
    if len(inside) < 2:
        raise SystemExit("demo: fewer than two good photos in the first surface epoch")
    return inside[0], inside[-1]


def compare_with_truth(site_dir: Path, nodes3d: Path, t_ref, t_def) -> dict:
    """Measured 3D displacement of the ok nodes against the generator's truth (mm)."""
    import geopandas as gpd
    import numpy as np

    from diphorm.core.synthetic import true_displacement

    gdf = gpd.read_file(nodes3d)
    ok = gdf[gdf["status"] == "ok"]
    xyz = ok[["E", "N", "H"]].to_numpy(np.float64)
    truth_mm = 1000.0 * true_displacement(site_dir, xyz, t_def, t_ref)
    meas_mm = ok[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64)
    keep = np.all(np.isfinite(truth_mm), axis=1)
    err = np.linalg.norm(meas_mm[keep] - truth_mm[keep], axis=1)
    mag = np.linalg.norm(truth_mm[keep], axis=1)
    sigma = ok["sigma_mm"].to_numpy(np.float64)[keep]
    return {
        "nodes": int(len(gdf)),
        "ok": int(len(ok)),
        "statuses": gdf["status"].value_counts().to_dict(),
        "true_mag_mm_median": float(np.median(mag)),
        "true_mag_mm_max": float(mag.max()),
        "error_mm_median": float(np.median(err)),
        "error_mm_p90": float(np.percentile(err, 90)),
        "sigma_mm_median": float(np.median(sigma)),
        "within_3sigma": float(np.mean(err <= 3 * np.sqrt(3) * sigma)),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, default=HERE / "site", help="site folder")
    ap.add_argument("--settings", type=Path, default=HERE / "sample.toml")
    ap.add_argument("--out", type=Path, default=None, help="products (default SITE/products/demo)")
    ap.add_argument("--regenerate", action="store_true", help="generate the site again")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    site_dir = args.site
    if args.regenerate or not (site_dir / "site.toml").is_file():
        run("sample", site_dir, "--settings", args.settings, "--preview", show_progress=True)
    else:
        print(f"demo: using the existing site {site_dir} (--regenerate to make it again)")

    from diphorm.core.site import load_site

    site = load_site(site_dir / "site.toml")
    cam = site.cameras[0]
    out = args.out or site_dir / "products" / "demo"
    out.mkdir(parents=True, exist_ok=True)
    images = site_dir / site.sources[0].path if site.sources else cam.images
    ref, dfm = pick_pair(site, images)
    t_ref, t_def = photo_time(ref, site.timezone), photo_time(dfm, site.timezone)
    print(f"demo: reference {ref.name} ({t_ref:%Y-%m-%d %H:%M} UTC), "
          f"later {dfm.name} ({t_def:%Y-%m-%d %H:%M} UTC)")

    start = run("camera", "import", cam.metashape, "--out", out / "camera_metashape.json")
    calib = run("calibrate", "--image", ref, "--gcps", cam.gcps, "--crs", site.crs,
                "--intrinsics", start["out"] if "out" in start else out / "camera_metashape.json",
                "--out", out / "camera.json", "--report", out / "calibration.png",
                "--layer", out / "camera.gpkg")
    depth = run("depthmap", "--camera", out / "camera.json", "--surface",
                site.surfaces[0].file, "--out", out / "depth_e0", "--figures")
    run("undistort", out / "camera.json", ref, out / "reference_undistorted.png")
    run("undistort", out / "camera.json", dfm, out / "later_undistorted.png")
    dic = run("dic", out / "reference_undistorted.png", out / "later_undistorted.png",
              "--mask", cam.masks["aoi"], "--stable-mask", cam.masks["stable"],
              "--patch", site.dic.get("patch", 40),
              "--spacing", site.dic.get("spacing", 40), "--search", site.dic.get("search", 16),
              "--out", out / "nodes.csv", "--plot", out / "displacement_px.png")
    proj = run("project", "--nodes", out / "nodes.csv", "--depth", out / "depth_e0",
               "--theta-max", site.projection.get("theta_max_deg", 70.0),
               "--out", out / "nodes3d.gpkg")
    check = compare_with_truth(site_dir, out / "nodes3d.gpkg", t_ref, t_def)
    summary = {
        "site": str(site_dir), "reference": ref.name, "later": dfm.name,
        "days": round((t_def - t_ref).total_seconds() / 86400, 2),
        "calibration_rmse_px": calib.get("rmse_px"), "camera_centre": calib.get("camera_centre"),
        "depth_valid_fraction": depth.get("fraction_valid"),
        "dic": {k: dic.get(k) for k in ("nodes", "ok", "median_ncc", "seconds", "camera_motion")},
        "projection": {k: proj.get(k) for k in ("nodes", "ok", "median_mag_mm")},
        "truth_check": check, "seconds": round(time.perf_counter() - t_start, 1),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print("\n=== DIPHORM demo: measured vs true 3D displacement (ok nodes)")
    print(f"  {check['ok']} of {check['nodes']} nodes ok over {summary['days']} days; "
          f"true |d| median {check['true_mag_mm_median']:.1f} mm, max "
          f"{check['true_mag_mm_max']:.1f} mm")
    print(f"  error |measured − true|: median {check['error_mm_median']:.1f} mm, "
          f"90th percentile {check['error_mm_p90']:.1f} mm "
          f"(median 1σ {check['sigma_mm_median']:.1f} mm per component)")
    print(f"  products in {out}: nodes3d.gpkg (open in QGIS), displacement_px.png, "
          f"depth_e0/, camera.gpkg, calibration.png, summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
