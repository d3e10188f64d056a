"""Eulerian-grid correlation of two images (paper §2.2, §3.3): search, refinement, statuses.

Work runs on a pool of ``DicParams.n_workers`` threads (numpy, BLAS and OpenCV
release the GIL): first the image-wide filters in horizontal strips, then the nodes in blocks of
``DicParams.block`` — the seeds (every ``seed_step``-th node along x and y), then the nodes
between them, started from the seeds and searched only when IC-GN does not confirm that start.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from math import ceil
from typing import Callable, Union

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from ..errors import CancelledError, InputError
from ..io.images import read_grey, read_image, to_grey
from ._icgn import icgn_affine, icgn_translation
from ._interp import gauss_kernel, mirror_pad, prefilter_kernel, sep_filter
from ._params import DicParams
from ._result import EDGE, LOW_NCC, MASKED, NO_TEXTURE, OK, OUTLIER, PERCENTILE, DicResult
from ._search import parabola_offset, zncc_search

__all__ = ["apply_filters", "grid_layout", "match_files", "match_grid", "median_test"]

Initial = Union[None, np.ndarray, Callable[[np.ndarray, np.ndarray], np.ndarray]]


def grid_layout(height: int, width: int, params: DicParams) -> tuple[np.ndarray, np.ndarray]:
    """Top rows and left columns of the patches of the grid, centred in the image.

    Returns ``(tops (rows,), lefts (cols,))`` (int64, px). A node's centre is
    ``(left + (patch − 1)/2, top + (patch − 1)/2)``.

    Raises
    ------
    InputError
        If the patch (plus the margins) does not fit in the image.
    """
    p, m, s = params.patch, params.margin, params.spacing
    out = []
    for size, axis in ((height, "height"), (width, "width")):
        avail = size - 2 * m
        if avail < p:
            raise InputError(
                f"patch of {p} px (plus a margin of {m} px on each side) is larger than the "
                f"image {axis} of {size} px; use a smaller --patch or --margin")
        n = (avail - p) // s + 1
        first = m + (avail - ((n - 1) * s + p)) // 2
        out.append(first + s * np.arange(n, dtype=np.int64))
    return out[0], out[1]


def _grey(image, name: str) -> tuple[np.ndarray, float, float]:
    """Grey float32 image (may share memory with ``image``: never modified), the threshold
    scale of its bit depth and its mean (float64)."""
    a = np.asarray(image)
    if a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.integer)
                                    or np.issubdtype(a.dtype, np.floating)):
        raise InputError(f"{name} image has dtype {a.dtype}; expected uint8, uint16 or float")
    scale = 257.0 if a.dtype == np.uint16 else 1.0
    g = to_grey(a)
    return g, scale, _mean(g, name)


def _mean(g: np.ndarray, name: str) -> float:
    # The float64 sum is finite exactly when every pixel is (no overflow from float32 values).
    mean = float(g.mean(dtype=np.float64)) if g.size else 0.0
    if not np.isfinite(mean):
        raise InputError(f"{name} image contains NaN or infinite values")
    return mean


def _gradient_images(ref: np.ndarray, dfm: np.ndarray, scale: float):
    """The images the ``"gradient"`` similarity correlates: the Laplacian of the log-intensity,
    band-passed (a difference of Gaussians, σ = 1 and 3 px).

    A shadow, a change of sun or wet rock multiplies the grey levels by a slowly varying
    factor S: log I = log S + log R, and the band-pass removes log S except along a sharp
    shadow edge, while it keeps the ground's texture R. Each result is rescaled to the
    standard deviation of its source, so ``texture_min`` keeps its meaning in grey levels.
    Returns the two float32 images and their means.
    """
    k1, k3 = gauss_kernel(1.0), gauss_kernel(3.0)
    out = []
    for img in (ref, dfm):
        # The offset (a tenth of the mean grey level) keeps the quantisation noise of the darkest
        # pixels from being blown up by the logarithm.
        offset = 0.1 * float(img.mean(dtype=np.float64)) + scale
        lg = np.log(np.maximum(img, 0.0) + np.float32(offset))
        band = sep_filter(lg, k1, k1)
        band -= sep_filter(lg, k3, k3)
        del lg
        std_b = float(band.std(dtype=np.float64))
        if std_b > 0:
            band *= np.float32(float(img.std(dtype=np.float64)) / std_b)
        out.append(band)
    return out[0], out[1], (float(out[0].mean(dtype=np.float64)),
                            float(out[1].mean(dtype=np.float64)))


def _initial_array(initial: Initial, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    n = x.size
    if initial is None:
        return np.zeros((n, 2))
    if callable(initial):
        out = initial(x, y)
        out = np.column_stack(out) if isinstance(out, tuple) else np.asarray(out, dtype=float)
    else:
        out = np.asarray(initial, dtype=float)
    if out.shape != (n, 2):
        raise InputError(f"initial displacement must have shape ({n}, 2) (u, v per node in grid "
                         f"row-major order), got {out.shape}")
    if not np.isfinite(out).all():
        raise InputError("initial displacement contains NaN or infinite values")
    return out


class _Images:
    """Pre-computed images shared (read-only) by the worker threads.

    The separable filters run in horizontal strips on the thread pool (OpenCV's
    ``sepFilter2D`` is single-threaded and releases the GIL); each strip reads ``halo`` extra
    rows so that its rows equal those of the whole-image filter exactly.
    """

    def __init__(self, ref: np.ndarray, dfm: np.ndarray, params: DicParams, pool=None,
                 means: tuple[float, float] | None = None):
        import cv2

        # Integer search on the images as given (read-only: the full-resolution search and
        # the texture test subtract each window's own mean); IC-GN on the smoothed images
        # (see DicParams.smooth_sigma). These and the half-resolution images are computed
        # from the images centred on their global means, so that float32 sums keep their
        # precision on 16-bit images with a large offset.
        if means is None:
            means = (ref.mean(dtype=np.float64), dfm.mean(dtype=np.float64))
        mr, md = np.float32(means[0]), np.float32(means[1])
        src_ref, src_dfm = ref, dfm
        self.ref, self.dfm = ref, dfm
        order = params.interp_order
        sig = float(params.smooth_sigma)
        self.order = order
        pad = self.pad = order + 1
        h, w = ref.shape
        # The reference gradient is the derivative of the cubic-spline interpolant of the
        # smoothed reference: after smoothing it equals the quintic one to < 1e-3 and it is
        # cheaper (the IC-GN fixed point needs the interpolant of g, not of f).
        # The smoothed deformed image at the pixels (= its interpolant there): the first IC-GN
        # iteration from an integer start reads it instead of interpolating. Its B-spline
        # coefficients are those of the interpolant. Both are mirror-extended by `pad` so the
        # interpolant is defined up to the image border.
        self.ref_s = np.empty_like(ref)
        self.gx = np.empty_like(ref)
        self.gy = np.empty_like(ref)
        self.coef = np.empty((h + 2 * pad, w + 2 * pad), np.float32)
        self.values = np.empty((h + 2 * pad, w + 2 * pad), np.float32)
        # Reference: cubic B-spline coefficients of the smoothed image (one separable filter),
        # then its interpolant and the two derivatives at the pixels (3-tap filters each).
        kg = gauss_kernel(sig)
        kc3 = np.convolve(kg, prefilter_kernel(3)).astype(np.float32)
        b3 = np.array([1.0, 4.0, 1.0], np.float32) / 6  # β3 at −1, 0, 1
        d3 = np.array([-0.5, 0.0, 0.5], np.float32)  # β3' as a correlation kernel
        kc = prefilter_kernel(order)
        hg, hc = kg.size // 2, kc.size // 2
        halo_ref = kc3.size // 2 + 1
        halo_dfm = hg + hc

        def strip(a, b):
            lo, hi = max(a - halo_ref, 0), min(b + halo_ref, h)
            src = src_ref[lo:hi] - mr
            keep = slice(a - lo, b - lo)
            c3 = sep_filter(src, kc3, kc3)
            self.ref_s[a:b] = sep_filter(c3, b3, b3)[keep] if sig > 0 else src[keep]
            self.gx[a:b] = sep_filter(c3, d3, b3)[keep]
            self.gy[a:b] = sep_filter(c3, b3, d3)[keep]
            del c3
            lo, hi = max(a - halo_dfm, 0), min(b + halo_dfm, h)
            src = src_dfm[lo:hi] - md
            keep = slice(a - lo, b - lo)
            ds = sep_filter(src, kg, kg) if sig > 0 else src
            self.values[pad + a:pad + b, pad:pad + w] = ds[keep]
            self.coef[pad + a:pad + b, pad:pad + w] = sep_filter(ds, kc, kc)[keep]

        self.coarse = params.coarse_levels == 1 and params.patch // 2 >= 11
        if self.coarse:
            h2, w2 = h // 2, w // 2

            def half(a):  # exact 2×2 block mean
                return cv2.resize(np.ascontiguousarray(a[:2 * h2, :2 * w2]), (w2, h2),
                                  interpolation=cv2.INTER_AREA)

            def coarse():  # (2×2 means of the input, centred: the mean is linear)
                self.ref2 = half(src_ref) - mr
                self.dfm2 = half(src_dfm) - md
        n_strips = max(1, min(h // 64, 4 * params.n_workers))
        edges = np.linspace(0, h, n_strips + 1).round().astype(int)
        tasks = [(strip, (a, b)) for a, b in zip(edges[:-1], edges[1:]) if b > a]
        if self.coarse:
            tasks.insert(0, (coarse, ()))
        if pool is None or params.n_workers == 1:
            for fn, args in tasks:
                fn(*args)
        else:
            for fut in [pool.submit(fn, *args) for fn, args in tasks]:
                fut.result()
        for dst in (self.coef, self.values):
            mirror_pad(dst, pad)


def _refine(img: _Images, top, left, p: DicParams, u0, v0, iters):
    # Coefficients are padded by img.pad: shift the patch origin accordingly.
    u, v, ncc, sigma, ok = icgn_translation(
        img.ref_s, img.gx, img.gy, img.coef, top, left, p.patch, u0, v0, order=img.order,
        max_iter=iters, tol_px=p.tol_px, pad=img.pad, values=img.values)
    return u, v, ncc, sigma * _sigma_inflation(p), ok


def _inside(shape, top, left, patch, u, v):
    # The matched patch must lie on the deformed image, pixel areas included (±0.5 px): the
    # mirror-extended interpolant is only trusted that far.
    h, w = shape
    return ((left + u >= -0.5) & (top + v >= -0.5) & (left + patch - 1 + u <= w - 0.5)
            & (top + patch - 1 + v <= h - 0.5))


def _subpixel_peak(surf, dy, dx, sdy, sdx, radius):
    """Integer peak + 3-point parabola along x and y on an NCC surface (n, 2R+1, 2R+1)."""
    ix = dx - sdx + radius
    iy = dy - sdy + radius
    k = np.arange(surf.shape[0])
    last = 2 * radius
    c0 = surf[k, iy, ix]
    cm_x = np.where(ix > 0, surf[k, iy, np.maximum(ix - 1, 0)], -np.inf)
    cp_x = np.where(ix < last, surf[k, iy, np.minimum(ix + 1, last)], -np.inf)
    cm_y = np.where(iy > 0, surf[k, np.maximum(iy - 1, 0), ix], -np.inf)
    cp_y = np.where(iy < last, surf[k, np.minimum(iy + 1, last), ix], -np.inf)
    return dx + parabola_offset(cm_x, c0, cp_x), dy + parabola_offset(cm_y, c0, cp_y)


def _full_search(img: _Images, p: DicParams, top, left, radius, sdy, sdx):
    """Full-resolution ZNCC search + parabola: (u, v, found)."""
    dy, dx, peak, surf, border = zncc_search(img.ref, img.dfm, top, left, p.patch, radius, sdy,
                                             sdx)
    u, v = _subpixel_peak(surf, dy, dx, sdy, sdx, radius)
    return u, v, np.isfinite(peak), border


def _coarse_search(img: _Images, p: DicParams, top, left, init):
    """Search on the half-resolution images → full-resolution (u, v, found), parabola-refined."""
    pc = p.patch // 2

    def origin(corner, size):
        # Full-res pixel X ↔ half-res (X − 0.5)/2; keep the same patch centre.
        c = (corner + (p.patch - 1) / 2.0 - 0.5) / 2.0 - (pc - 1) / 2.0
        return np.clip(np.rint(c), 0, size - pc).astype(np.int64)

    h2, w2 = img.ref2.shape
    sdy = np.rint(init[:, 1] / 2).astype(np.int64)
    sdx = np.rint(init[:, 0] / 2).astype(np.int64)
    radius = ceil(p.search / 2)
    dy, dx, peak, surf, border = zncc_search(img.ref2, img.dfm2, origin(top, h2),
                                             origin(left, w2), pc, radius, sdy, sdx)
    u, v = _subpixel_peak(surf, dy, dx, sdy, sdx, radius)
    return 2.0 * u, 2.0 * v, np.isfinite(peak), border, 2 * dx, 2 * dy


def _unmeasured(n: int):
    """Per-node outputs before measuring: u, v, ncc, sigma NaN; status ok."""
    u, v, ncc, sigma = (np.full(n, np.nan) for _ in range(4))
    return u, v, ncc, sigma, np.full(n, OK, dtype=np.int8)


def _match_block(img: _Images, p: DicParams, top, left, init, texture_min):
    """Measure one batch of nodes; returns u, v, ncc, sigma, status codes."""
    n = top.size
    u, v, ncc, sigma, status = _unmeasured(n)
    # Texture: standard deviation of the reference patch, as given (not smoothed).
    flat = _texture(img, p, top, left) < texture_min
    status[flat] = NO_TEXTURE
    sel = np.flatnonzero(~flat)
    if sel.size == 0:
        return u, v, ncc, sigma, status
    top, left, init = top[sel], left[sel], init[sel]
    start = np.rint(init).astype(np.int64)
    if p.refine == "icgn":
        if img.coarse:
            u0, v0, found, border, _, _ = _coarse_search(img, p, top, left, init)
        else:
            u0, v0, found, border = _full_search(img, p, top, left, p.search, start[:, 1],
                                                 start[:, 0])
        pu = np.where(found, u0, init[:, 0])  # parabola estimate, kept for failures
        pv = np.where(found, v0, init[:, 1])
        # Integer start (IC-GN converges from ±1 px; the first iteration is then a plain read).
        su, sv, sn, ss, ok = _refine(img, top, left, p, np.rint(pu), np.rint(pv), p.max_iter)
        if not img.coarse:  # diverged: report the parabola estimate (status low_ncc)
            su[~ok], sv[~ok] = pu[~ok], pv[~ok]
        retry = np.flatnonzero(~ok | ~(sn >= p.ncc_min)) if img.coarse else np.array([], int)
        if retry.size:  # the half-resolution search may have failed: search exhaustively
            fu, fv, f_found, f_border = _full_search(img, p, top[retry], left[retry], p.search,
                                                     start[retry, 1], start[retry, 0])
            ru, rv, rn, rs, rok = _refine(img, top[retry], left[retry], p, np.rint(fu),
                                          np.rint(fv), p.max_iter)
            better = rok & (~ok[retry] | (rn > np.nan_to_num(sn[retry], nan=-2.0)))
            k = retry[better]
            su[k], sv[k], sn[k], ss[k], ok[k] = ru[better], rv[better], rn[better], \
                rs[better], True
            found = found.copy()
            found[retry] |= f_found
            border = border.copy()
            border[retry] = f_border
            # Still failed: keep the parabola estimate of the exhaustive search (low_ncc).
            still = ~ok[retry] & f_found
            su[retry[still]], sv[retry[still]] = fu[still], fv[still]
        failed = ~ok
    else:  # parabola on the full-resolution NCC surface
        if img.coarse:  # integer peak from the pyramid, then ±2 px at full resolution
            _, _, _, border, cdx, cdy = _coarse_search(img, p, top, left, init)
            su, sv, found, b2 = _full_search(img, p, top, left, 2, cdy, cdx)
            border = border | b2
        else:
            su, sv, found, border = _full_search(img, p, top, left, p.search, start[:, 1],
                                                 start[:, 0])
        # NCC and σ of the parabola's estimate, evaluated like IC-GN's (no iteration).
        _, _, sn, ss, _ = _refine(img, top, left, p, su, sv, 1)
        failed = ~np.isfinite(sn)
    st = np.full(sel.size, OK, dtype=np.int8)
    low = failed | ~(sn >= p.ncc_min)
    # A poor match whose search was cut by the image border: the patch has left the image.
    edge = ~found | ~_inside(img.dfm.shape, top, left, p.patch, su, sv) | (low & border)
    st[low] = LOW_NCC
    st[edge] = EDGE
    for a in (su, sv, sn, ss):
        a[edge] = np.nan
    u[sel], v[sel], ncc[sel], sigma[sel], status[sel] = su, sv, sn, ss, st
    return u, v, ncc, sigma, status


def _texture(img: _Images, p: DicParams, top, left) -> np.ndarray:
    """Standard deviation of each reference patch as given (not smoothed), grey levels."""
    # (float32 is enough: the deviations are taken from each patch's own mean first.)
    t = sliding_window_view(img.ref, (p.patch, p.patch))[top, left].reshape(top.size, -1)
    t -= t.mean(axis=1, keepdims=True)
    return np.sqrt(np.einsum("ni,ni->n", t, t, dtype=np.float64) / t.shape[1])


def _match_seeded(img: _Images, p: DicParams, top, left, init, pred, texture_min):
    """Nodes between the seeds: IC-GN from the predicted displacement ``pred`` (n, 2) (NaN:
    none); nodes it does not confirm go through :func:`_match_block` (the search)."""
    n = top.size
    u, v, ncc, sigma, status = _unmeasured(n)
    flat = _texture(img, p, top, left) < texture_min
    status[flat] = NO_TEXTURE
    accept = np.zeros(n, bool)
    sel = np.flatnonzero(~flat & np.isfinite(pred[:, 0]))
    if sel.size:
        su, sv, sn, ss, ok = _refine(img, top[sel], left[sel], p, np.rint(pred[sel, 0]),
                                     np.rint(pred[sel, 1]), p.max_iter)
        with np.errstate(invalid="ignore"):
            good = (ok & (sn >= p.ncc_min)
                    & _inside(img.dfm.shape, top[sel], left[sel], p.patch, su, sv)
                    & (np.abs(su - init[sel, 0]) <= p.search + 1)
                    & (np.abs(sv - init[sel, 1]) <= p.search + 1))
        k = sel[good]
        u[k], v[k], ncc[k], sigma[k] = su[good], sv[good], sn[good], ss[good]
        accept[k] = True
    rest = np.flatnonzero(~flat & ~accept)
    if rest.size:
        out = _match_block(img, p, top[rest], left[rest], init[rest], texture_min)
        for a, b in zip((u, v, ncc, sigma, status), out):
            a[rest] = b
    return u, v, ncc, sigma, status


def _predict(idx, rows, cols, step, u, v, status):
    """Median displacement (n, 2) of the ok seeds at the corners of the seed cell of each node
    ``idx`` (grid row-major, ``rows`` × ``cols``); NaN where there is none."""
    r, c = idx // cols, idx % cols
    r0, c0 = r - r % step, c - c % step
    cand = []
    for rr in (r0, r0 + step):
        for cc in (c0, c0 + step):
            valid = (rr < rows) & (cc < cols)
            j = np.where(valid, rr * cols + cc, 0)
            cand.append(np.where(valid & (status[j] == OK), j, -1))
    cand = np.stack(cand, axis=1)
    have = cand >= 0
    some = have.any(axis=1)
    out = np.full((idx.size, 2), np.nan)
    for col, a in enumerate((u, v)):
        vals = np.where(have, a[np.maximum(cand, 0)], np.nan)[some]
        out[some, col] = _nanmedian_rows(vals)
    return out


def _nanmedian_rows(vals: np.ndarray) -> np.ndarray:
    """Median of the finite values of each row (each row has at least one). ``np.nanmedian``
    would import ``numpy.ma`` for these short rows."""
    k = np.isfinite(vals).sum(axis=1)
    srt = np.sort(vals, axis=1)  # NaN last
    rows = np.arange(vals.shape[0])
    return 0.5 * (srt[rows, (k - 1) // 2] + srt[rows, k // 2])


def match_grid(reference: np.ndarray, deformed: np.ndarray, params: DicParams | None = None,
               mask: np.ndarray | None = None, initial: Initial = None,
               progress: Callable[[float], None] | None = None,
               is_cancelled: Callable[[], bool] | None = None) -> DicResult:
    """Displacement of every node of a regular grid from a reference to a deformed image.

    Parameters
    ----------
    reference, deformed : ndarray
        (H, W) grey or (H, W, 3|4) colour (BGR[A], as OpenCV reads), uint8, uint16 or float,
        same size. Arrays are indexed ``[row, col]``.
    params : DicParams, optional
        Grid, search and filter settings (px); default ``DicParams()``.
    mask : ndarray (H, W) bool, optional
        Area of interest in the reference image, True = measure. A node whose centre pixel
        (rounded) is False gets the status ``masked``.
    initial : ndarray (N, 2) or callable, optional
        Initial displacement ``(u, v)`` (px) of each node, grid row-major order; the search
        is centred on it. A callable gets the node centres ``(x, y)`` (N,) and returns
        ``(N, 2)`` or a tuple ``(u, v)``. Default zero.
    progress : callable, optional
        Called with the percentage done (0–100).
    is_cancelled : callable, optional
        Polled between batches; when it returns True, :class:`CancelledError` is raised.

    Returns
    -------
    DicResult
        One row per node, nodes ordered row-major; ``u, v`` in px along +x, +y.

    Raises
    ------
    InputError
        Images of different sizes or unsupported type, patch larger than the image, mask or
        initial displacement of the wrong shape.
    CancelledError
        If ``is_cancelled()`` returned True.
    """
    t0 = time.perf_counter()
    ref, scale, ref_mean = _grey(reference, "reference")
    dfm, _, dfm_mean = _grey(deformed, "deformed")
    return _match_grey(ref, dfm, scale, (ref_mean, dfm_mean), params, mask, initial, progress,
                       is_cancelled, t0)


def _match_grey(ref, dfm, scale, means, params, mask, initial, progress, is_cancelled, t0):
    """:func:`match_grid` on float32 grey images (``scale``: 257 for 16-bit sources)."""
    if params is None:
        params = DicParams()
    if not isinstance(params, DicParams):
        raise TypeError(f"params must be a DicParams, got {type(params).__name__}")
    if ref.shape != dfm.shape:
        raise InputError(f"reference and deformed images differ in size: {ref.shape[1]}×"
                         f"{ref.shape[0]} px vs {dfm.shape[1]}×{dfm.shape[0]} px (W×H)")
    h, w = ref.shape
    if params.similarity == "gradient":
        ref, dfm, means = _gradient_images(ref, dfm, scale)
    if mask is not None:
        mask = np.asarray(mask)
        if mask.shape != (h, w):
            raise InputError(f"mask has shape {mask.shape} (rows, cols) but the images are "
                             f"{(h, w)}; the mask must be the size of the reference image")
        mask = mask.astype(bool)
    tops, lefts = grid_layout(h, w, params)
    rows, cols = tops.size, lefts.size
    top = np.repeat(tops, cols)
    left = np.tile(lefts, rows)
    half = (params.patch - 1) / 2.0
    x = left + half
    y = top + half
    init = _initial_array(initial, x, y)
    n = x.size
    u = np.full(n, np.nan)
    v = np.full(n, np.nan)
    ncc = np.full(n, np.nan)
    sigma = np.full(n, np.nan)
    status = np.full(n, OK, dtype=np.int8)
    affine = np.zeros(n, bool)

    todo = np.ones(n, bool)
    if mask is not None:
        inside = mask[np.floor(y + 0.5).astype(int), np.floor(x + 0.5).astype(int)]
        status[~inside] = MASKED
        todo &= inside
    def report(pct):
        if progress is not None:
            progress(float(pct))

    report(0)
    idx = np.flatnonzero(todo)
    if idx.size:
        done = 0
        tmin = params.texture_min * scale

        def run(fn, b, *extra):
            if is_cancelled is not None and is_cancelled():
                raise CancelledError("image correlation cancelled")
            return b, fn(img, params, top[b], left[b], init[b], *extra, tmin)

        def run_all(pool, nodes, fn, *extra):
            nonlocal done
            futures = [pool.submit(run, fn, nodes[i:i + params.block],
                                   *(e[i:i + params.block] for e in extra))
                       for i in range(0, nodes.size, params.block)]
            try:
                for fut in as_completed(futures):
                    b, (bu, bv, bn, bs, bst) = fut.result()
                    u[b], v[b], ncc[b], sigma[b], status[b] = bu, bv, bn, bs, bst
                    done += b.size
                    report(5 + 94 * done / idx.size)
                    if is_cancelled is not None and is_cancelled():
                        raise CancelledError("image correlation cancelled")
            except BaseException:
                for f in futures:
                    f.cancel()
                raise

        with ThreadPoolExecutor(max_workers=params.n_workers) as pool:
            img = _Images(ref, dfm, params, pool, means)
            report(5)
            step = params.seed_step
            if params.refine == "icgn" and img.coarse and step > 1:
                # Seeds (every step-th node along x and y) are searched; the nodes between
                # them start from the seeds around them (see DicParams.seed_step).
                seed = ((idx // cols) % step == 0) & ((idx % cols) % step == 0)
                run_all(pool, idx[seed], _match_block)
                others = idx[~seed]
                if others.size:
                    run_all(pool, others, _match_seeded,
                            _predict(others, rows, cols, step, u, v, status))
            else:
                run_all(pool, idx, _match_block)
            if params.shape == "affine":
                affine = _affine_pass(img, params, pool, top, left, u, v, ncc, sigma, status,
                                      rows, cols, is_cancelled)
    extra = {"affine": affine} if params.shape == "affine" else {}
    apply_filters(u, v, status, (rows, cols), params)
    report(100)
    return DicResult(x=x.astype(np.float64), y=y.astype(np.float64), u=u, v=v, ncc=ncc,
                     sigma=sigma, status_code=status, shape=(rows, cols), params=params,
                     seconds=time.perf_counter() - t0, extra=extra)


def _neighbour_gradients(u, v, good, rows, cols, spacing) -> np.ndarray:
    """Displacement gradients ``(u_x, u_y, v_x, v_y)`` (n, 4) from the grid neighbours:
    central differences of the ``good`` nodes, else one-sided, else 0."""
    out = np.zeros((u.size, 4))
    for k, comp in enumerate((u, v)):
        g = np.where(good, comp, np.nan).reshape(rows, cols)
        for j, axis in enumerate((1, 0)):
            pad = [(0, 0), (0, 0)]
            pad[axis] = (1, 1)
            e = np.pad(g, pad, constant_values=np.nan)
            sl = [slice(None), slice(None)]
            sl[axis] = slice(2, None)
            nxt = e[tuple(sl)]
            sl[axis] = slice(None, -2)
            prv = e[tuple(sl)]
            est = (nxt - prv) / (2.0 * spacing)
            for alt in ((nxt - g) / spacing, (g - prv) / spacing):
                est = np.where(np.isfinite(est), est, alt)
            out[:, 2 * k + j] = np.where(np.isfinite(est), est, 0.0).ravel()
    return out


def _affine_pass(img: _Images, p: DicParams, pool, top, left, u, v, ncc, sigma, status, rows,
                 cols, is_cancelled) -> np.ndarray:
    """Refine with the affine shape function the nodes where the neighbours show strain.

    Fast path: a node keeps its translation result unless its grid neighbours say that its
    displacement changes by more than ``affine_min_px`` across the patch, or it missed
    ``ncc_min`` by less than 0.2 (strain decorrelates a translation-only patch). Returns the
    mask of the nodes whose (u, v, ncc, sigma) now come from the affine refinement.
    """
    with np.errstate(invalid="ignore"):
        grads = _neighbour_gradients(u, v, status == OK, rows, cols, p.spacing)
        change = np.abs(grads).max(axis=1) * (p.patch - 1)
        near = (status == LOW_NCC) & (ncc >= p.ncc_min - 0.2)
    cand = np.flatnonzero(np.isfinite(u) & np.isfinite(v) & (
        ((status == OK) & (change > p.affine_min_px)) | near))
    done = np.zeros(u.size, bool)

    def one(b):
        if is_cancelled is not None and is_cancelled():
            raise CancelledError("image correlation cancelled")
        p0 = np.column_stack([u[b], v[b], grads[b]])
        pa, na, sa, oka = icgn_affine(img.ref_s, img.gx, img.gy, img.coef, top[b], left[b],
                                      p.patch, p0, order=img.order, max_iter=p.max_iter,
                                      tol_px=p.tol_px, pad=img.pad)
        return b, pa, na, sa * _sigma_inflation(p), oka

    futures = [pool.submit(one, cand[i:i + p.block]) for i in range(0, cand.size, p.block)]
    for fut in futures:
        b, pa, na, sa, oka = fut.result()
        with np.errstate(invalid="ignore"):
            take = (oka & _inside(img.dfm.shape, top[b], left[b], p.patch, pa[:, 0], pa[:, 1])
                    & (np.hypot(pa[:, 0] - u[b], pa[:, 1] - v[b]) <= 1.0)
                    & (na >= np.nan_to_num(ncc[b], nan=-2.0) - 2e-3))
        k = b[take]
        u[k], v[k], ncc[k], sigma[k] = pa[take, 0], pa[take, 1], na[take], sa[take]
        status[k[(status[k] == LOW_NCC) & (ncc[k] >= p.ncc_min)]] = OK
        done[k] = True
    return done


def apply_filters(u, v, status, shape, params: DicParams) -> None:
    """Post-filters of the ok nodes, in place: the normalised median test (status
    ``outlier``), then the paper's percentile filter on the modulus (status ``percentile``)."""
    ok = status == OK
    if params.median_threshold > 0 and ok.sum() > 1:
        status[median_test(u, v, ok, shape, params.median_threshold,
                           params.median_eps_px)] = OUTLIER
        ok = status == OK
    # Percentile filter on the modulus of the ok nodes (paper §3.3).
    if params.percentile < 100.0 and ok.sum() > 1:
        mod = np.hypot(u, v)
        limit = np.percentile(mod[ok], params.percentile)
        status[ok & (mod > limit)] = PERCENTILE


def median_test(u, v, good, shape, threshold: float = 2.0, eps_px: float = 0.1,
                min_neighbours: int = 3) -> np.ndarray:
    """Normalised median test (Westerweel & Scarano 2005) on a grid of vectors.

    For each ``good`` node, the median ``U_m`` of its ``good`` neighbours among the 8 around
    it and the median ``r_m`` of their residuals ``|U_i − U_m|`` give, per component, the
    normalised residual ``|U_0 − U_m| / (r_m + ε)``; the node fails when the norm of the two
    components' residuals exceeds ``threshold``. ``ε`` (px) is the fluctuation accepted as
    noise where the neighbours agree exactly. Nodes with fewer than ``min_neighbours`` good
    neighbours are not tested.

    Returns the boolean mask (N,) of the failing nodes.
    """
    rows, cols = shape
    n = rows * cols
    offsets = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx]
    with np.errstate(invalid="ignore"):
        res2 = np.zeros((rows, cols))
        count = None
        for comp in (u, v):
            g = np.where(good, comp, np.nan).reshape(rows, cols)
            e = np.pad(g, 1, constant_values=np.nan)
            nb = np.stack([e[1 + dy:1 + dy + rows, 1 + dx:1 + dx + cols]
                           for dy, dx in offsets], axis=-1)
            finite = np.isfinite(nb)
            count = finite.sum(axis=-1)
            testable = count >= min_neighbours
            um = np.full((rows, cols), np.nan)
            rm = np.full((rows, cols), np.nan)
            if testable.any():
                vals = nb[testable]
                med = _nanmedian_rows(vals)
                um[testable] = med
                rm[testable] = _nanmedian_rows(np.abs(vals - med[:, None]))
            res2 += ((g - um) / (rm + eps_px)) ** 2
        fail = np.sqrt(res2) > threshold
    return (fail & np.isfinite(res2)).reshape(n) & np.asarray(good, bool).reshape(n)


def _sigma_inflation(p: DicParams) -> float:
    # The Gaussian pre-smoothing correlates the residuals over ≈ 4πσ² px, so the patch holds
    # that many times fewer independent residuals than pixels: inflate the variance by it.
    return float(np.sqrt(max(1.0, 4.0 * np.pi * float(p.smooth_sigma) ** 2)))


def match_files(ref_path, def_path, params: DicParams | None = None, mask_path=None,
                initial: Initial = None, progress: Callable[[float], None] | None = None,
                is_cancelled: Callable[[], bool] | None = None) -> DicResult:
    """:func:`match_grid` on two image files (and an optional mask image, non-zero = measure).

    Raises
    ------
    InputError
        Unreadable files, images of different sizes, a mask of the wrong size (the message
        names the file), and every error of :func:`match_grid`.
    """
    t0 = time.perf_counter()
    # Both photos (and the mask) are decoded at once, each straight to float32 grey in its
    # own thread (OpenCV's decoders release the GIL).
    with ThreadPoolExecutor(max_workers=3) as pool:
        fut_ref = pool.submit(_load, ref_path, "reference")
        fut_dfm = pool.submit(_load, def_path, "deformed")
        fut_mask = pool.submit(read_image, mask_path, grey=False) if mask_path else None
        ref, scale, ref_mean = fut_ref.result()
        dfm, _, dfm_mean = fut_dfm.result()
        m = fut_mask.result() if fut_mask is not None else None
    if ref.shape != dfm.shape:
        raise InputError(f"images differ in size: {ref_path} is {ref.shape[1]}×{ref.shape[0]} px, "
                         f"{def_path} is {dfm.shape[1]}×{dfm.shape[0]} px")
    mask = None
    if m is not None:
        if m.shape[:2] != ref.shape:
            raise InputError(f"mask {mask_path} is {m.shape[1]}×{m.shape[0]} px but the images are "
                             f"{ref.shape[1]}×{ref.shape[0]} px; draw the mask on the reference")
        mask = m > 0 if m.ndim == 2 else (m > 0).any(axis=2)
    return _match_grey(ref, dfm, scale, (ref_mean, dfm_mean), params, mask, initial, progress,
                       is_cancelled, t0)


def _load(path, name: str):
    grey, scale = read_grey(path)
    return grey, scale, _mean(grey, name)
