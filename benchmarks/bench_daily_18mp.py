"""Benchmark: one daily increment of one 18-megapixel camera, end to end, as a whole process.

The sample site's photos are scaled to 5184 × 3456 px (an 18 MP APS-C camera: the camera's K
is scaled with them, its distortion kept; masks scaled by nearest neighbour; EXIF kept), so the
scene, the weather and the geometry are the site's own. The site's first days are run once
(building the depth maps and the store), then the next day's photos arrive and
``diphorm run`` is timed as the cron job runs it — without the download (a folder source): the
ingestion and rating of the day's photos, the selection, the day's pairs (correlation at 18 MP,
stabilisation, projection), the series update, and, separately, the products.

The increment's stages (wall s between the lines of ``SITE/logs/run.log`` that start them) and
the workers' CPU seconds per step (photos, stabilise, correlate, project; from the same log) are
printed beside the whole: on a shared machine the CPU seconds are the figure to compare. The
products are then timed as the day's run writes them (a second ``diphorm run``, the series
already written), each product's wall seconds from the run log's "products of CAM in …" line.

``--spacing PX`` rewrites the scaled site's ``[dic] spacing`` (default: the site's own; the
bundled site's 20 px gives 44,118 grid nodes at 18 MP, the paper-like 40 px of the
whole-command benchmark ``bench_sample14.py`` about a quarter of them); the grid's node count
is printed.

Usage: python benchmarks/bench_daily_18mp.py [--site sample_project/site] [--work DIR]
       [--days 3] [--pairing network] [--workers 2] [--spacing PX]
Prints a table; writes benchmarks/results/bench_daily_18mp.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
W, H = 5184, 3456


def _set_spacing(site: Path, spacing: int) -> None:
    """Rewrite ``[dic] spacing`` of ``site/site.toml`` (the line in the table, or a new one)."""
    import re

    f = site / "site.toml"
    text = f.read_text(encoding="utf-8")
    m = re.search(r"^\[dic\][^\[]*", text, flags=re.M)
    if m is None:
        text += f"\n[dic]\nspacing = {spacing}\n"
    else:
        table = m.group(0)
        new, count = re.subn(r"^spacing\s*=.*$", f"spacing = {spacing}", table, flags=re.M)
        if count == 0:
            new = table.replace("[dic]\n", f"[dic]\nspacing = {spacing}\n", 1)
        text = text[:m.start()] + new + text[m.end():]
    f.write_text(text, encoding="utf-8")


def _node_count(site: Path) -> int:
    """Nodes of one camera's grid on one surface epoch (the store's ``nodes`` table, after the
    first run; the largest of them)."""
    import sqlite3

    with sqlite3.connect(site / "diphorm.gpkg") as db:
        return int(db.execute("SELECT max(n) FROM (SELECT count(*) AS n FROM nodes "
                              "GROUP BY camera, epoch)").fetchone()[0] or 0)


def _scale_site(src: Path, dst: Path, days: int, spacing: int | None = None) -> list:
    """Copy the site with its photos of the first ``days`` + 1 days scaled to 18 MP (and its
    ``[dic] spacing`` set to ``spacing`` px when given); returns the photos of the last day
    (held back in ``dst/held``)."""
    import cv2
    import numpy as np
    import piexif

    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns(
        "diphorm.gpkg*", "cache", "logs", "images", "products", "incoming", "truth"))
    cam_files = sorted((dst / "cameras").glob("*.json"))
    for cf in cam_files:
        d = json.loads(cf.read_text())
        sx, sy = W / d["width"], H / d["height"]
        K0 = np.array(d["K"], float)
        K = K0.copy()
        K[0, :2] *= sx
        K[1, 1] *= sy
        # pixel centres: x' + 0.5 = sx (x + 0.5)
        K[0, 2] = sx * (K0[0, 2] + 0.5) - 0.5
        K[1, 2] = sy * (K0[1, 2] + 0.5) - 0.5
        d.update(K=K.tolist(), width=W, height=H)
        cf.write_text(json.dumps(d, indent=2))
    if spacing is not None:
        _set_spacing(dst, spacing)
    for m in (dst / "masks").glob("*.png"):
        img = cv2.imread(str(m), cv2.IMREAD_UNCHANGED)
        cv2.imwrite(str(m), cv2.resize(img, (W, H), interpolation=cv2.INTER_NEAREST))
    photos = sorted((src / "incoming").rglob("*.jpg"))
    day_names = sorted({p.name.split("_")[1] for p in photos})[: days + 1]
    held = []
    for p in photos:
        day = p.name.split("_")[1]
        if day not in day_names:
            continue
        out_dir = dst / ("held" if day == day_names[-1] else "incoming") / p.parent.name
        out_dir.mkdir(parents=True, exist_ok=True)
        img = cv2.imread(str(p))
        big = cv2.resize(img, (W, H), interpolation=cv2.INTER_CUBIC)
        ok, buf = cv2.imencode(".jpg", big, [cv2.IMWRITE_JPEG_QUALITY, 92])
        exif = piexif.load(str(p))
        exif["Exif"][piexif.ExifIFD.PixelXDimension] = W
        exif["Exif"][piexif.ExifIFD.PixelYDimension] = H
        piexif.insert(piexif.dump(exif), buf.tobytes(), str(out_dir / p.name))
        if day == day_names[-1]:
            held.append(out_dir / p.name)
    return held


def _run(site: Path, *extra) -> tuple[float, dict, float]:
    cmd = [sys.executable, "-m", "diphorm.core.cli", "run", str(site), "--json", "--quiet",
           *extra]
    t0 = time.perf_counter()
    c0 = os.times()
    out = subprocess.run(cmd, capture_output=True, text=True)
    c1 = os.times()
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit("bench_daily_18mp: diphorm run failed")
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    return wall, json.loads(out.stdout.strip().splitlines()[-1]), cpu


#: (stage, the log line that starts it); a stage ends where the next one starts
_STAGES = (("ingest", "ingesting new photos"), ("rate", "rating photo quality"),
           ("select", "selecting the best photo of each day"), ("setup", ": pairs"),
           ("pairs", "depth map "), ("series", ": time series"),
           ("collapse detection", ": collapse detection"), ("early warning", ": early warning"),
           ("end", "diphorm.run: run "))


def _log_stages(site: Path) -> tuple[dict, dict]:
    """The last run's stages from ``SITE/logs/run.log``: ``{stage: wall s}`` (between the
    lines that start them) and ``{step: worker CPU s}`` summed over its pairs."""
    import datetime as dt
    import re

    lines = (site / "logs" / "run.log").read_text(encoding="utf-8").splitlines()
    start = max(i for i, ln in enumerate(lines) if "units of work" in ln)
    seen, cpu = {}, {}
    for ln in lines[start:]:
        t = dt.datetime.strptime(ln[:23], "%Y-%m-%d %H:%M:%S,%f")
        for name, text in _STAGES:
            if text in ln and name not in seen:
                seen[name] = t
                break
        m = re.search(r"\(CPU s: (.*)\)", ln)
        if m:
            for part in m.group(1).split(", "):
                k, v = part.rsplit(" ", 1)
                cpu[k] = round(cpu.get(k, 0.0) + float(v), 3)
    names = [n for n, _ in _STAGES if n in seen]
    wall = {a: round((seen[b] - seen[a]).total_seconds(), 2) for a, b in zip(names, names[1:])}
    return wall, cpu


def _log_products(site: Path) -> dict:
    """``{product: wall s}`` of the last run's products (the run log's "products of CAM in …"
    line; the first camera's): the main process's steps, then its parts as ``here: NAME``
    and the helper process's as ``helper: NAME``."""
    import re

    lines = (site / "logs" / "run.log").read_text(encoding="utf-8").splitlines()
    found = [ln for ln in lines if re.search(r"products of \S+ in [0-9.]+ s( \(.*?\))?: ",
                                             ln)]
    if not found:
        return {}
    steps, _, parts = found[-1].split("): " if " CPU-s here): " in found[-1] else " s: ",
                                      1)[1].partition("; parts: ")
    out = {k: float(v) for k, v in (s.rsplit(" ", 1) for s in steps.split(", "))}
    for side in parts.split("; "):      # "here a 1.0, b 2.0" / "helper process (…): c 3.0"
        where, _, items = side.partition(": ") if side.startswith("helper") else \
            side.partition(" ")
        for item in filter(None, items.split(", ")):
            if item != "-":
                k, v = item.rsplit(" ", 1)
                out[f"{where.split()[0]}: {k}"] = float(v)
    return out


def _spacing(site: Path):
    """The site's ``[dic] spacing`` (None when the table does not set it)."""
    from diphorm.core.site import load_site

    return load_site(site).dic.get("spacing")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, default=HERE.parent / "sample_project" / "site")
    ap.add_argument("--work", type=Path, default=Path("/tmp/diphorm_bench_18mp"))
    ap.add_argument("--days", type=int, default=3, help="days run before the timed one")
    ap.add_argument("--pairing", default="network")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--spacing", type=int, default=None,
                    help="grid spacing px written into the scaled site's [dic] table "
                         "(default: the site's own)")
    args = ap.parse_args(argv)
    if args.spacing is not None and args.spacing < 1:
        raise SystemExit(f"--spacing must be ≥ 1 px, got {args.spacing}")
    if not (args.site / "site.toml").is_file():
        raise SystemExit(f"no site at {args.site}: run scripts/demo (or diphorm sample) first")
    print(f"scaling {args.site} to {W} x {H} px into {args.work} …", flush=True)
    t0 = time.perf_counter()
    held = _scale_site(args.site, args.work, args.days, args.spacing)
    print(f"  {time.perf_counter() - t0:.0f} s; {len(held)} photos held back for the timed day")
    common = ["--pairing", args.pairing, "--workers", str(args.workers)]
    wall0, s0, _ = _run(args.work, *common)
    nodes = _node_count(args.work)
    print(f"first {args.days} days (depth maps, {s0['pairs']} pairs): {wall0:.1f} s; grid of "
          f"{nodes} nodes (spacing {_spacing(args.work)} px)")
    for p in held:
        dst = args.work / "incoming" / p.parent.name / p.name
        shutil.move(str(p), dst)
    wall, s, cpu = _run(args.work, *common, "--no-products")
    load = os.getloadavg()[0]
    print(f"daily increment without products: {wall:.1f} s wall, {cpu:.1f} CPU-s, "
          f"{s['pairs']} pair(s), load average {load:.1f}")
    stages, worker_cpu = _log_stages(args.work)
    print("  stages (wall s, from the run's log): "
          + ", ".join(f"{k} {v:.2f}" for k, v in stages.items()))
    print("  the workers' CPU s over the pairs: "
          + ", ".join(f"{k} {v:.2f}" for k, v in worker_cpu.items()))
    # the products of the whole record, as the day's run writes them after the series (a run
    # whose series is written already writes only the products it has not written for it)
    wall_p, _, cpu_p = _run(args.work, *common)
    parts = _log_products(args.work)
    result = {"image": f"{W} x {H}", "days_before": args.days, "pairing": args.pairing,
              "spacing_px": _spacing(args.work), "nodes": nodes,
              "workers": args.workers, "increment_wall_s": round(wall, 2),
              "increment_cpu_s": round(cpu, 2), "increment_pairs": s["pairs"],
              "increment_stages_wall_s": stages, "increment_worker_cpu_s": worker_cpu,
              "increment_load_avg_1min": load,
              "products_wall_s": round(wall_p, 2), "products_cpu_s": round(cpu_p, 2),
              "products_breakdown_wall_s": parts,
              "load_avg_1min": os.getloadavg()[0]}
    print(f"products (diphorm run, the series written already): {wall_p:.1f} s wall, "
          f"{cpu_p:.1f} CPU-s")
    print("  per product (wall s, from the run's log): "
          + ", ".join(f"{k} {v:.2f}" for k, v in parts.items()))
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "bench_daily_18mp.json").write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
