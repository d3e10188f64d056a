"""Benchmark: the run's units on a dask cluster against the local pool (issue 14).

1. Reprocessing: a tiny-preset synthetic site of 100 days (``diphorm sample SITE --size tiny
   --days 100 --seed 11``: 480 × 320 px, 2 photos a day), reprocessed from an empty store (the
   depth maps cached, products off: both are the same for every executor) by whole
   ``diphorm run`` processes: the local executor with 1 worker (one thread in the process) and
   2 (a spawned process pool), and the dask executor (a ``LocalCluster`` started by the run)
   with 1 and 2 worker processes. Wall and CPU time (of the process and all its children: the
   pool's and the cluster's workers), the time of the pairs phase (from the run's log), the
   compute time inside the units (``pairs.seconds``), speed-ups against local 1.
2. Overhead per unit: 200 trivial units (a real ``PairTask`` in, a ``PairOutcome`` of N nodes
   out: the tiny site's 345 and an 18 MP photo's 11 094) through a plain loop, the local
   2-process pool and a 2-worker ``LocalCluster``, after a warm-up: milliseconds per unit
   above the loop. And the client's cost of writing one outcome into the GeoPackage store.

Usage: python benchmarks/bench_cluster.py [--site DIR] [--days 100] [--units 200]
Prints tables; writes benchmarks/results/bench_cluster.json.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import pickle
import shutil
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DIPHORM = [sys.executable, "-m", "diphorm.core.cli"]
CONFIGS = [("local", 1), ("local", 2), ("dask", 1), ("dask", 2)]


def _copy(src: Path, dst: Path, cache: Path | None) -> Path:
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("diphorm.gpkg*", "logs", "images",
                                                            "products", "cache"))
    if cache is not None and cache.is_dir():
        shutil.copytree(cache, dst / "cache")
    return dst


def _timed(cmd) -> tuple[float, float, dict]:
    """Wall s, CPU s (the process and its children), the run's JSON summary."""
    t0, c0 = time.perf_counter(), os.times()
    out = subprocess.run(cmd, capture_output=True, text=True)
    wall, c1 = time.perf_counter() - t0, os.times()
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"bench_cluster: {' '.join(cmd[2:])} failed")
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    return wall, cpu, json.loads(out.stdout.strip().splitlines()[-1])


def _pairs_phase_s(site: Path) -> float:
    """Seconds from the first camera's "pairs" line of the run's log to its series."""
    stamps = {}
    for line in (site / "logs" / "run.log").read_text().splitlines():
        when = dt.datetime.strptime(line[:23], "%Y-%m-%d %H:%M:%S,%f")
        if line.endswith(": pairs") and "pairs" not in stamps:
            stamps["pairs"] = when
        elif "collapse detection" in line and "end" not in stamps:
            stamps["end"] = when
    return (stamps["end"] - stamps["pairs"]).total_seconds()


def _unit_seconds(site: Path) -> float:
    con = sqlite3.connect(site / "diphorm.gpkg")
    (s,) = con.execute("SELECT sum(seconds) FROM pairs").fetchone()
    con.close()
    return float(s or 0.0)


def reprocess(src: Path, work: Path) -> list:
    cache = work / "cache_warm"
    if not cache.is_dir():
        print("warm-up run (depth maps into the cache) …", flush=True)
        warm = _copy(src, work / "warm", None)
        _timed([*DIPHORM, "run", str(warm), "--json", "--quiet", "--no-products"])
        shutil.copytree(warm / "cache", cache)
    rows = []
    for kind, n in CONFIGS:
        site = _copy(src, work / f"{kind}{n}", cache)
        load0 = os.getloadavg()[0]
        wall, cpu, s = _timed([*DIPHORM, "run", str(site), "--json", "--quiet",
                               "--no-products", "--executor", kind, "--workers", str(n)])
        rows.append({"executor": kind, "workers": n, "days": s["days"], "pairs": s["pairs"],
                     "failed": len(s["failed"]), "wall_s": round(wall, 2),
                     "cpu_s": round(cpu, 2), "pairs_phase_s": _pairs_phase_s(site),
                     "unit_compute_s": round(_unit_seconds(site), 2),
                     "load_before": round(load0, 1), "load_after": round(os.getloadavg()[0], 1)})
        r = rows[-1]
        print(f"  {kind:>5} × {n}: {r['pairs']} pairs, {wall:6.1f} s wall, {cpu:6.1f} CPU-s, "
              f"pairs phase {r['pairs_phase_s']:.1f} s (load {r['load_before']}→"
              f"{r['load_after']})", flush=True)
    return rows


def _fake_outcome(task, n_nodes: int):
    """A unit that does nothing but return an outcome of ``n_nodes`` nodes (the transport)."""
    import numpy as np

    from diphorm.core.pipeline import PairOutcome

    z = np.zeros(n_nodes)
    return PairOutcome(task=task, status="done", u=z, v=z, ncc=z + 0.9, sigma=z,
                       node_status=np.full(n_nodes, "ok"), d_mm=np.zeros((n_nodes, 3)),
                       sigma_mm=z, motion={"model": "rotation", "params": {}}, seconds=0.0)


def _nodes_345(task):
    return _fake_outcome(task, 345)


def _nodes_11094(task):
    return _fake_outcome(task, 11094)


def overhead(site: Path, n_units: int) -> dict:
    from diphorm.core.pipeline import PairTask, UnitExecutor, run_pair  # noqa: F401

    con = sqlite3.connect(site / "diphorm.gpkg")
    ref, later = con.execute("SELECT ref_image, later_image FROM pairs LIMIT 1").fetchone()
    con.close()
    task = PairTask(camera_id="cam1", ref_image=ref, later_image=later,
                    ref_path=str(site / "images" / "cam1" / ref),
                    later_path=str(site / "images" / "cam1" / later),
                    camera_file=str(site / "cameras" / "cam1.json"),
                    depth_dir=str(site / "cache" / "depthmaps" / "x"), epoch="e0",
                    aoi_mask=str(site / "masks" / "aoi.png"), stable_mask=None,
                    mask_space="original", dic={"patch": 40, "spacing": 40, "search": 16,
                                                "workers": 1},
                    stabilise={"model": "rotation"}, cache_dir=str(site / "cache"))
    out = {"task_bytes": len(pickle.dumps(task)),
           "outcome_bytes_345": len(pickle.dumps(_nodes_345(task))),
           "outcome_bytes_11094": len(pickle.dumps(_nodes_11094(task)))}
    tasks = [task] * n_units
    for fn, nodes in ((_nodes_345, 345), (_nodes_11094, 11094)):
        t0 = time.perf_counter()
        for t in tasks:
            fn(t)
        direct = (time.perf_counter() - t0) / n_units
        out[f"direct_ms_{nodes}"] = round(direct * 1e3, 3)
        for kind in ("local", "dask"):
            with UnitExecutor(kind, 2) as ex:
                t0 = time.perf_counter()
                list(ex.run(fn, tasks[:4]))                 # start-up and warm-up
                start = time.perf_counter() - t0
                t0 = time.perf_counter()
                got = list(ex.run(fn, tasks))
                per = (time.perf_counter() - t0) / n_units
            assert all(r.outcome is not None for r in got)
            out[f"{kind}_startup_s"] = round(start, 2)
            out[f"{kind}_ms_{nodes}"] = round(per * 1e3, 3)
    # the client's side: one outcome of an 18 MP photo written into the GeoPackage
    from diphorm.core.site import load_site
    from diphorm.core.store import _monitoring as ms
    from diphorm.core.store import open_site_store

    outcome = _nodes_11094(task)
    with open_site_store(load_site(site, check_files=False)) as store:
        t0 = time.perf_counter()
        for i in range(5):
            ms.write_pair(store, outcome, "2023-01-01T00:00:00Z", "2023-01-02T00:00:00Z",
                          f"bench-{i}", "2023-01-02T00:00:00Z")
        out["write_pair_ms_11094"] = round((time.perf_counter() - t0) / 5 * 1e3, 1)
    return out


def _print_overhead(ov: dict, n_units: int) -> dict:
    print(f"\noverhead per unit ({n_units} trivial units, 2 workers; load average "
          f"{os.getloadavg()[0]:.1f}):", flush=True)
    print(f"  pickled PairTask {ov['task_bytes']} B; PairOutcome {ov['outcome_bytes_345']} B "
          f"(345 nodes), {ov['outcome_bytes_11094']} B (11 094 nodes)")
    for nodes in (345, 11094):
        print(f"  {nodes:>5} nodes: loop {ov[f'direct_ms_{nodes}']:.3f} ms, local pool "
              f"{ov[f'local_ms_{nodes}']:.2f} ms, dask {ov[f'dask_ms_{nodes}']:.2f} ms per unit")
    print(f"  start-up: local pool {ov['local_startup_s']} s, LocalCluster "
          f"{ov['dask_startup_s']} s; the client writes an 11 094-node pair in "
          f"{ov['write_pair_ms_11094']} ms")
    ov["load_avg_1min"] = round(os.getloadavg()[0], 1)
    return ov


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", type=Path, default=Path("/tmp/diphorm_bench_cluster/site"))
    ap.add_argument("--days", type=int, default=100)
    ap.add_argument("--units", type=int, default=200)
    ap.add_argument("--overhead-only", action="store_true",
                    help="only part 2, on the sites of an earlier run (results merged)")
    args = ap.parse_args(argv)
    src = args.site
    if not (src / "site.toml").is_file():
        print(f"generating a tiny site of {args.days} days into {src} …", flush=True)
        subprocess.run([*DIPHORM, "sample", str(src), "--size", "tiny", "--days",
                        str(args.days), "--seed", "11", "--json", "--quiet"], check=True,
                       stdout=subprocess.DEVNULL)
    work = src.parent / "runs"
    work.mkdir(exist_ok=True)
    results = HERE / "results" / "bench_cluster.json"
    if args.overhead_only:
        result = json.loads(results.read_text())
        result["overhead"] = _print_overhead(overhead(work / "local1", args.units), args.units)
        results.write_text(json.dumps(result, indent=2))
        return 0
    print(f"reprocessing {src} from an empty store, load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores:", flush=True)
    rows = reprocess(src, work)
    base = next(r for r in rows if (r["executor"], r["workers"]) == ("local", 1))
    for r in rows:
        r["speedup_wall"] = round(base["wall_s"] / r["wall_s"], 2)
        r["speedup_pairs_phase"] = round(base["pairs_phase_s"] / r["pairs_phase_s"], 2)
        r["cpu_per_pair_s"] = round(r["cpu_s"] / max(r["pairs"], 1), 3)
    print("\nexecutor  workers  pairs  wall s  CPU s  pairs phase s  unit compute s  "
          "speed-up wall  pairs phase  load")
    for r in rows:
        print(f"{r['executor']:>8}  {r['workers']:>7}  {r['pairs']:>5}  {r['wall_s']:>6.1f}  "
              f"{r['cpu_s']:>5.1f}  {r['pairs_phase_s']:>13.1f}  {r['unit_compute_s']:>14.1f}  "
              f"{r['speedup_wall']:>12.2f}×  {r['speedup_pairs_phase']:>10.2f}×  "
              f"{r['load_before']}→{r['load_after']}")
    ov = _print_overhead(overhead(work / "local1", args.units), args.units)
    result = {"site": f"diphorm sample --size tiny --days {args.days} --seed 11",
              "runs": rows, "overhead": ov, "load_avg_1min_end": os.getloadavg()[0],
              "cores": os.cpu_count()}
    results.parent.mkdir(exist_ok=True)
    results.write_text(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
