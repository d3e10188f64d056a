"""Benchmark: rating one 18 MP (5184 × 3456) JPEG, against decoding it at full resolution.

The quality measures (``core/quality/_measures.py``) are computed on a working copy 800 px
wide: libjpeg decodes the photo at 1/4 scale directly (DCT scaling, 1296 px) and it is resized
to 800 px. No measure needs the full resolution (softness finer than ~6 px at 5184 px is not
seen). The peer in the same run is a plain full-resolution ``cv2.imdecode`` of the same file —
what any measure at full resolution would pay before computing anything — and the same
measures on a full-resolution decode resized to 800 px.

The photo is a synthetic-site photo (``--photo``, e.g. one of ``diphorm sample``) or, by
default, a 1/f texture, upsampled to 5184 × 3456 with sensor noise and written as JPEG q92.
The camera's reference photo is measured once (as ``rate_site`` does per camera) and not timed.

Usage: ``python benchmarks/bench_quality.py [--photo P.jpg] [--repeat 5]``
Prints a table and writes ``benchmarks/results/bench_quality.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent.parent))  # the repo root is the package "diphorm"

from diphorm.core.quality import (  # noqa: E402
    Rules,
    load_work_image,
    photo_measures,
    rate_measures,
    reference_measures,
)

W, H = 5184, 3456


def texture(rng) -> np.ndarray:
    """A 1/f colour texture, 8-bit BGR, W × H."""
    import cv2

    small = np.zeros((H // 8, W // 8, 3), np.float32)
    for k, amp in ((1, 1.0), (2, 0.5), (4, 0.25), (8, 0.125)):
        n = rng.random((H // 8 // k + 1, W // 8 // k + 1, 3)).astype(np.float32)
        small += amp * cv2.resize(n, (W // 8, H // 8), interpolation=cv2.INTER_CUBIC)
    img = cv2.resize(small, (W, H), interpolation=cv2.INTER_CUBIC)
    img = (img - img.min()) / (img.max() - img.min())
    return (img * 200 + 28).astype(np.uint8)


def make_jpeg(src, path: Path, seed: int) -> None:
    import cv2

    rng = np.random.default_rng(seed)
    base = texture(np.random.default_rng(0)) if src is None else cv2.resize(
        cv2.imread(str(src)), (W, H), interpolation=cv2.INTER_CUBIC)
    noisy = np.clip(base + rng.normal(0, 3, base.shape), 0, 255).astype(np.uint8)
    cv2.imwrite(str(path), noisy, [cv2.IMWRITE_JPEG_QUALITY, 92])


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--photo", default=None, help="photo to upsample (default: a texture)")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    import cv2

    with tempfile.TemporaryDirectory() as tmp:
        ref_p, photo_p = Path(tmp) / "ref.jpg", Path(tmp) / "photo.jpg"
        make_jpeg(args.photo, ref_p, 1)
        make_jpeg(args.photo, photo_p, 2)
        ref = load_work_image(ref_p)
        ref_own = photo_measures(ref)
        rules = Rules()

        def rate():
            im = load_work_image(photo_p)
            own = photo_measures(im)
            return rate_measures(dict(own, **reference_measures(im, ref, own, ref_own)), rules)

        def full_decode():
            return cv2.imdecode(np.fromfile(str(photo_p), np.uint8), cv2.IMREAD_COLOR)

        def rate_full_decode():
            full = full_decode()
            im = load_work_image(cv2.resize(full, (800, 533), interpolation=cv2.INTER_AREA))
            own = photo_measures(im)
            return rate_measures(dict(own, **reference_measures(im, ref, own, ref_own)), rules)

        rating = rate()
        rows = [("rate (reduced decode, 800 px)", best(rate, args.repeat)),
                ("peer: full-resolution decode only", best(full_decode, args.repeat)),
                ("rate after a full-resolution decode", best(rate_full_decode, args.repeat))]
        size_mb = photo_p.stat().st_size / 1e6
    base = rows[1][1]
    print(f"18 MP JPEG {W}×{H}, {size_mb:.1f} MB; rating {rating}; best of {args.repeat}")
    print(f"{'method':40s} {'s':>8s} {'× full decode':>14s}")
    for name, t in rows:
        print(f"{name:40s} {t:8.3f} {t / base:14.2f}")
    out = HERE / "results" / "bench_quality.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(dict(width=W, height=H, jpeg_mb=round(size_mb, 2),
                                   rating=list(rating), repeat=args.repeat,
                                   seconds={n: round(t, 4) for n, t in rows}), indent=1))


if __name__ == "__main__":
    main()
