"""Eulerian-grid correlation of two images (paper §2.2, §3.3): search, refinement, statuses.

Work runs on a pool of ``DicParams.n_workers`` threads (numpy, BLAS and OpenCV release the
GIL): first the half-resolution search of the seeds (every ``seed_step``-th node along x and
y), in blocks of ``DicParams.block``; then one grid row at a time, every node of the row by
IC-GN from its seed's estimate or from the seeds around it, and an exhaustive search only
where IC-GN does not confirm that start. Nothing image-sized is computed: the reference
patches and their derivatives are filtered band by band for the nodes of each row (see
:class:`_Images`).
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
from ._icgn import icgn_affine, icgn_translation, strided
from ._interp import gauss_kernel, sep_filter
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
    """Grey image the engine works on — 8-bit grey as it is, anything else float32 (may share
    memory with ``image``: never modified) —, the threshold scale of its bit depth and its
    mean (float64)."""
    a = np.asarray(image)
    if a.dtype == np.bool_ or not (np.issubdtype(a.dtype, np.integer)
                                    or np.issubdtype(a.dtype, np.floating)):
        raise InputError(f"{name} image has dtype {a.dtype}; expected uint8, uint16 or float")
    scale = 257.0 if a.dtype == np.uint16 else 1.0
    g = np.ascontiguousarray(a) if a.dtype == np.uint8 and a.ndim == 2 else to_grey(a)
    return g, scale, _mean(g, name)


def _mean(g: np.ndarray, name: str) -> float:
    # The float64 sum is finite exactly when every pixel is (no overflow from float32 values).
    if g.dtype == np.uint8:  # (cannot hold a NaN; OpenCV's mean is one fast pass)
        import cv2

        return float(cv2.mean(g)[0]) if g.size else 0.0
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
    """What the worker threads share, read-only.

    The engine represents each image by its B-spline of degree ``interp_order`` *without* the
    interpolating prefilter (a B-spline approximation: the coefficients are the pixels). That
    representation low-passes like a Gaussian of σ = sqrt((n + 1)/12) px (0.71 px quintic),
    the pre-smoothing that removes the near-Nyquist content interpolation cannot shift; and
    since both images go through the same kernel, the registration keeps the alias
    suppression of the quintic spline (the error of content at ω is β̂(ω + 2π)/β̂(ω) in both
    schemes) at no image-wide cost: the deformed image is sampled straight from its pixels,
    and the reference patches and their derivatives are 5-tap filters computed band by band
    for the nodes that need them (:meth:`reference`). A ``smooth_sigma`` above that σ adds a
    Gaussian of the difference (in quadrature) to both images first.
    """

    def __init__(self, ref: np.ndarray, dfm: np.ndarray, params: DicParams,
                 means: tuple[float, float], prepared: tuple = (None, None)):
        """``prepared``: what :func:`_prepare` made of ``ref`` and ``dfm`` as given (while the
        files decoded), used where the images are used as given."""
        from ._interp import bspline

        order = self.order = params.interp_order
        self.pad = order + 1
        self.patch = params.patch
        extra = _extra_sigma(params)
        if extra > 0 or max(abs(means[0]), abs(means[1])) > 1024:
            # Float32 centred on the global means: float32 sums keep their precision on 16-bit
            # images with a large offset.
            k = gauss_kernel(extra) if extra > 0 else None
            ref, dfm = (_centred(a, m, k) for a, m in ((ref, means[0]), (dfm, means[1])))
        elif ref.dtype != dfm.dtype:  # one 8-bit, one float: OpenCV wants one type
            ref, dfm = ref.astype(np.float32), dfm.astype(np.float32)
        self.ref, self.dfm = ref, dfm
        taps = np.arange(-(order // 2), order // 2 + 1, dtype=np.float64)
        self.kb = bspline(taps, order).astype(np.float32)  # β at the integers
        self.kd = (-bspline(taps, order, 1)).astype(np.float32)  # d/dx as a correlation
        self.halo = order // 2
        self.coarse = _coarse(params)
        parts = [given[1] if given is not None and given[0] is used
                 else _prepare(used, params, deformed)
                 for used, given, deformed in ((ref, prepared[0], False),
                                               (dfm, prepared[1], True))]
        self.coef = parts[1]["coef"]
        if self.coarse:
            self.ref2, self.dfm2 = parts[0]["half"], parts[1]["half"]

    def reference(self, top: np.ndarray, left: np.ndarray, with_texture: bool = True):
        """``kmat`` (n, 4, P²) of the nodes' reference patches (see
        :func:`._icgn.icgn_translation`; row 1 already centred) and the standard deviation of
        each patch's pixels.

        The filters run on one band of image rows per distinct ``top`` (a grid row), over the
        columns its nodes cover plus the filter's halo, so nothing image-sized is allocated.
        """
        import cv2

        n, p, hb = top.size, self.patch, self.halo
        h, w = self.ref.shape
        kmat = np.empty((n, 4, p * p), np.float32)
        kmat[:, 0] = 1.0
        std = np.empty(n)
        border = cv2.BORDER_REFLECT_101
        for t in sorted(set(top.tolist())):  # (np.unique would import numpy.ma)
            k = np.flatnonzero(top == t)
            lk = left[k]
            l0, l1 = int(lk.min()), int(lk.max()) + p
            r0, c0 = max(t - hb, 0), max(l0 - hb, 0)
            src = self.ref[r0:min(t + p + hb, h), c0:min(l1 + hb, w)]
            oy, ox = t - r0, lk - c0
            # the nodes of a grid row are usually a run of equally spaced patches: write them
            # into K in one copy, through a strided view of the band
            run = k.size > 1 and k[-1] - k[0] == k.size - 1 and np.all(np.diff(ox) == ox[1] - ox[0])
            for row, kx, ky in ((1, self.kb, self.kb), (2, self.kd, self.kb),
                                (3, self.kb, self.kd)):
                band = cv2.sepFilter2D(src, cv2.CV_32F, kx, ky, borderType=border)
                if row == 1:  # f is written centred: its patch means from column sums
                    mean = (_box_sums(band[oy:oy + p], ox, p) / (p * p)).astype(np.float32)
                    step = int(ox[1] - ox[0]) if run else 0
                    if step >= p:  # patches side by side: remove each mean from its columns
                        cols = np.zeros(band.shape[1], np.float32)
                        strided(cols, (k.size, p), (step * 4, 4), int(ox[0]) * 4)[...] = \
                            mean[:, None]
                        band[oy:oy + p] -= cols
                if run:
                    dst = kmat[k[0]:k[-1] + 1, row].reshape(k.size, p, p)
                    view = strided(band, (k.size, p, p), (int(ox[1] - ox[0]) * 4,
                                                          band.strides[0], 4),
                                   int(oy) * band.strides[0] + int(ox[0]) * 4)
                    if row == 1 and step < p:
                        np.subtract(view, mean[:, None, None], out=dst)
                    else:
                        dst[...] = view
                else:
                    kmat[k, row] = sliding_window_view(band, (p, p))[oy, ox].reshape(k.size,
                                                                                     -1)
                    if row == 1:
                        kmat[k, row] -= mean[:, None]
            if with_texture:  # of the pixels as given
                std[k] = _box_std(self.ref[t:t + p, l0:l1], lk - l0, p)
        return kmat, std


    def values(self, top, left, start):
        """The deformed image's interpolant at the integer pixels of the band the patches at
        the integer shifts ``start`` (n, 2) cover: ``(band, row0, col0)`` for
        :func:`._icgn.icgn_translation` (one 5-tap filter instead of interpolating)."""
        import cv2

        p, pad, hb = self.patch, self.pad, self.halo
        hp, wp = self.coef.shape
        # rows and columns of coef (padded) the patches read, plus the filter's halo
        y0 = max(int((top + start[:, 1]).min()) + pad - hb, 0)
        y1 = min(int((top + start[:, 1]).max()) + p + pad + hb, hp)
        x0 = max(int((left + start[:, 0]).min()) + pad - hb, 0)
        x1 = min(int((left + start[:, 0]).max()) + p + pad + hb, wp)
        if y1 - y0 <= 2 * hb or x1 - x0 <= 2 * hb or y1 - y0 > 4 * p + 2 * hb:
            return None  # (starts spread over many rows: interpolating is cheaper)
        band = cv2.sepFilter2D(self.coef[y0:y1, x0:x1], cv2.CV_32F, self.kb, self.kb,
                               borderType=cv2.BORDER_REFLECT_101)
        return band, y0 - pad, x0 - pad


def _coarse(p: DicParams) -> bool:
    """Whether the integer search runs on the half-resolution images."""
    return p.coarse_levels == 1 and p.patch // 2 >= 11


def _prepare(img: np.ndarray, params: DicParams, deformed: bool) -> dict:
    """The image-wide arrays :class:`_Images` derives from one image: ``"half"``, its
    half-resolution copy for the search (exact 2×2 block means, rounded for 8-bit images: only
    the integer peak is used), and for the deformed image ``"coef"``, the image padded by the
    interpolation's border (mirrored)."""
    import cv2

    out = {}
    if _coarse(params):
        h2, w2 = img.shape[0] // 2, img.shape[1] // 2
        out["half"] = cv2.resize(np.ascontiguousarray(img[:2 * h2, :2 * w2]), (w2, h2),
                                 interpolation=cv2.INTER_AREA)
    if deformed:
        pad = params.interp_order + 1
        out["coef"] = cv2.copyMakeBorder(img, pad, pad, pad, pad, cv2.BORDER_REFLECT_101)
    return out


def _box_sums(band: np.ndarray, cols: np.ndarray, p: int, dtype=None) -> np.ndarray:
    """Sums (float64) of the ``p``-px squares of a band of ``p`` rows that start at the
    columns ``cols``: column sums (in ``dtype``, default the band's), then running sums along
    the row. (Not a BLAS product with a row of ones: OpenBLAS would run it on its own threads,
    which then spin.)"""
    run = np.zeros(band.shape[1] + 1)
    np.cumsum(np.add.reduce(band, axis=0, dtype=dtype), dtype=np.float64, out=run[1:])
    return run[cols + p] - run[cols]


def _box_std(band: np.ndarray, cols: np.ndarray, p: int) -> np.ndarray:
    """Standard deviation (float64) of the pixels of the ``p``-px squares of a band of ``p``
    rows starting at the columns ``cols``, from :func:`_box_sums` of the pixels and of their
    squares (8-bit pixels: exact — uint32 column sums, and squares as float32 whose column
    sums stay below 2²⁴ —; else float64)."""
    import cv2

    if band.dtype == np.uint8 and p * 255 ** 2 < 2 ** 24:
        s1 = _box_sums(band, cols, p, np.uint32)
        s2 = _box_sums(cv2.multiply(band, band, dtype=cv2.CV_32F), cols, p)
    else:
        f = band.astype(np.float64)
        s1, s2 = _box_sums(f, cols, p), _box_sums(f * f, cols, p)
    var = (s2 - s1 ** 2 / (p * p)) / (p * p)
    return np.sqrt(np.maximum(var, 0.0))


def _extra_sigma(p: DicParams) -> float:
    """σ (px) of the Gaussian added to the B-spline's own smoothing (0: none)."""
    own = np.sqrt((p.interp_order + 1) / 12.0)
    extra = float(np.sqrt(max(float(p.smooth_sigma) ** 2 - own ** 2, 0.0)))
    return extra if extra > 0.05 else 0.0


def _centred(a: np.ndarray, mean: float, kernel) -> np.ndarray:
    out = np.subtract(a, np.float32(mean), dtype=np.float32)
    if kernel is not None:
        out = sep_filter(out, kernel, kernel)
    return out


def _refine(img: _Images, kmat, top, left, p: DicParams, u0, v0, iters, values=None):
    u, v, ncc, sigma, ok = icgn_translation(
        kmat, img.coef, top, left, p.patch, u0, v0, order=img.order, max_iter=iters,
        tol_px=p.tol_px, pad=img.pad, values=values, centred=True)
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
    """Full-resolution ZNCC search + parabola: (u, v, found, at_border)."""
    dy, dx, peak, surf, border = zncc_search(img.ref, img.dfm, top, left, p.patch, radius, sdy,
                                             sdx)
    u, v = _subpixel_peak(surf, dy, dx, sdy, sdx, radius)
    return u, v, np.isfinite(peak), border


def _coarse_search(img: _Images, p: DicParams, top, left, init, centre=None):
    """Search on the half-resolution images → full-resolution (u, v) parabola estimate, peak
    NCC, at_border and the integer peak (2 dx, 2 dy); NaN/−inf where no shift was valid.

    The whole range is ``init`` ± ``search``. With ``centre`` (n, 2) (full-resolution u, v;
    NaN: none), a node is first searched only ±:data:`_LOCAL` half-resolution px around it,
    and over the whole range where that does not confirm it: no centre, a peak below
    ``ncc_min``, on the rim of the small window or outside the whole range, or a window cut by
    the image border.
    """
    radius = ceil(p.search / 2)
    sdy = np.rint(init[:, 1] / 2).astype(np.int64)
    sdx = np.rint(init[:, 0] / 2).astype(np.int64)
    if centre is None:
        return _half_search(img, p, top, left, sdy, sdx, radius)
    out = [np.full(top.size, np.nan), np.full(top.size, np.nan),
           np.full(top.size, -np.inf), np.zeros(top.size, bool),
           np.zeros(top.size, np.int64), np.zeros(top.size, np.int64)]
    with np.errstate(invalid="ignore"):
        near = np.flatnonzero(np.isfinite(centre).all(axis=1))
        cy = np.rint(centre[near, 1] / 2).astype(np.int64)
        cx = np.rint(centre[near, 0] / 2).astype(np.int64)
    far = np.ones(top.size, bool)
    if near.size:
        res = _half_search(img, p, top[near], left[near], cy, cx, _LOCAL)
        dx, dy = res[4] // 2, res[5] // 2
        ok = ((res[2] >= p.ncc_min) & ~res[3] & (np.abs(dx - cx) < _LOCAL)
              & (np.abs(dy - cy) < _LOCAL) & (np.abs(dx - sdx[near]) <= radius)
              & (np.abs(dy - sdy[near]) <= radius))
        for a, r in zip(out, res):
            a[near[ok]] = r[ok]
        far[near[ok]] = False
    far = np.flatnonzero(far)
    if far.size:
        res = _half_search(img, p, top[far], left[far], sdy[far], sdx[far], radius)
        for a, r in zip(out, res):
            a[far] = r
    return tuple(out)


_LOCAL = 2  # half-resolution px: the window of a seed searched around its neighbours' motion


def _half_search(img: _Images, p: DicParams, top, left, sdy, sdx, radius):
    """:func:`_coarse_search` over ``radius`` half-resolution px around (``sdx``, ``sdy``)."""
    pc = p.patch // 2

    def origin(corner, size):
        # Full-res pixel X ↔ half-res (X − 0.5)/2; keep the same patch centre.
        c = (corner + (p.patch - 1) / 2.0 - 0.5) / 2.0 - (pc - 1) / 2.0
        return np.clip(np.rint(c), 0, size - pc).astype(np.int64)

    h2, w2 = img.ref2.shape
    dy, dx, peak, surf, border = zncc_search(img.ref2, img.dfm2, origin(top, h2),
                                             origin(left, w2), pc, radius, sdy, sdx)
    u, v = _subpixel_peak(surf, dy, dx, sdy, sdx, radius)
    found = np.isfinite(peak)
    return (np.where(found, 2.0 * u, np.nan), np.where(found, 2.0 * v, np.nan), peak, border,
            2 * dx, 2 * dy)


def _unmeasured(n: int):
    """Per-node outputs before measuring: u, v, ncc, sigma NaN; status ok."""
    u, v, ncc, sigma = (np.full(n, np.nan) for _ in range(4))
    return u, v, ncc, sigma, np.full(n, OK, dtype=np.int8)


def _measure(img: _Images, p: DicParams, top, left, init, start, coarse, texture_min):
    """Measure one batch of nodes (one grid row); returns u, v, ncc, sigma, status codes.

    ``start`` (n, 2): where IC-GN starts (the node's own half-resolution estimate or the
    seeds' prediction; NaN: none). A node IC-GN does not confirm there — not converged, NCC
    below ``ncc_min``, off the image or more than ``search`` + 1 px from ``init`` — is searched
    exhaustively at full resolution around ``init`` and refined again from that peak.
    ``coarse`` (n, 2): the integer half-resolution peak (parabola refinement only; NaN: none).
    """
    n = top.size
    u, v, ncc, sigma, status = _unmeasured(n)
    kmat, texture = img.reference(top, left)
    flat = texture < texture_min  # standard deviation of the patch as given
    status[flat] = NO_TEXTURE
    sel = np.flatnonzero(~flat)
    if sel.size == 0:
        return u, v, ncc, sigma, status
    if sel.size < n:
        top, left, init, kmat = top[sel], left[sel], init[sel], kmat[sel]
        start = start[sel]
        coarse = coarse[sel]
    m = sel.size
    istart = np.rint(init).astype(np.int64)
    found = np.ones(m, bool)
    border = np.zeros(m, bool)
    if p.refine == "icgn":
        su, sv, sn, ss = (np.full(m, np.nan) for _ in range(4))
        ok = np.zeros(m, bool)
        have = np.isfinite(start[:, 0])
        if have.any():
            part = not have.all()
            ks = kmat[have] if part else kmat
            th, lh = (top[have], left[have]) if part else (top, left)
            st = np.rint(start[have])
            ru, rv, rn, rs, rok = _refine(img, ks, th, lh, p, st[:, 0], st[:, 1], p.max_iter,
                                          img.values(th, lh, st))
            su[have], sv[have], sn[have], ss[have], ok[have] = ru, rv, rn, rs, rok
        with np.errstate(invalid="ignore"):
            good = (ok & (sn >= p.ncc_min) & _inside(img.dfm.shape, top, left, p.patch, su, sv)
                    & (np.abs(su - init[:, 0]) <= p.search + 1)
                    & (np.abs(sv - init[:, 1]) <= p.search + 1))
        ok &= good
        retry = np.flatnonzero(~good)
        if retry.size:  # no start, or not confirmed: search exhaustively
            fu, fv, f_found, f_border = _full_search(img, p, top[retry], left[retry], p.search,
                                                     istart[retry, 1], istart[retry, 0])
            ru, rv, rn, rs, rok = _refine(img, kmat[retry], top[retry], left[retry], p,
                                          np.rint(fu), np.rint(fv), p.max_iter)
            had = have[retry]
            better = rok | ~had
            k = retry[better]
            su[k], sv[k], sn[k], ss[k], ok[k] = (a[better] for a in (ru, rv, rn, rs, rok))
            found[retry] = f_found
            border[retry] = f_border
            # Still failed: keep the parabola estimate of the exhaustive search (low_ncc).
            still = ~ok[retry] & f_found
            su[retry[still]], sv[retry[still]] = fu[still], fv[still]
        failed = ~ok
    else:  # parabola on the full-resolution NCC surface
        cs = coarse
        from_coarse = np.isfinite(cs[:, 0])
        su, sv = np.full(m, np.nan), np.full(m, np.nan)
        for k, radius, centre in ((np.flatnonzero(from_coarse), 2, cs),
                                  (np.flatnonzero(~from_coarse), p.search, istart)):
            if k.size:  # ±2 px around the half-resolution peak, or the whole search range
                c = centre[k].astype(np.int64)
                su[k], sv[k], found[k], border[k] = _full_search(img, p, top[k], left[k],
                                                                 radius, c[:, 1], c[:, 0])
        # NCC and σ of the parabola's estimate, evaluated like IC-GN's (no iteration).
        _, _, sn, ss, _ = _refine(img, kmat, top, left, p, su, sv, 1)
        failed = ~np.isfinite(sn)
    stc = np.full(m, OK, dtype=np.int8)
    low = failed | ~(sn >= p.ncc_min)
    # A poor match whose search was cut by the image border: the patch has left the image.
    edge = ~found | ~_inside(img.dfm.shape, top, left, p.patch, su, sv) | (low & border)
    stc[low] = LOW_NCC
    stc[edge] = EDGE
    for a in (su, sv, sn, ss):
        a[edge] = np.nan
    u[sel], v[sel], ncc[sel], sigma[sel], status[sel] = su, sv, sn, ss, stc
    return u, v, ncc, sigma, status


def _predict(idx, rows, cols, step, cu, cv, good):
    """Median displacement (n, 2) of the ``good`` seeds at the corners of the seed cell of
    each node ``idx`` (grid row-major, ``rows`` × ``cols``); NaN where there is none."""
    r, c = idx // cols, idx % cols
    r0, c0 = r - r % step, c - c % step
    cand = []
    for rr in (r0, r0 + step):
        for cc in (c0, c0 + step):
            valid = (rr < rows) & (cc < cols)
            j = np.where(valid, rr * cols + cc, 0)
            cand.append(np.where(valid & good[j], j, -1))
    cand = np.stack(cand, axis=1)
    have = cand >= 0
    some = have.any(axis=1)
    out = np.full((idx.size, 2), np.nan)
    for col, a in enumerate((cu, cv)):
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
        same size. Arrays are indexed ``[row, col]``. 8-bit grey images are used as they
        are (no copy).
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


def _match_grey(ref, dfm, scale, means, params, mask, initial, progress, is_cancelled, t0,
                prepared=(None, None)):
    """:func:`match_grid` on grey images (uint8 or float32; ``scale``: 257 for 16-bit
    sources; ``prepared``: see :class:`_Images`)."""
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

    def check():
        if is_cancelled is not None and is_cancelled():
            raise CancelledError("image correlation cancelled")

    report(0)
    idx = np.flatnonzero(todo)
    if idx.size:
        with ThreadPoolExecutor(max_workers=params.n_workers) as pool:
            img = _Images(ref, dfm, params, means, prepared)
            start = np.full((n, 2), np.nan)
            coarse = np.full((n, 2), np.nan)
            if img.coarse:  # half-resolution search of the seeds (or of every node)
                step = params.seed_step if params.refine == "icgn" else 1
                seed = ((idx // cols) % step == 0) & ((idx % cols) % step == 0)
                # The seeds on a grid twice as coarse search the whole range; the others first
                # search a small window around their motion (see _coarse_search).
                first = ((idx // cols) % (2 * step) == 0) & ((idx % cols) % (2 * step) == 0)
                good = np.zeros(n, bool)

                def search(b, centre=None):
                    check()
                    return b, _coarse_search(img, params, top[b], left[b], init[b],
                                             None if centre is None else centre[b])

                def stage(seeds, centre=None):
                    for b, (cu, cv, peak, _, cdx, cdy) in _map(
                            pool, lambda b: search(b, centre), seeds, params.block):
                        start[b, 0], start[b, 1] = cu, cv
                        coarse[b, 0] = np.where(np.isfinite(cu), cdx, np.nan)
                        coarse[b, 1] = np.where(np.isfinite(cu), cdy, np.nan)
                        good[b] = peak >= params.ncc_min

                stage(idx[first])
                second = idx[seed & ~first]
                if second.size:
                    centre = np.full((n, 2), np.nan)
                    centre[second] = _predict(second, rows, cols, 2 * step, start[:, 0],
                                              start[:, 1], good)
                    stage(second, centre)
                report(15)
                others = idx[~seed]
                if others.size:
                    start[others] = _predict(others, rows, cols, step, start[:, 0],
                                             start[:, 1], good)
            tmin = params.texture_min * scale
            done = 0

            def measure(b):
                check()
                return b, _measure(img, params, top[b], left[b], init[b], start[b], coarse[b],
                                   tmin)

            # units of whole grid rows (each row's reference band is filtered once), of at
            # least `block` nodes
            units = _row_units(idx, cols, params.block)
            for b, (bu, bv, bn, bs, bst) in _map(pool, measure, units):
                u[b], v[b], ncc[b], sigma[b], status[b] = bu, bv, bn, bs, bst
                done += b.size
                report(15 + 84 * done / idx.size)
                check()
            if params.shape == "affine":
                affine = _affine_pass(img, params, pool, top, left, u, v, ncc, sigma, status,
                                      rows, cols, is_cancelled)
    extra = {"affine": affine} if params.shape == "affine" else {}
    apply_filters(u, v, status, (rows, cols), params)
    report(100)
    return DicResult(x=x.astype(np.float64), y=y.astype(np.float64), u=u, v=v, ncc=ncc,
                     sigma=sigma, status_code=status, shape=(rows, cols), params=params,
                     seconds=time.perf_counter() - t0, extra=extra)


def _row_units(idx: np.ndarray, cols: int, block: int) -> list:
    """``idx`` (sorted node indices) cut into runs of whole grid rows of ≥ ``block`` nodes."""
    row_of = idx // cols
    starts = np.flatnonzero(np.r_[True, np.diff(row_of) > 0])
    units, first, count = [], 0, 0
    for i, s in enumerate(starts):
        end = starts[i + 1] if i + 1 < starts.size else idx.size
        count += end - s
        if count >= block or end == idx.size:
            units.append(idx[first:end])
            first, count = end, 0
    return units


def _map(pool, fn, items, block: int | None = None):
    """``fn`` over ``items`` (a list of index arrays, or one array cut into ``block``-sized
    pieces) on the pool; yields the results as they complete, cancels the rest on error."""
    if block is not None:
        items = [items[i:i + block] for i in range(0, items.size, block)]
    futures = [pool.submit(fn, b) for b in items]
    try:
        for fut in as_completed(futures):
            yield fut.result()
    except BaseException:
        for f in futures:
            f.cancel()
        raise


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
        kmat, _ = img.reference(top[b], left[b], with_texture=False)
        pa, na, sa, oka = icgn_affine(kmat, img.coef, top[b], left[b], p.patch, p0,
                                      order=img.order, max_iter=p.max_iter, tol_px=p.tol_px,
                                      pad=img.pad)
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
    # The smoothing (the B-spline's own, σ² = (n + 1)/12, and any extra Gaussian) correlates
    # the residuals over ≈ 4πσ² px, so the patch holds that many times fewer independent
    # residuals than pixels: inflate the variance by it.
    s2 = (p.interp_order + 1) / 12.0 + _extra_sigma(p) ** 2
    return float(np.sqrt(max(1.0, 4.0 * np.pi * s2)))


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
    if params is None:
        params = DicParams()
    # Both photos (and the mask) are decoded at once, each in its own thread (OpenCV's
    # decoders release the GIL), straight into what the engine uses (8-bit grey as it is,
    # anything else float32 grey); each thread then makes what the engine derives from its
    # image alone.
    with ThreadPoolExecutor(max_workers=3) as pool:
        fut_ref = pool.submit(_load, ref_path, "reference", params, False)
        fut_dfm = pool.submit(_load, def_path, "deformed", params, True)
        fut_mask = pool.submit(read_image, mask_path, grey=False) if mask_path else None
        ref, scale, ref_mean, ref_prep = fut_ref.result()
        dfm, _, dfm_mean, dfm_prep = fut_dfm.result()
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
                       is_cancelled, t0, (ref_prep, dfm_prep))


def _load(path, name: str, params, deformed: bool):
    """Decode one photo: (grey, scale, mean, prepared) — ``prepared`` (the image,
    :func:`_prepare` of it) where the engine will use the image as it is, else None."""
    grey, scale = read_grey(path)
    mean = _mean(grey, name)
    as_given = (isinstance(params, DicParams) and params.similarity == "ncc"
                and _extra_sigma(params) == 0 and abs(mean) <= 1024 and grey.ndim == 2)
    return grey, scale, mean, (grey, _prepare(grey, params, deformed)) if as_given else None
