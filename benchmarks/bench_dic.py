"""Speed, memory and accuracy of the correlation on an 18 MP pair (not a test; prints a table).

A 5184 × 3456 px natural-texture (1/f) image and a copy deformed by a known smooth field
(u = 2 + 1.5 sin(2πx/W) cos(πy/H), v = −1 + 0.8 cos(2πy/H) px, sampled with a quintic
B-spline) are correlated on a 40 px grid (40 px patches, ±16 px search) by

* ``diphorm``        — this engine (defaults: half-resolution search of every 2nd node along x
                       and y, IC-GN, quintic B-spline), plus variants (every node searched:
                       ``noseed``; cubic B-spline, exhaustive full-resolution search, parabola);
* ``matchtemplate``  — (a) a plain per-node loop: ``cv2.matchTemplate(TM_CCOEFF_NORMED)`` on the
                       ±16 px window + 3-point parabola;
* ``openpiv``        — (b) ``openpiv.pyprocess.extended_search_area_piv`` (40 px windows, 72 px
                       search areas, no overlap, its default Gaussian peak fit), if importable;
* ``skimage``        — (c) ``skimage.registration.phase_cross_correlation`` per node (40 px
                       patches at the node in both images, ``upsample_factor=100``), on every
                       ``--skimage-every``-th node, time extrapolated to all nodes.

Each method runs in its own subprocess, so its peak resident memory (``VmHWM``, which
includes the interpreter and the two float32 images it loads, ≈ 170 MB) is its own. Time is
the best of ``--repeat`` runs. Accuracy: RMSE of (u, v) against the truth at the node
centres, over the nodes the method returns as valid (finite; status ok for diphorm).

    .venv-core/bin/python benchmarks/bench_dic.py [--repeat 3] [--methods diphorm,matchtemplate]

Writes benchmarks/results/bench_dic.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))  # plain_dic (the per-node peer)

H, W = 3456, 5184
PATCH, SPACING, SEARCH = 40, 40, 16
METHODS = ("diphorm", "diphorm_noseed", "diphorm_cubic", "diphorm_exhaustive", "diphorm_parabola",
           "matchtemplate", "openpiv", "skimage")


def u_true(x, y):
    return 2.0 + 1.5 * np.sin(2 * np.pi * x / W) * np.cos(np.pi * y / H)


def v_true(x, y):
    return -1.0 + 0.8 * np.cos(2 * np.pi * y / H)


def make_pair(folder: Path) -> None:
    from diphorm.core.dic._synthetic import fractal_texture, warp_smooth

    ref = fractal_texture((H, W), beta=1.0, seed=2024).astype(np.float32)
    dfm = warp_smooth(ref, u_true, v_true).astype(np.float32)
    np.save(folder / "ref.npy", ref)
    np.save(folder / "def.npy", dfm)


def node_grid():
    from diphorm.core.dic import DicParams, grid_layout

    tops, lefts = grid_layout(H, W, DicParams(patch=PATCH, spacing=SPACING))
    top = np.repeat(tops, lefts.size)
    left = np.tile(lefts, tops.size)
    return top, left


def rss_mb() -> float:
    """Peak resident memory of this process, MB (VmHWM: unlike ru_maxrss, reset by exec)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux: kB


_CPU = {"best": np.inf}


def timed(fn, repeat):
    """Best wall time of ``repeat`` runs; the best CPU time (all threads) goes to _CPU."""
    best, out = np.inf, None
    _CPU["best"] = np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        _CPU["best"] = min(_CPU["best"], time.process_time() - c0)
    return best, out


def run_diphorm(ref, dfm, repeat, **kw):
    from diphorm.core.dic import DicParams, match_grid

    params = DicParams(patch=PATCH, spacing=SPACING, search=SEARCH, **kw)
    match_grid(ref[:600, :600], dfm[:600, :600], params)  # warm-up: imports, caches
    secs, r = timed(lambda: match_grid(ref, dfm, params), repeat)
    ok = r.ok
    return secs, r.x[ok], r.y[ok], r.u[ok], r.v[ok], len(r), {"workers": params.n_workers}


def run_matchtemplate(ref, dfm, repeat):
    import cv2
    from plain_dic import match_node

    top, left = node_grid()

    def loop():
        out = np.empty((top.size, 2))
        for k, (r0, c0) in enumerate(zip(top.tolist(), left.tolist())):
            out[k] = match_node(ref, dfm, r0, c0, PATCH, SEARCH)[:2]
        return out

    secs, d = timed(loop, repeat)
    half = (PATCH - 1) / 2
    return secs, left + half, top + half, d[:, 0], d[:, 1], top.size, {
        "cv2_threads": cv2.getNumThreads()}


def run_openpiv(ref, dfm, repeat):
    from openpiv import pyprocess

    area = PATCH + 2 * SEARCH

    def piv():
        # OpenPIV's overlap is that of the search areas: spacing = area − overlap.
        return pyprocess.extended_search_area_piv(
            ref, dfm, window_size=PATCH, overlap=area - SPACING, search_area_size=area,
            sig2noise_method=None)

    secs, out = timed(piv, repeat)
    u, v = out[0], out[1]
    x, y = pyprocess.get_coordinates(ref.shape, area, area - SPACING)
    # OpenPIV returns v positive upwards (image rows reversed) and the node centre as a
    # pixel-edge coordinate; use the sign and offset that fit the truth best (reported).
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    u, v = np.asarray(u, float).ravel(), np.asarray(v, float).ravel()
    best = None
    for sv in (1.0, -1.0):
        for off in (0.0, -0.5):
            e = np.nanmean((u - u_true(x + off, y + off)) ** 2
                           + (sv * v - v_true(x + off, y + off)) ** 2)
            if best is None or e < best[0]:
                best = (e, sv, off)
    _, sv, off = best
    return secs, x + off, y + off, u, sv * v, x.size, {"v_sign": sv, "centre_offset": off}


def run_skimage(ref, dfm, repeat, every):
    from skimage.registration import phase_cross_correlation

    top, left = node_grid()
    sub = np.arange(0, top.size, every)

    def loop():
        out = np.empty((sub.size, 2))
        for k, i in enumerate(sub.tolist()):
            r0, c0 = top[i], left[i]
            a = ref[r0:r0 + PATCH, c0:c0 + PATCH]
            b = dfm[r0:r0 + PATCH, c0:c0 + PATCH]
            shift = phase_cross_correlation(a, b, upsample_factor=100)[0]
            out[k] = (-shift[1], -shift[0])  # shift registers b onto a: displacement = −shift
        return out

    secs, d = timed(loop, repeat)
    _CPU["best"] *= top.size / sub.size
    half = (PATCH - 1) / 2
    return (secs * top.size / sub.size, left[sub] + half, top[sub] + half, d[:, 0], d[:, 1],
            top.size, {"measured_nodes": int(sub.size), "extrapolated": True})


def child(method: str, folder: Path, repeat: int, every: int) -> dict:
    ref = np.load(folder / "ref.npy")
    dfm = np.load(folder / "def.npy")
    base = rss_mb()
    if method == "diphorm":
        res = run_diphorm(ref, dfm, repeat)
    elif method == "diphorm_noseed":
        res = run_diphorm(ref, dfm, repeat, seed_step=1)
    elif method == "diphorm_cubic":
        res = run_diphorm(ref, dfm, repeat, interp_order=3)
    elif method == "diphorm_exhaustive":
        res = run_diphorm(ref, dfm, repeat, coarse_levels=0)
    elif method == "diphorm_parabola":
        res = run_diphorm(ref, dfm, repeat, refine="parabola")
    elif method == "matchtemplate":
        res = run_matchtemplate(ref, dfm, repeat)
    elif method == "openpiv":
        res = run_openpiv(ref, dfm, 1)
    elif method == "skimage":
        res = run_skimage(ref, dfm, 1, every)
    else:
        raise SystemExit(f"unknown method {method}")
    secs, x, y, u, v, n, extra = res
    cpu = _CPU["best"]
    fin = np.isfinite(u) & np.isfinite(v)
    eu = u[fin] - u_true(x[fin], y[fin])
    ev = v[fin] - v_true(x[fin], y[fin])
    return {
        "method": method, "seconds": secs, "cpu_seconds": cpu, "nodes": int(n),
        "valid": int(fin.sum()),
        "nodes_per_s": n / secs, "rss_images_mb": base, "peak_rss_mb": rss_mb(),
        "rmse_u_px": float(np.sqrt(np.mean(eu ** 2))),
        "rmse_v_px": float(np.sqrt(np.mean(ev ** 2))),
        "mean_err_u_px": float(eu.mean()), "mean_err_v_px": float(ev.mean()),
        "p99_abs_err_px": float(np.percentile(np.hypot(eu, ev), 99)), **extra,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skimage-every", type=int, default=10)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--data", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "bench_dic.json")
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child, args.data, args.repeat, args.skimage_every)))
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        t0 = time.perf_counter()
        make_pair(folder)
        print(f"synthetic {W}×{H} pair made in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
        for method in args.methods.split(","):
            cmd = [sys.executable, __file__, "--child", method, "--data", str(folder),
                   "--repeat", str(args.repeat), "--skimage-every", str(args.skimage_every)]
            proc = subprocess.run(cmd, check=False, capture_output=True, text=True)
            if proc.returncode != 0:
                last = (proc.stderr.strip().splitlines() or ["?"])[-1]
                print(f"{method}: skipped ({last})", file=sys.stderr)
                rows.append({"method": method, "skipped": last})
                continue
            rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
            print(f"{method}: {rows[-1]['seconds']:.2f} s", file=sys.stderr)
    ref_secs = next((r["seconds"] for r in rows if r["method"] == "matchtemplate"), None)
    print(f"\n18 MP pair ({W}×{H}), patch {PATCH}, spacing {SPACING}, search ±{SEARCH} px, "
          f"{os.cpu_count()} cores")
    print(f"{'method':<20} {'s':>7} {'cpu s':>7} {'nodes/s':>9} {'vs (a)':>7} {'peak MB':>8} "
          f"{'RMSE u':>8} {'RMSE v':>8} {'valid':>7}")
    for r in rows:
        if "skipped" in r:
            print(f"{r['method']:<20} skipped: {r['skipped']}")
            continue
        ratio = ref_secs / r["seconds"] if ref_secs else float("nan")
        r["speedup_vs_matchtemplate"] = ratio
        note = " (extrapolated)" if r.get("extrapolated") else ""
        print(f"{r['method']:<20} {r['seconds']:7.2f} {r['cpu_seconds']:7.2f} "
              f"{r['nodes_per_s']:9.0f} {ratio:6.2f}× "
              f"{r['peak_rss_mb']:8.0f} {r['rmse_u_px']:8.4f} {r['rmse_v_px']:8.4f} "
              f"{r['valid']:7d}{note}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"image": [W, H], "patch": PATCH, "spacing": SPACING, "search": SEARCH,
            "cores": os.cpu_count(), "python": platform.python_version(),
            "numpy": np.__version__}
    args.out.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    print(f"\nwritten {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
