"""Benchmark: the daily series step against the record's length, with and without a window.

A site whose pairs are all in the store (run it once, e.g. a ``diphorm sample`` site of 100
days) is copied once per window; for each record length T of ``--steps`` the run is brought to
T − 1 dates (``--to``, not timed), then the T-th date's run is timed: the CPU seconds of the
series step (``_write_series``: pairs loaded, solves, rows written) and of the whole run (no
pair is computed: their units are in the store), the rows written and the solves made. The
slope per added date is a least-squares line through the steps.

    python benchmarks/bench_series_window.py SITE [--windows 0,10,20] [--steps 10,30,50,70]

Prints a table and writes benchmarks/results/bench_series_window.json.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _with_window(src: Path, dst: Path, window: int) -> Path:
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("products", "logs"))
    toml = dst / "site.toml"
    text = toml.read_text()
    line = f"series_window = {window}\n"
    toml.write_text(text.replace("[run]\n", "[run]\n" + line, 1) if "[run]\n" in text
                    else text + "\n[run]\n" + line)
    return dst


def _days(site_dir: Path) -> list:
    from diphorm.core.site import load_site
    from diphorm.core.store import _monitoring as ms
    from diphorm.core.store import open_site_store

    site = load_site(site_dir)
    with open_site_store(site) as store:
        sel, _ = ms.stored_selection(store)
    return sorted({str(s["day"]) for s in sel if s.get("rank", 1) in (None, 0, 1)})


def _run_to(site_dir: Path, day: str) -> dict:
    """One in-process run up to ``day``: CPU s of the series step and of the run."""
    from diphorm.core.pipeline import _run, run_site
    from diphorm.core.pipeline._run import RunOptions
    from diphorm.core.site import load_site

    spent = {"series_cpu_s": 0.0, "series_wall_s": 0.0}
    real = _run._write_series

    def timed(*a, **kw):
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            return real(*a, **kw)
        finally:
            spent["series_cpu_s"] += time.process_time() - c0
            spent["series_wall_s"] += time.perf_counter() - w0

    _run._write_series = timed
    try:
        c0 = time.process_time()
        rep = run_site(load_site(site_dir), RunOptions(date_to=dt.date.fromisoformat(day),
                                                       products=False, workers=1))
        spent["run_cpu_s"] = time.process_time() - c0
    finally:
        _run._write_series = real
    cam = next(iter(rep.cameras.values()))
    return {**spent, "photos": cam["photos"], "rows_written": cam.get("series_rows_written"),
            "rows": cam.get("series_rows"), "solves": cam.get("series_solves", 1),
            "nodes_measured": cam.get("nodes_measured")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("site", type=Path, help="a site whose pairs are all in its store")
    ap.add_argument("--windows", default="0,10,20")
    ap.add_argument("--steps", default="10,30,50,70")
    ap.add_argument("--work", type=Path, default=None, help="folder of the copies")
    args = ap.parse_args(argv)
    days = _days(args.site)
    steps = [int(s) for s in args.steps.split(",") if 2 < int(s) <= len(days)]
    work = args.work or args.site.parent / f"{args.site.name}-bench-series"
    out = {"site": str(args.site), "dates": len(days), "runs": []}
    for w in [int(x) for x in args.windows.split(",")]:
        site = _with_window(args.site, work / f"w{w}", w)
        for n in steps:
            _run_to(site, days[n - 2])                      # the record of T − 1 dates
            r = _run_to(site, days[n - 1])                  # the T-th date arrives
            r.update(window=w, dates=n)
            out["runs"].append(r)
            print(f"window {w:>3}  dates {n:>4}  series CPU {r['series_cpu_s']:6.2f} s  "
                  f"run CPU {r['run_cpu_s']:6.2f} s  solves {r['solves']:>3}  rows written "
                  f"{r['rows_written']:>8} of {r['rows']:>8}", flush=True)
    print("\nslope of the series step per added date (least squares over the steps):")
    out["slopes"] = {}
    for w in sorted({r["window"] for r in out["runs"]}):
        rs = [r for r in out["runs"] if r["window"] == w]
        x = np.array([r["dates"] for r in rs], float)
        y = np.array([r["series_cpu_s"] for r in rs])
        slope, icpt = np.polyfit(x, y, 1) if len(rs) > 1 else (float("nan"), y[0])
        out["slopes"][w] = {"cpu_s_per_date": float(slope), "intercept_s": float(icpt)}
        print(f"  window {w:>3}: {slope * 1000:7.1f} ms/date (intercept {icpt:.2f} s)")
    res = HERE / "results"
    res.mkdir(exist_ok=True)
    (res / "bench_series_window.json").write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
