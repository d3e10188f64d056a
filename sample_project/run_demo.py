"""The main job on the bundled sample site: the daily monitoring run and its check against truth.

Runs the ``diphorm`` command line as a user would, printing each command:

1. generate the sample site (``diphorm sample``, from ``sample_project/sample.toml``) unless
   it is already there;
2. ``diphorm run`` — ingest the photos of the record, rate them, select the best of each day,
   correlate the pairs, remove the camera motion, project on the depth map of each surface
   epoch, and solve the cumulative 3D series of every node into the site's store;
3. ``diphorm evaluate`` — DIPHORM against the synthetic site's truth: every RTS target, every
   ROI per phase, the stable control zone;
4. the run time of each step.

Usage: python sample_project/run_demo.py [--site DIR] [--regenerate] [--pairing P]
(``scripts/demo`` installs the core environment and runs this.)
"""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DIPHORM = [sys.executable, "-m", "diphorm.core.cli"]


def run(*args: str, show_progress: bool = True) -> tuple[dict, float]:
    """Run one ``diphorm`` command with --json (progress on stderr); return (summary, seconds)."""
    shown = " ".join(shlex.quote(str(a)) for a in args)
    print(f"\n$ diphorm {shown}", flush=True)
    t0 = time.perf_counter()
    out = subprocess.run([*DIPHORM, *map(str, args), "--json"], stdout=subprocess.PIPE,
                         stderr=None if show_progress else subprocess.PIPE, text=True)
    seconds = time.perf_counter() - t0
    if out.returncode != 0:
        if out.stderr:
            sys.stderr.write(out.stderr)
        raise SystemExit(f"demo: 'diphorm {args[0]}' failed (exit {out.returncode})")
    print(f"  done in {seconds:.1f} s", flush=True)
    return json.loads(out.stdout.strip().splitlines()[-1]), seconds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, default=HERE / "site", help="site folder")
    ap.add_argument("--settings", type=Path, default=HERE / "sample.toml")
    ap.add_argument("--regenerate", action="store_true", help="generate the site again")
    ap.add_argument("--pairing", default=None, help="override the site's run.pairing")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    site_dir = args.site
    times = {}
    if args.regenerate or not (site_dir / "site.toml").is_file():
        _, times["sample"] = run("sample", site_dir, "--settings", args.settings, "--preview")
    else:
        print(f"demo: using the existing site {site_dir} (--regenerate to make it again)")
    extra = ["--pairing", args.pairing] if args.pairing else []
    summary, times["run"] = run("run", site_dir, *extra)
    print(f"  {summary['days']} days, {summary['pairs']} pairs computed, "
          f"{len(summary['gaps'])} gap(s)")
    for g in summary["gaps"][:20]:
        print(f"    gap {g['camera']} {g['day']}: {g['reason']}")
    if len(summary["gaps"]) > 20:
        print(f"    … and {len(summary['gaps']) - 20} more (the store's run_events)")
    for w in summary["warnings"] + summary.get("failed", []):
        print(f"    {w}")
    evaluation, times["evaluate"] = run("evaluate", site_dir, show_progress=False)
    from diphorm.core.cli.run import format_evaluation

    print()
    print(format_evaluation(evaluation))
    total = time.perf_counter() - t_start
    print("\nrun time: " + ", ".join(f"{k} {v:.0f} s" for k, v in times.items())
          + f"; total {total:.0f} s")
    print(f"store: {site_dir / 'diphorm.gpkg'} (open in QGIS: layer 'nodes', the temporal "
          "layer 'node_series', table 'series')")
    (site_dir / "products").mkdir(exist_ok=True)
    (site_dir / "products" / "demo_summary.json").write_text(json.dumps(
        {"run": summary, "evaluate": evaluation, "seconds": times}, indent=2, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
