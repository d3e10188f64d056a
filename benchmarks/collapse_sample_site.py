"""Collapse detection on a synthetic site's photos, against its known collapse.

Photos rated ≥ ``--min-rating`` (truth/labels.csv, the stand-in for the quality stage) are
undistorted with the true camera and given to :func:`detect_collapses` with the AOI mask; the
true scar is where the depth maps of epochs e0 and e1 differ by more than 0.5 m. Prints one
row per event (bracket, IoU with the scar, whether it brackets the true collapse time) and
writes ``collapse_summary.json`` into OUT.

    python benchmarks/collapse_sample_site.py SITE OUT [--min-rating 3]
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import time
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    import cv2

    from diphorm.core.analysis import detect_collapses, locate_collapse
    from diphorm.core.camera import Camera, undistort_image
    from diphorm.core.io.rasters import read_raster

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site")
    ap.add_argument("out")
    ap.add_argument("--min-rating", type=int, default=3)
    a = ap.parse_args(argv)
    site = Path(a.site)
    cam = Camera.load(next((site / "cameras").glob("*.json")))
    label = cam.label or "cam1"
    lab = {r["image"]: int(r["rating"]) for r in csv.DictReader(open(site / "truth/labels.csv"))}
    rows = [r for r in csv.DictReader(open(site / "truth/conditions.csv"))
            if lab[r["image"]] >= a.min_rating]

    def utc(s):
        return dt.datetime.strptime(s, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=dt.timezone.utc)

    times = [utc(r["datetime_utc"]) for r in rows]
    folder = site / "incoming" / label
    imgs = [(lambda p=folder / r["image"]: undistort_image(cv2.imread(str(p)), cam))
            for r in rows]
    aoi = cv2.imread(str(site / "masks" / f"{label}_aoi.png"), 0) > 0
    t0 = time.perf_counter()
    events = detect_collapses(imgs, times, valid=aoi)
    seconds = time.perf_counter() - t0
    truth = json.loads((site / "truth/site_truth.json").read_text())
    tc = utc(truth["collapse_utc"])
    e0, _ = read_raster(site / "truth/depth/e0/xyz.tif")
    e1, _ = read_raster(site / "truth/depth/e1/xyz.tif")
    scar = np.linalg.norm(e1 - e0, axis=0) > 0.5
    out = []
    print(f"{'photo':<28}{'before → after (UTC)':<36}{'area px':>8}{'IoU':>7}  true bracket")
    for e in events:
        iou = float((e.mask & scar).sum() / (e.mask | scar).sum())
        hit = e.time_before_utc < tc <= e.time_after_utc
        locate_collapse(e, np.moveaxis(e0, 0, -1))
        d = e.to_dict()
        d.update(photo=rows[e.index]["image"], iou_with_scar=round(iou, 3), brackets_true=hit)
        out.append(d)
        print(f"{rows[e.index]['image']:<28}{d['time_before_utc']} → {d['time_after_utc']}"
              f"{e.area_px:>8}{iou:>7.3f}  {hit}")
    found = [d for d in out if d["brackets_true"] and d["iou_with_scar"] > 0.1]
    summary = {"photos": len(rows), "collapse_utc": truth["collapse_utc"],
               "scar_px": int(scar.sum()), "events": out, "found": bool(found),
               "false_events": len(out) - len(found), "seconds": round(seconds, 2)}
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / "collapse_summary.json").write_text(json.dumps(summary, indent=2,
                                                                   default=str))
    print(f"photos {len(rows)}, found {bool(found)}, false events {summary['false_events']}, "
          f"{seconds:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
