"""Benchmark: the monitoring run as the user runs it — ``diphorm run`` as a whole process.

1. Reprocessing: one synthetic site of D days (tiny preset: 480 × 320 px, 2 photos a day, so that
   300 days generate in minutes), reprocessed from an empty store up to day 30, 100 and 300
   (``--to``): the cost must grow linearly with the days; the table gives the slope (s/day) and
   the intercept (fixed costs: start-up, depth maps of the two surface epochs).
2. The daily increment: the same site with its last day held back, run once, then the last
   day's photos arrive and the run is timed again — what a cron job pays every day.

Usage: python benchmarks/bench_run.py [--days 300] [--site DIR] [--workers 2] [--pairing network]
Prints a table and writes benchmarks/results/bench_run.json.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DIPHORM = [sys.executable, "-m", "diphorm.core.cli"]


def _copy(src: Path, dst: Path) -> Path:
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("diphorm.gpkg*", "logs", "images",
                                                            "products"))
    return dst


def _timed(cmd) -> tuple[float, dict]:
    t0 = time.perf_counter()
    c0 = os.times()
    out = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    c1 = os.times()
    _timed.cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"bench_run: {' '.join(cmd[2:5])} failed")
    return wall, json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=int, default=300)
    ap.add_argument("--site", type=Path, default=Path("/tmp/diphorm_bench_run_site"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--pairing", default="network")
    ap.add_argument("--steps", default="30,100,300")
    args = ap.parse_args(argv)
    steps = [int(s) for s in args.steps.split(",") if int(s) <= args.days]
    src = args.site
    if not (src / "site.toml").is_file():
        print(f"generating a tiny site of {args.days} days into {src} …", flush=True)
        t0 = time.perf_counter()
        subprocess.run([*DIPHORM, "sample", str(src), "--size", "tiny", "--days",
                        str(args.days), "--seed", "11", "--json", "--quiet"], check=True,
                       stdout=subprocess.DEVNULL)
        print(f"  {time.perf_counter() - t0:.0f} s")
    from diphorm.core.site import load_site

    site = load_site(src)
    start = site.surfaces[0].valid_from.astimezone(site.tz).date()
    # the depth maps are the same for every step: build them once (cache/), as a site does
    rows = []
    cache = src / "cache"
    for n in steps:
        work = _copy(src, src.parent / f"{src.name}_run{n}")
        if cache.is_dir():
            shutil.copytree(cache, work / "cache", dirs_exist_ok=True)
        to = (start + dt.timedelta(days=n - 1)).isoformat()
        wall, s = _timed([*DIPHORM, "run", str(work), "--to", to, "--json", "--quiet",
                          "--workers", str(args.workers), "--pairing", args.pairing])
        if not cache.is_dir() and (work / "cache").is_dir():
            shutil.copytree(work / "cache", cache)
        rows.append({"days": n, "selected_days": s["days"], "pairs": s["pairs"],
                     "wall_s": round(wall, 2), "cpu_s": round(_timed.cpu, 2),
                     "run_s": s["seconds"]})
        print(f"  --to day {n:>4}: {s['days']:>4} days, {s['pairs']:>5} pairs, "
              f"{wall:7.1f} s wall, {_timed.cpu:7.1f} CPU-s", flush=True)
    # linear fit of wall time on days
    import numpy as np

    d = np.array([r["days"] for r in rows], float)
    # CPU time: the wall time of a shared machine says more about the others' load
    w = np.array([r["cpu_s"] for r in rows], float)
    slope, icpt = np.polyfit(d, w, 1) if len(rows) >= 2 else (float("nan"), float("nan"))
    resid = w - (slope * d + icpt)
    # daily increment: everything up to the last day, then the last day
    last = steps[-1]
    work = _copy(src, src.parent / f"{src.name}_daily")
    if cache.is_dir():
        shutil.copytree(cache, work / "cache", dirs_exist_ok=True)
    to_prev = (start + dt.timedelta(days=last - 2)).isoformat()
    _timed([*DIPHORM, "run", str(work), "--to", to_prev, "--json", "--quiet",
            "--workers", str(args.workers), "--pairing", args.pairing])
    to_last = (start + dt.timedelta(days=last - 1)).isoformat()
    daily_wall, ds = _timed([*DIPHORM, "run", str(work), "--to", to_last, "--json", "--quiet",
                             "--workers", str(args.workers), "--pairing", args.pairing])
    result = {"steps": rows, "slope_cpu_s_per_day": round(float(slope), 3),
              "intercept_s": round(float(icpt), 2),
              "max_residual_s": round(float(np.abs(resid).max()), 2),
              "daily_increment": {"wall_s": round(daily_wall, 2), "pairs": ds["pairs"]},
              "pairing": args.pairing, "workers": args.workers,
              "image": "480 x 320 (tiny preset)", "load_avg_1min": os.getloadavg()[0]}
    print("\nreprocessing (whole `diphorm run` process, fresh store):")
    print("  days  selected  pairs   wall s    CPU s")
    for r in rows:
        print(f"  {r['days']:>4}  {r['selected_days']:>8}  {r['pairs']:>5}  {r['wall_s']:>7.1f}"
              f"  {r['cpu_s']:>7.1f}")
    print(f"  linear fit of the CPU time: {slope:.3f} CPU-s/day + {icpt:.1f} s (largest "
          f"residual {np.abs(resid).max():.1f} s)")
    print(f"daily increment (one new day after {last - 1}): {daily_wall:.1f} s, "
          f"{ds['pairs']} pairs")
    out = HERE / "results"
    out.mkdir(exist_ok=True)
    (out / "bench_run.json").write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
