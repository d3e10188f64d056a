"""Benchmark: ingesting 1 000 photos from a folder, then re-ingesting (nothing new).

A site with one camera and a folder source of 1 000 small JPEGs (96 × 64 px, EXIF times, one
every 30 min). The first ingestion copies, checks (JPEG integrity, size, EXIF time, SHA-256) and
catalogues them; the second finds nothing new: it lists the folder and compares name and size
with the catalogue, without reading a photo. The peer in the same run is the floor of any
re-ingestion: listing the folder with ``os.scandir`` and a ``stat`` per file.

Usage: ``python benchmarks/bench_ingest.py [--photos 1000]``
Prints a table and writes ``benchmarks/results/bench_ingest.json``.
"""

from __future__ import annotations

import argparse
import datetime as dt
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))  # the repo root is the package "diphorm"

from diphorm.core.acquisition import ingest_site  # noqa: E402
from diphorm.core.site import load_site  # noqa: E402
from diphorm.core.store import open_site_store  # noqa: E402


def write_site(root: Path, n: int) -> None:
    import cv2
    import piexif

    (root / "cameras").mkdir(parents=True)
    (root / "cameras" / "cam1.json").write_text(json.dumps({"width": 96, "height": 64}))
    (root / "site.toml").write_text(
        'crs = "EPSG:32633"\ntimezone = "Europe/Rome"\n[[cameras]]\nid = "cam1"\n'
        'file = "cameras/cam1.json"\n[[sources]]\ncamera = "cam1"\ntype = "folder"\n'
        'path = "incoming"\n')
    inc = root / "incoming"
    inc.mkdir()
    rng = np.random.default_rng(0)
    t0 = dt.datetime(2023, 1, 1, 0, 0)
    for i in range(n):
        t = t0 + dt.timedelta(minutes=30 * i)
        ok, buf = cv2.imencode(".jpg", rng.integers(0, 255, (64, 96, 3), dtype=np.uint8))
        exif = {"Exif": {piexif.ExifIFD.DateTimeOriginal: t.strftime("%Y:%m:%d %H:%M:%S")
                         .encode()}}
        out = io.BytesIO()
        piexif.insert(piexif.dump(exif), buf.tobytes(), out)
        (inc / f"CAM1_{t:%Y%m%d_%H%M%S}.jpg").write_bytes(out.getvalue())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--photos", type=int, default=1000)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "site"
        write_site(root, args.photos)
        site = load_site(root)
        now = dt.datetime(2030, 1, 1, tzinfo=dt.timezone.utc)
        with open_site_store(site) as store:
            t = time.perf_counter()
            first = ingest_site(site, store, now=now)
            t_first = time.perf_counter() - t
            t = time.perf_counter()
            again = ingest_site(site, store, now=now)
            t_again = time.perf_counter() - t
        t = time.perf_counter()
        with os.scandir(root / "incoming") as it:
            listed = [(e.name, e.stat().st_size) for e in it]
        t_scan = time.perf_counter() - t
    rows = [("first ingestion", t_first, len(first.new)),
            ("re-ingestion (nothing new)", t_again, len(again.new)),
            ("peer: scandir + stat of the folder", t_scan, len(listed))]
    print(f"{args.photos} photos; re-ingestion skipped {again.skipped}")
    print(f"{'step':38s} {'s':>8s} {'photos':>7s}")
    for name, s, k in rows:
        print(f"{name:38s} {s:8.3f} {k:7d}")
    out = HERE / "results" / "bench_ingest.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(dict(photos=args.photos, skipped=again.skipped,
                                   seconds={n: round(s, 4) for n, s, _ in rows}), indent=1))


if __name__ == "__main__":
    main()
