"""Generation time of a synthetic site (``diphorm sample``): wall, CPU, peak memory, load.

Each run generates the site in its own subprocess (peak memory = the largest ``VmHWM`` of the
generating process and its photo workers, read from /proc while it runs) into a temporary
folder. The peer in the same run is the same settings with one worker: the ratio shows what
the second core buys.

Usage::

    python benchmarks/bench_sample_site.py [--settings sample_project/sample.toml]
                                           [--workers 2,1] [--out results/bench_sample_site.json]

The bundled sample site is the default (1600 × 1066 px, 90 photos); ``--size small`` and
``--days`` make a quicker run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
from pathlib import Path
from diphorm.core.synthetic import generate_site, load_generator_settings, site_params
a = json.loads(sys.argv[1])
if a["settings"]:
    p = load_generator_settings(a["settings"])
else:
    p = site_params(a["size"], days=a["days"], seed=a["seed"])
s = generate_site(Path(a["out"]), p, workers=a["workers"])
print(json.dumps({"images": s["images"], "image_size": s["image_size"], **s["timings"]}))
"""


def _tree_hwm_kb(pid: int) -> int:
    """Largest VmHWM (kB) among ``pid`` and its children."""
    best = 0
    pids = [pid]
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as fh:
            pids += [int(x) for x in fh.read().split()]
    except OSError:
        pass
    for p in pids:
        try:
            with open(f"/proc/{p}/status") as fh:
                for line in fh:
                    if line.startswith("VmHWM:"):
                        best = max(best, int(line.split()[1]))
        except OSError:
            pass
    return best


def run_once(settings, size, days, seed, workers) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_sample_") as tmp:
        arg = json.dumps({"settings": str(settings) if settings else None, "size": size,
                          "days": days, "seed": seed, "workers": workers,
                          "out": str(Path(tmp) / "site")})
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-c", CHILD, arg], stdout=subprocess.PIPE,
                                text=True)
        hwm = 0
        while proc.poll() is None:
            hwm = max(hwm, _tree_hwm_kb(proc.pid))
            time.sleep(0.5)
        out = proc.stdout.read()
        if proc.returncode != 0:
            raise SystemExit(f"generation failed (exit {proc.returncode})")
        res = json.loads(out.strip().splitlines()[-1])
        res.update(wall_s=round(time.perf_counter() - t0, 1), peak_mb=round(hwm / 1024),
                   workers=workers, load_before=round(load0, 1),
                   load_after=round(os.getloadavg()[0], 1))
        return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--settings", type=Path, default=ROOT / "sample_project" / "sample.toml")
    ap.add_argument("--size", default=None, help="a preset instead of --settings")
    ap.add_argument("--days", type=int, default=None)
    ap.add_argument("--seed", type=int, default=2024)
    ap.add_argument("--workers", default="2,1", help="comma-separated worker counts")
    ap.add_argument("--out", type=Path,
                    default=ROOT / "benchmarks" / "results" / "bench_sample_site.json")
    args = ap.parse_args(argv)
    settings = None if args.size else args.settings
    rows = []
    for w in (int(x) for x in args.workers.split(",")):
        print(f"generating with {w} worker(s)…", file=sys.stderr, flush=True)
        rows.append(run_once(settings, args.size or "medium", args.days, args.seed, w))
    print(f"\nSynthetic site generation ({settings or args.size}): "
          f"{rows[0]['images']} photos {rows[0]['image_size'][0]}×{rows[0]['image_size'][1]}")
    print("| workers | wall s | CPU s | CPU s / photo | geometry s | peak MB | load 1 min "
          "(before → after) | wall vs first |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['workers']} | {r['wall_s']} | {r['cpu_s']} | "
              f"{r['cpu_s'] / r['images']:.2f} | {r['geometry_s']} | {r['peak_mb']} | "
              f"{r['load_before']} → {r['load_after']} | {r['wall_s'] / rows[0]['wall_s']:.2f} |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=2))
    print(f"\nJSON: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
