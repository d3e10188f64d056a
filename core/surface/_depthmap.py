"""Per-camera depth map: world XYZ, normal, range, θ and GSD of every pixel (paper §2.1, §2.2).

The depth map belongs to the *undistorted* image of a camera (pinhole ``K``, same size, DESIGN §3):
pixel ``(x, y) = (col, row)``, top-left pixel centre ``(0, 0)``. For every pixel it holds the
first visible surface along the pixel's ray.

Method
------
1. *Projection, streamed.* Each chunk of the surface is projected with the pinhole model; only the
   points inside the image are kept, as float32 pixel position and camera depth ``z`` (metres
   along the optical axis; float32 keeps 0.02 mm at 350 m).
2. *Z-buffer pyramid.* The points are sorted by pixel (one sort of packed 64-bit keys, pixel
   index and point number), which gives the nearest depth per pixel and makes every later
   per-point scatter or gather walk the pixel grid in order; then its min-pooled pyramid
   (cells of 2, 4, … 128 px).
3. *Local gap level.* In blocks of 32 px, the smallest pyramid level whose cells are ≥ 90 %
   occupied by points of the *front* surface (a cell whose nearest point is hidden two levels up
   does not count): ``2**level`` px is the typical gap between front points there. The sparsest
   level of the 3×3 neighbouring blocks is used, so a sparse ridge reaching into a block of
   dense slope keeps its own level.
4. *Visibility.* Level 0: a point is hidden when a point of the 3×3 neighbouring pixels is
   nearer by more than a surface seen at ``max_incidence_deg`` could explain over their largest
   possible distance (``d_max · z/f · tan θ_max``). Coarser levels, up to one beyond the local
   gap level: a point is hidden when such nearer points lie on two opposite sides of it (NE and
   SW, or NW and SE quadrants of ``2**level`` px) — inside the sparse front surface, not merely
   beside its outline. Background points never leak through the gaps of a sparse front.
5. *Splat and fill.* Visible points are splatted into their nearest pixel (mean depth, mean
   offset from the pixel centre; the nearest depth where they straddle a depth step). Gaps are
   closed per gap level by a morphological closing of about ``2**(level+1)`` px (it fills
   holes, never grows an outline); larger gaps stay "no data".
6. *Surface fit.* A least-squares plane of the *inverse* depth (exactly linear in ``(x, y)`` on
   a plane) in a window of ``max(9, 4 · 2**level + 1)`` px, with every sample at its true
   sub-pixel position, moves each pixel's depth to its centre and fills the gaps (first-order
   normalised convolution, box sums whose cost does not depend on the window). Where the window
   straddles a depth step, the front layer and the layer behind are fitted separately. The
   tangent vectors ``∂X/∂x``, ``∂X/∂y`` of the back-projected surface give the normal, θ (angle
   between the normal and the line of sight) and the GSD along the surface,
   ``sqrt((|∂X/∂x|² + |∂X/∂y|²) / 2)`` metres per pixel (it grows as 1/cos θ on oblique ground).
   Pixels where the window holds too few samples keep their depth but get no normal, θ or GSD
   (NaN).

World XYZ is ``C + z · Rᵀ K⁻¹ (x, y, 1)`` in float64: exact on the pixel's ray, and UTM-size
coordinates keep sub-millimetre precision.

Speed: the projection (by chunks), the five splat sums and the surface fit (blocks of
256 × 1024 px) run on two threads; numpy and OpenCV release the GIL there.
``metadata["timing_s"]`` and ``metadata["timing_cpu_s"]`` give the wall and CPU seconds of
each stage.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..camera import Camera
from ..errors import CancelledError, SurfaceError

__all__ = [
    "NO_DATA",
    "OCCLUDED",
    "OUTSIDE",
    "VALID",
    "VALID_CODES",
    "DepthMap",
    "build_depth_map",
]

#: Validity codes of :attr:`DepthMap.valid`.
NO_DATA = 0
VALID = 1
OCCLUDED = 2
OUTSIDE = 3
VALID_CODES = {
    NO_DATA: "no data (a gap in the scan too large to fill, or sky)",
    VALID: "valid",
    OCCLUDED: "occluded (the scan has points here, hidden behind a closer surface)",
    OUTSIDE: "outside the scan (beyond the outline of the projected scan)",
}


@dataclass
class DepthMap:
    """The depth map of one camera and one surface epoch.

    Attributes
    ----------
    camera : Camera
        The camera; the map is for its undistorted image (pinhole ``K``, ``width × height``).
    depth : ndarray, shape (H, W), float64
        Depth along the optical axis (camera z), metres; NaN where not valid.
    normal : ndarray, shape (H, W, 3), float32
        Unit surface normal in world axes ``(E, N, Up)``, pointing towards the camera.
    range_m : ndarray, shape (H, W), float32
        Distance from the camera centre, metres.
    theta_deg : ndarray, shape (H, W), float32
        Angle between the surface normal and the line of sight, degrees (0 = frontal).
    gsd_m : ndarray, shape (H, W), float32
        Ground sampling distance along the surface, metres per pixel (θ included).
    valid : ndarray, shape (H, W), uint8
        Validity code per pixel: :data:`VALID`, :data:`NO_DATA`, :data:`OCCLUDED`,
        :data:`OUTSIDE`.
    crs : str or None
        CRS of the world coordinates.
    metadata : dict
        Parameters and statistics of the construction, surface identity, validity date.
    """

    camera: Camera
    depth: np.ndarray
    normal: np.ndarray
    range_m: np.ndarray
    theta_deg: np.ndarray
    gsd_m: np.ndarray
    valid: np.ndarray
    crs: str | None = None
    metadata: dict = field(default_factory=dict)

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)`` in pixels."""
        return self.depth.shape

    def rays_cam(self, x, y) -> np.ndarray:
        """Camera-frame vectors ``K⁻¹ (x, y, 1)`` (z = 1) for pixels of the undistorted image."""
        K = self.camera.K
        fx, fy, cx, cy, s = K[0, 0], K[1, 1], K[0, 2], K[1, 2], K[0, 1]
        y = np.asarray(y, dtype=np.float64)
        # Unmeasured nodes arrive as non-finite pixels (0 · inf for a zero skew): their rays are
        # NaN and the caller gives them a status; that is not a numerical error.
        with np.errstate(invalid="ignore"):
            yn = (y - cy) / fy
            xn = (np.asarray(x, dtype=np.float64) - cx - s * yn) / fx
        return np.stack([xn, yn, np.ones_like(xn)], axis=-1)

    def xyz_at_depth(self, x, y, depth) -> np.ndarray:
        """World XYZ (float64, ``(..., 3)``) of pixels ``(x, y)`` at camera depths ``depth``."""
        m = self.rays_cam(x, y) * np.asarray(depth, dtype=np.float64)[..., None]
        return m @ self.camera.R + self.camera.centre

    @property
    def xyz(self) -> np.ndarray:
        """World XYZ of every pixel, ``(H, W, 3)`` float64, NaN where not valid."""
        h, w = self.shape
        yy, xx = np.mgrid[0:h, 0:w]
        return self.xyz_at_depth(xx, yy, self.depth)

    def sample_depth(self, x, y) -> np.ndarray:
        """Bilinear depth at sub-pixel positions; NaN unless the 4 neighbours are valid."""
        return _bilinear(self.depth, x, y)

    def sample_xyz(self, x, y) -> np.ndarray:
        """World XYZ ``(N, 3)`` at sub-pixel positions ``(x, y)`` (bilinear in the depth map).

        The depth is interpolated and the point put on the ray of ``(x, y)``: the bilinear
        interpolation of the XYZ map, without its flattening of the ray geometry.
        """
        x = np.atleast_1d(np.asarray(x, dtype=np.float64))
        y = np.atleast_1d(np.asarray(y, dtype=np.float64))
        return self.xyz_at_depth(x, y, self.sample_depth(x, y))

    def sample(self, name: str, x, y) -> np.ndarray:
        """Bilinear value of a scalar band (``"theta_deg"``, ``"gsd_m"``, ``"range_m"``);
        NaN unless the 4 neighbours are valid."""
        return _bilinear(getattr(self, name), x, y, valid=self.valid)

    def sample_normal(self, x, y) -> np.ndarray:
        """Bilinear normal ``(N, 3)`` (not renormalised); NaN unless the 4 neighbours are
        valid."""
        return np.stack([_bilinear(self.normal[..., k], x, y, valid=self.valid)
                         for k in range(3)], axis=-1)

    def fraction_valid(self) -> float:
        return float(np.mean(self.valid == VALID))


def _bilinear(a: np.ndarray, x, y, valid: np.ndarray | None = None) -> np.ndarray:
    """Bilinear ``a`` at ``(x, y)``; NaN outside, where a neighbour is NaN, or (with ``valid``)
    where a neighbour's code is not :data:`VALID` — the same as masking ``a`` first, but only
    the four neighbours of each point are read (a memory-mapped map stays on disk)."""
    x = np.atleast_1d(np.asarray(x, dtype=np.float64))
    y = np.atleast_1d(np.asarray(y, dtype=np.float64))
    h, w = a.shape
    out = np.full(x.shape, np.nan)
    ok = np.isfinite(x) & np.isfinite(y) & (x >= 0) & (y >= 0) & (x <= w - 1) & (y <= h - 1)
    xo, yo = x[ok], y[ok]
    x0 = np.minimum(np.floor(xo).astype(np.int64), w - 2 if w > 1 else 0)
    y0 = np.minimum(np.floor(yo).astype(np.int64), h - 2 if h > 1 else 0)
    fx, fy = xo - x0, yo - y0
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    v = ((a[y0, x0] * (1 - fx) + a[y0, x1] * fx) * (1 - fy)
         + (a[y1, x0] * (1 - fx) + a[y1, x1] * fx) * fy)
    if valid is not None:
        bad = ((valid[y0, x0] != VALID) | (valid[y0, x1] != VALID)
               | (valid[y1, x0] != VALID) | (valid[y1, x1] != VALID))
        v = np.where(bad, np.nan, v)
    out[ok] = v
    return out


# ---------------------------------------------------------------------------------- building
def _project_stream(camera: Camera, surface, is_cancelled):
    """Project the surface chunk by chunk → float32 (x, y, z) of points inside the image.

    Chunks are projected by two threads while the next ones are read (at most two chunks in
    flight, so the memory stays bounded); ``surface.iter_points`` must yield a new array for
    each chunk (all the surfaces here do).
    """
    from concurrent.futures import ThreadPoolExecutor

    C, R, K = camera.centre, camera.R, camera.K
    fx, fy, cx, cy, s = K[0, 0], K[1, 1], K[0, 2], K[1, 2], K[0, 1]
    w, h = camera.width, camera.height

    def project(chunk):
        d0, d1, d2 = chunk[:, 0] - C[0], chunk[:, 1] - C[1], chunk[:, 2] - C[2]
        z = R[2, 0] * d0 + R[2, 1] * d1 + R[2, 2] * d2
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / np.where(z > 1e-6, z, np.nan)
            yn = (R[1, 0] * d0 + R[1, 1] * d1 + R[1, 2] * d2) * inv
            xn = (R[0, 0] * d0 + R[0, 1] * d1 + R[0, 2] * d2) * inv
            px = fx * xn + s * yn + cx
            py = fy * yn + cy
            inside = (px >= -0.5) & (px < w - 0.5) & (py >= -0.5) & (py < h - 0.5)
        del d0, d1, d2, inv, xn, yn
        return (px[inside].astype(np.float32), py[inside].astype(np.float32),
                z[inside].astype(np.float32))

    parts, pending = [], []
    total = 0
    with ThreadPoolExecutor(max_workers=min(_THREADS, os.cpu_count() or 1)) as pool:
        for chunk in surface.iter_points(is_cancelled=is_cancelled):
            if is_cancelled is not None and is_cancelled():
                raise CancelledError("depth map cancelled")
            total += len(chunk)
            if not len(chunk):
                continue
            if len(pending) >= _THREADS:
                parts.append(pending.pop(0).result())
            pending.append(pool.submit(project, chunk))
        parts.extend(p.result() for p in pending)
    if not parts:
        return total, np.empty(0, np.float32), np.empty(0, np.float32), np.empty(0, np.float32)
    return (total, np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]))


def _nearest_depth(idx: np.ndarray, z: np.ndarray, n: int) -> np.ndarray:
    """Minimum of ``z`` per pixel index (inf where empty) with one sort of packed keys.

    Positive float32 values order like their bit patterns, so ``idx << 32 | bits(z)`` sorts by
    pixel, then by depth.
    """
    key = (idx.astype(np.uint64) << np.uint64(32)) | z.view(np.uint32).astype(np.uint64)
    key.sort()
    pix = (key >> np.uint64(32)).astype(np.int64)
    first = np.empty(len(key), dtype=bool)
    first[:1] = True
    np.not_equal(pix[1:], pix[:-1], out=first[1:])
    out = np.full(n, np.inf, dtype=np.float32)
    bits = (key[first] & np.uint64(0xFFFFFFFF)).astype(np.uint32)
    out[pix[first]] = bits.view(np.float32)
    return out


def _sort_by_pixel(idx: np.ndarray, z: np.ndarray, n: int):
    """Sort the points by pixel index with one sort of packed ``(pixel, point number)`` keys.

    Returns ``(sorted idx, order, nearest)``: the permutation ``order`` (``None`` when the keys
    do not fit in 64 bits; then ``idx`` is returned as is) and the nearest depth per pixel,
    float32 ``(n,)``, inf where empty.
    """
    m = len(idx)
    pbits = max(1, int(m - 1).bit_length())
    if m == 0 or pbits + int(n - 1).bit_length() > 64:
        return idx, None, _nearest_depth(idx, z, n)
    key = idx.astype(np.uint64)
    key <<= np.uint64(pbits)
    key |= np.arange(m, dtype=np.uint64)
    key.sort()
    order = (key & np.uint64((1 << pbits) - 1)).astype(np.intp)
    key >>= np.uint64(pbits)
    idx = key.view(np.int64)
    zs = z[order]
    first = np.empty(m, dtype=bool)
    first[0] = True
    np.not_equal(idx[1:], idx[:-1], out=first[1:])
    starts = np.flatnonzero(first)
    out = np.full(n, np.inf, dtype=np.float32)
    out[idx[starts]] = np.minimum.reduceat(zs, starts)
    return idx, order, out


def _min_pool(a: np.ndarray) -> np.ndarray:
    h, w = a.shape
    h2, w2 = (h + 1) // 2, (w + 1) // 2
    if h % 2 or w % 2:
        p = np.full((2 * h2, 2 * w2), np.inf, dtype=a.dtype)
        p[:h, :w] = a
        a = p
    return np.minimum(np.minimum(a[0::2, 0::2], a[0::2, 1::2]),
                      np.minimum(a[1::2, 0::2], a[1::2, 1::2]))


def _erode3(a: np.ndarray) -> np.ndarray:
    import cv2

    return cv2.erode(a, np.ones((3, 3), np.uint8), borderType=cv2.BORDER_CONSTANT,
                     borderValue=np.inf)


#: Coarsest pyramid level (cells of 2**MAX_LEVEL px): sparser point layers are not closed.
MAX_LEVEL = 5
#: Side (px) of the blocks in which the gap between projected points is measured.
TILE = 32
#: Threads for the strips of the surface fit.
_THREADS = 2


def _tile_gap_levels(pyramid: list, f: float, tan_max: float, tile: int = TILE) -> np.ndarray:
    """Gap level of the front surface in every ``tile × tile`` block.

    The level is the smallest pyramid level whose cells are ≥ 90 % occupied by points of the
    *front* surface — a cell whose nearest point is hidden by a nearer point two levels up does
    not count, so a sparse ridge is not made to look dense by the background seen through its
    gaps. ``2**level`` px is then the typical gap between front points there. Only cells well
    inside the scan count (their parent and its 8 neighbours hold points), so the outline of the
    scan and the sky do not look like gaps. ``pyramid`` must reach level ``MAX_LEVEL + 2``.
    """
    import cv2

    h, w = pyramid[0].shape
    th, tw = -(-h // tile), -(-w // tile)
    result = np.full((th, tw), -1, np.int16)
    for lev in range(MAX_LEVEL + 1):
        if tile >> lev == 0:
            break
        cells = tile >> lev
        zl = pyramid[lev]
        z2 = _erode3(pyramid[lev + 2])
        hider = np.repeat(np.repeat(z2, 4, 0), 4, 1)[: zl.shape[0], : zl.shape[1]]
        d_max = (1.5 * 2 ** (lev + 2) + 0.5) * math.sqrt(2.0)
        with np.errstate(invalid="ignore"):
            occ = np.isfinite(zl) & ~((zl - hider) > d_max * zl / f * tan_max)
        any1 = np.isfinite(pyramid[lev + 1])
        parent = cv2.erode(any1.astype(np.uint8), np.ones((3, 3), np.uint8),
                           borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
        inside = np.repeat(np.repeat(parent, 2, 0), 2, 1)[: zl.shape[0], : zl.shape[1]]
        pad_h, pad_w = th * cells, tw * cells
        ins = np.zeros((pad_h, pad_w), bool)
        oc = np.zeros((pad_h, pad_w), bool)
        ins[: zl.shape[0], : zl.shape[1]] = inside[:pad_h, :pad_w]
        oc[: zl.shape[0], : zl.shape[1]] = (inside & occ)[:pad_h, :pad_w]
        n_in = ins.reshape(th, cells, tw, cells).sum(axis=(1, 3))
        n_occ = oc.reshape(th, cells, tw, cells).sum(axis=(1, 3))
        hit = (result < 0) & (n_in > 0) & (n_occ >= 0.9 * n_in)
        result[hit] = lev
    result[result < 0] = 0
    return result.astype(np.int8)


def _pull_push_fill(depth: np.ndarray, have: np.ndarray, fill: np.ndarray, levels: int,
                    f: float, tan_max: float) -> np.ndarray:
    """Fill ``fill & ~have`` pixels of ``depth`` from a pyramid that prefers the front layer."""
    import cv2

    pyr_d, pyr_w = [np.where(have, depth, np.inf)], [have.astype(np.float32)]
    for lev in range(1, levels + 1):
        d, w = pyr_d[-1], pyr_w[-1]
        h, wd = d.shape
        h2, w2 = (h + 1) // 2, (wd + 1) // 2
        dp = np.full((2 * h2, 2 * w2), np.inf)
        wp = np.zeros((2 * h2, 2 * w2), np.float32)
        dp[:h, :wd], wp[:h, :wd] = d, w
        # the four pixels of each 2 × 2 cell (strided views: faster than reductions on axes)
        ds = (dp[0::2, 0::2], dp[0::2, 1::2], dp[1::2, 0::2], dp[1::2, 1::2])
        ws = (wp[0::2, 0::2], wp[0::2, 1::2], wp[1::2, 0::2], wp[1::2, 1::2])
        dmin = np.minimum(np.minimum(ds[0], ds[1]), np.minimum(ds[2], ds[3]))
        tol = (2.0 ** lev) * math.sqrt(2.0) * dmin / f * tan_max
        lim = dmin + tol
        ww = np.zeros((h2, w2), np.float32)
        dsum = np.zeros((h2, w2))
        with np.errstate(invalid="ignore"):
            for dk, wk in zip(ds, ws):
                front = (wk > 0) & (dk <= lim)
                np.add(ww, wk, out=ww, where=front)
                np.add(dsum, dk * wk, out=dsum, where=front)
        with np.errstate(invalid="ignore", divide="ignore"):
            dd = dsum / ww
        del ds, ws, dmin, tol, lim, dsum, dp, wp
        dd[ww == 0] = np.inf
        pyr_d.append(dd)
        pyr_w.append(np.minimum(ww, 1.0).astype(np.float32))
    # push: fill the holes of each level from the next coarser one
    for lev in range(levels, 0, -1):
        coarse_d, coarse_w = pyr_d[lev], pyr_w[lev]
        fine_d = pyr_d[lev - 1]
        h, wd = fine_d.shape
        cd = np.where(coarse_w > 0, coarse_d, 0.0)
        num = cv2.resize(cd * coarse_w, (coarse_d.shape[1] * 2, coarse_d.shape[0] * 2),
                         interpolation=cv2.INTER_LINEAR)[:h, :wd]
        den = cv2.resize(coarse_w, (coarse_d.shape[1] * 2, coarse_d.shape[0] * 2),
                         interpolation=cv2.INTER_LINEAR)[:h, :wd]
        near = np.repeat(np.repeat(coarse_d, 2, 0), 2, 1)[:h, :wd]
        # where the 2×2 coarse neighbours straddle a depth step, take the nearest cell, not a
        # blend that would invent a surface between the front and the back
        cmin = _erode3(np.where(coarse_w > 0, coarse_d, np.inf).astype(np.float32))
        cmax = cv2.dilate(np.where(coarse_w > 0, coarse_d, -np.inf).astype(np.float32),
                          np.ones((3, 3), np.uint8))
        step = (cmax - cmin) > (2.0 ** lev) * 2 * cmin / f * tan_max
        step = np.repeat(np.repeat(step, 2, 0), 2, 1)[:h, :wd]
        with np.errstate(invalid="ignore", divide="ignore"):
            up = np.where(step, near, num / den)
        hole = ~np.isfinite(fine_d) & np.isfinite(up) & (den > 0)
        np.copyto(fine_d, up, where=hole)
        np.copyto(pyr_w[lev - 1], 1.0, where=hole)
    out = pyr_d[0]
    out = np.where(fill & np.isfinite(out), out, np.nan)
    return out


#: Moments of the local plane fit, in the channel order of :func:`_local_planes`.
_N_MOMENTS = 9


def _local_planes(qr, X, Y, sel, rr, cc, px, py, window, min_support):
    """Weighted LS plane ``q = a + b·(X − x) + c·(Y − y)`` around the pixels ``(rr, cc)``.

    Samples are the pixels where ``sel`` is true, at their true sub-pixel positions ``(X, Y)``
    (px, relative to a local origin near the block centre, so the moments keep their
    precision), with values ``qr``. The 9 moments are float64 box sums (running sums: the
    cost does not depend on the window), read at the needed pixels
    ``(rr, cc)`` (rows, columns of ``qr``) and centred there in float64 on the positions
    ``(px, py)`` (same frame as ``X``, ``Y``). Returns 1-D ``(a, b, c, ok)`` for those pixels:
    the plane at the pixel centre, its gradient per pixel, and where the window holds enough
    samples for a well-posed fit.
    """
    import cv2

    h, w = qr.shape
    # moment planes, each contiguous (writing channels of one interleaved image is slower)
    m = np.empty((_N_MOMENTS, h, w))
    s = m[0]
    s[...] = sel
    np.multiply(s, X, out=m[1])
    np.multiply(s, Y, out=m[2])
    np.multiply(m[1], X, out=m[3])
    np.multiply(m[2], Y, out=m[4])
    np.multiply(m[1], Y, out=m[5])
    np.multiply(s, qr, out=m[6])
    np.multiply(m[1], qr, out=m[7])
    np.multiply(m[2], qr, out=m[8])
    box = np.empty_like(m[0])
    idx = rr * w + cc
    S = np.empty((_N_MOMENTS, len(idx)))
    for j in range(_N_MOMENTS):
        cv2.boxFilter(m[j], cv2.CV_64F, (window, window), dst=box, normalize=False,
                      borderType=cv2.BORDER_CONSTANT)
        np.take(box.reshape(-1), idx, out=S[j])
    del m, s, box
    S0, SX, SY, SXX, SYY, SXY, SQ, SXQ, SYQ = S
    Sx = SX - px * S0
    Sy = SY - py * S0
    Sxx = SXX - 2 * px * SX + px * px * S0
    Syy = SYY - 2 * py * SY + py * py * S0
    Sxy = SXY - px * SY - py * SX + px * py * S0
    Sxz = SXQ - px * SQ
    Syz = SYQ - py * SQ
    Sz = SQ
    # Cramer's rule on [S0 Sx Sy; Sx Sxx Sxy; Sy Sxy Syy] [a b c]ᵀ = [Sz Sxz Syz]ᵀ
    m00 = Sxx * Syy - Sxy * Sxy
    m01 = Sx * Syy - Sxy * Sy
    m02 = Sx * Sxy - Sxx * Sy
    det = S0 * m00 - Sx * m01 + Sy * m02
    ok = (S0 >= min_support) & (det > 1e-6 * np.maximum(S0, 1.0) * (window * window / 12.0) ** 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = (Sz * m00 - Sx * (Sxz * Syy - Sxy * Syz) + Sy * (Sxz * Sxy - Sxx * Syz)) / det
        b = (S0 * (Sxz * Syy - Sxy * Syz) - Sz * m01 + Sy * (Sx * Syz - Sxz * Sy)) / det
        c = (S0 * (Sxx * Syz - Sxz * Sxy) - Sx * (Sx * Syz - Sxz * Sy) + Sz * m02) / det
    return a, b, c, ok


def _tangent_geometry(depth, zx, zy, ok, K, R, r0, c0=0):
    """World normal, θ (deg), GSD (m/px), range (m) from depth and its pixel gradient.

    ``depth`` is the block of rows ``r0 …`` and columns ``c0 …`` of the map; the normal, θ and
    GSD are computed where ``ok`` (NaN elsewhere), the range wherever the depth is known.
    ``X_cam = z · m`` with ``m = (xn, yn, 1)``: ``∂X/∂x = z_x m + z ∂m/∂x`` with
    ``∂m/∂x = (1/fx, 0, 0)`` and ``∂m/∂y = (−s/(fx fy), 1/fy, 0)``.
    """
    h, w = depth.shape
    fx, fy, cx, cy, s = K[0, 0], K[1, 1], K[0, 2], K[1, 2], K[0, 1]
    yn = ((np.arange(r0, r0 + h, dtype=np.float64) - cy) / fy)[:, None]
    xn = (np.arange(c0, c0 + w, dtype=np.float64)[None, :] - cx - s * yn) / fx
    mnorm = np.sqrt(xn * xn + yn * yn + 1.0)
    rng = (depth * mnorm).astype(np.float32)
    normal = np.full((h, w, 3), np.nan, np.float32)
    theta = np.full((h, w), np.nan, np.float32)
    gsd = np.full((h, w), np.nan, np.float32)
    # only the pixels that have a gradient (1-D arrays of them)
    flat = np.flatnonzero(ok)
    if not len(flat):
        return normal, theta, gsd, rng
    yn = np.broadcast_to(yn, (h, w)).reshape(-1)[flat]
    xn = xn.reshape(-1)[flat]
    mnorm = mnorm.reshape(-1)[flat]
    depth, zx, zy = depth.reshape(-1)[flat], zx.reshape(-1)[flat], zy.reshape(-1)[flat]
    txx, txy, txz = zx * xn + depth / fx, zx * yn, zx
    tyx, tyy, tyz = zy * xn - depth * s / (fx * fy), zy * yn + depth / fy, zy
    nx = txy * tyz - txz * tyy
    ny = txz * tyx - txx * tyz
    nz = txx * tyy - txy * tyx
    with np.errstate(invalid="ignore", divide="ignore"):
        nn = np.sqrt(nx * nx + ny * ny + nz * nz)
        cos_t = -(nx * xn + ny * yn + nz) / (nn * mnorm)  # line of sight: surface → camera
        scale = np.where(cos_t < 0, -1.0, 1.0) / nn
        theta.reshape(-1)[flat] = np.degrees(np.arccos(np.clip(np.abs(cos_t), 0.0, 1.0)))
        gsd.reshape(-1)[flat] = np.sqrt(
            (txx * txx + txy * txy + txz * txz + tyx * tyx + tyy * tyy + tyz * tyz) / 2.0)
    nx, ny, nz = nx * scale, ny * scale, nz * scale
    nflat = normal.reshape(-1, 3)
    for j in range(3):  # world = Rᵀ · camera
        nflat[flat, j] = R[0, j] * nx + R[1, j] * ny + R[2, j] * nz
    return normal, theta, gsd, rng


def _surface_fit(zbar, dx, dy, have, fallback, fill, K, R, windows, f, tan_max,
                 block_rows=256, block_cols=1024):
    """Depth at pixel centres and the surface geometry, block by block.

    ``windows`` maps a fit window (px, odd) to ``(mask of the pixels that use it, gap
    level)``. Data pixels keep their splatted depth moved to the pixel centre with the local
    gradient; gaps get the local plane (first-order normalised convolution). Where the window
    straddles a depth step, the front layer and the layer behind it are fitted separately, so
    that a silhouette never blends two surfaces. The fitted quantity is the inverse depth: it
    is exactly linear in ``(x, y)`` on a plane, so even one-sided windows at the edges of the
    scan have no bias.

    The map is cut into blocks of ``block_rows × block_cols`` px, processed by two threads
    (numpy and OpenCV release the GIL). In each block, each window that some of its pixels
    use is fitted on the block plus that window's half-width only.
    """
    import cv2

    h, w = zbar.shape
    depth = np.full((h, w), np.nan)
    normal = np.full((h, w, 3), np.nan, np.float32)
    theta = np.full((h, w), np.nan, np.float32)
    gsd = np.full((h, w), np.nan, np.float32)
    rng = np.full((h, w), np.nan, np.float32)
    zinf = np.where(have, zbar, np.inf).astype(np.float32)
    layers_by_window = {}
    for window, (users, _level) in windows.items():
        # front layer: samples near the nearest depth within ± window px. Only needed within
        # the reach of the fit (users ± window // 2); the erosion reads ± window beyond that,
        # so it runs on that region only (it is exact there; elsewhere the layer is not used)
        front_data = have.copy()
        front_fill = fill & ~have
        rows = np.flatnonzero(users.any(axis=1))
        if len(rows):
            cols = np.flatnonzero(users.any(axis=0))
            reach = window // 2 + 1
            oy0, oy1 = max(0, rows[0] - reach), min(h, rows[-1] + reach + 1)
            ox0, ox1 = max(0, cols[0] - reach), min(w, cols[-1] + reach + 1)
            iy0, iy1 = max(0, oy0 - window), min(h, oy1 + window)
            ix0, ix1 = max(0, ox0 - window), min(w, ox1 + window)
            k2 = 2 * window + 1
            zmin = cv2.erode(zinf[iy0:iy1, ix0:ix1],
                             cv2.getStructuringElement(cv2.MORPH_RECT, (k2, k2)),
                             borderType=cv2.BORDER_CONSTANT, borderValue=np.inf)
            zmin = zmin[oy0 - iy0:oy1 - iy0, ox0 - ix0:ox1 - ix0]
            tol = window * math.sqrt(2.0) * zmin / f * tan_max
            o = (slice(oy0, oy1), slice(ox0, ox1))
            front_data[o] = have[o] & (zbar[o] <= zmin + tol)
            fb = fallback[o]
            with np.errstate(invalid="ignore"):
                front_fill[o] = fill[o] & ~have[o] & np.isfinite(fb) & (fb <= zmin + tol)
            del zmin, tol, fb
        layers_by_window[window] = (front_data, front_fill)
    del zinf

    def block(origin):
        r0, c0 = origin
        r1, c1 = min(h, r0 + block_rows), min(w, c0 + block_cols)
        o = (slice(r0, r1), slice(c0, c1))
        if not fill[o].any():
            return
        present = [win for win, (users, _lev) in windows.items() if users[o].any()]
        r = max(present) // 2 if present else 0
        a0, a1 = max(0, r0 - r), min(h, r1 + r)
        b0, b1 = max(0, c0 - r), min(w, c1 + r)
        hv_h = have[a0:a1, b0:b1]
        with np.errstate(divide="ignore"):
            qh = 1.0 / zbar[a0:a1, b0:b1]
        qref = float(np.median(qh[hv_h])) if hv_h.any() else 0.0
        qr = np.where(hv_h, qh - qref, 0.0)
        del qh
        # sample positions relative to the block centre (xo, yo), px
        xo, yo = 0.5 * (c0 + c1), 0.5 * (r0 + r1)
        X = np.where(hv_h, dx[a0:a1, b0:b1], 0.0) + (np.arange(b0, b1) - xo)[None, :]
        Y = np.where(hv_h, dy[a0:a1, b0:b1], 0.0) + (np.arange(a0, a1) - yo)[:, None]
        oh, ow = r1 - r0, c1 - c0
        qx = np.full((oh, ow), np.nan)
        qy = np.full((oh, ow), np.nan)
        qs = np.full((oh, ow), np.nan)
        okk = np.zeros((oh, ow), bool)
        hv, fl = have[o], fill[o]
        for window in present:
            users, level = windows[window]
            users_o = users[o]
            front_data, front_fill = layers_by_window[window]
            hw = window // 2
            # the block plus this window's half-width (inside the block with halo r)
            wa0, wa1 = max(a0, r0 - hw), min(a1, r1 + hw)
            wb0, wb1 = max(b0, c0 - hw), min(b1, c1 + hw)
            glob = (slice(wa0, wa1), slice(wb0, wb1))
            fd_o, ff_o = front_data[o], front_fill[o]
            sel_front = front_data[glob]
            layers = [(sel_front, fd_o | ff_o)]
            back = have[glob] & ~sel_front
            if back.any():
                layers.append((back, (hv & ~fd_o) | (fl & ~hv & ~ff_o)))
            # enough samples for a well-posed plane: 30 % of the points a window of this gap
            # level holds (about one per 2**level × 2**level px), and never fewer than 8
            min_support = max(8.0, 0.3 * (window / 2 ** level) ** 2)
            for sel, wanted in layers:
                rr, cc = np.nonzero(wanted & users_o & ~okk)
                if not len(rr):
                    continue
                # fit only on the bounding box of these pixels ± the window's half-width
                y0, y1 = max(wa0, r0 + rr.min() - hw), min(wa1, r0 + rr.max() + hw + 1)
                x0, x1 = max(wb0, c0 + cc.min() - hw), min(wb1, c0 + cc.max() + hw + 1)
                fit = (slice(y0 - a0, y1 - a0), slice(x0 - b0, x1 - b0))
                a, b, c, ok = _local_planes(
                    qr[fit], X[fit], Y[fit], sel[y0 - wa0:y1 - wa0, x0 - wb0:x1 - wb0],
                    rr + (r0 - y0), cc + (c0 - x0), cc + (c0 - xo), rr + (r0 - yo), window,
                    min_support)
                rr, cc = rr[ok], cc[ok]
                qx[rr, cc], qy[rr, cc], qs[rr, cc] = b[ok], c[ok], a[ok] + qref
                okk[rr, cc] = True
        zb = zbar[o]
        d = np.where(hv, zb, np.nan)
        corr = hv & okk
        with np.errstate(invalid="ignore", divide="ignore"):
            d[corr] = (1.0 / (1.0 / zb - qx * dx[o] - qy * dy[o]))[corr]
            gap = fl & ~hv
            d[gap & okk] = 1.0 / qs[gap & okk]
            d[gap & ~okk] = fallback[o][gap & ~okk]
            d[~(d > 0)] = np.nan
            zx = -qx * d * d
            zy = -qy * d * d
        depth[o] = d
        n, th, g, rg = _tangent_geometry(d, zx, zy, okk & np.isfinite(d), K, R, r0, c0)
        normal[o], theta[o], gsd[o], rng[o] = n, th, g, rg

    # blocks are independent (disjoint output pixels); numpy and OpenCV release the GIL
    from concurrent.futures import ThreadPoolExecutor

    origins = [(r0, c0) for r0 in range(0, h, block_rows) for c0 in range(0, w, block_cols)]
    with ThreadPoolExecutor(max_workers=min(_THREADS, os.cpu_count() or 1)) as pool:
        list(pool.map(block, origins))
    return depth, normal, theta, gsd, rng


def build_depth_map(
    camera: Camera,
    surface,
    *,
    max_gap_px: float | None = None,
    normal_window_px: int | None = None,
    max_incidence_deg: float = 75.0,
    progress: Callable[[float], None] | None = None,
    is_cancelled: Callable[[], bool] | None = None,
) -> DepthMap:
    """Build the depth map of ``camera``'s undistorted image on a surface.

    Parameters
    ----------
    camera : Camera
        Calibrated camera (world→camera pose, ``K``, image size). Its distortion is ignored:
        the map is for the undistorted image (same ``K`` and size).
    surface : LasSurface, DemSurface, PointSurface or ndarray (N, 3)
        The reference surface, world coordinates in the camera's CRS, metres. An array is
        wrapped in a :class:`PointSurface`.
    max_gap_px : float, optional
        Caps the closing (gap filling) kernel, pixels. Default: per block, about twice the
        measured gap between the projected points of the front surface.
    normal_window_px : int, optional
        Side (pixels, odd) of the window of the local plane fit, for every block. Default: per
        block, ``max(9, 4 · gap + 1)``.
    max_incidence_deg : float
        Surfaces seen at incidence angles up to this value never count as occluding themselves;
        a closer point hides another only if the depth step is larger than such a surface could
        make. Pixels seen more obliquely than this may be flagged occluded.
    progress : callable, optional
        ``progress(percent)``, 0–100.
    is_cancelled : callable, optional
        Returns True to stop (raises :class:`CancelledError`).

    Returns
    -------
    DepthMap

    Raises
    ------
    SurfaceError
        If the camera sees none of the surface's points, or a CRS mismatch.
    """
    import cv2

    from ._points import PointSurface

    if isinstance(surface, np.ndarray):
        surface = PointSurface(surface, crs=camera.crs)
    s_crs = getattr(surface, "crs", None)
    if camera.crs and s_crs:
        from ._las import crs_label, same_crs

        if not same_crs(camera.crs, s_crs):
            raise SurfaceError(
                f"camera {camera.label!r} is in {crs_label(camera.crs)!r} but the surface "
                f"{surface.source} is in {crs_label(s_crs)!r}: reproject the surface or fix the "
                "camera CRS"
            )
    if not 0 < max_incidence_deg < 90:
        raise ValueError("max_incidence_deg must be in (0, 90)")
    report = progress or (lambda p: None)
    h, w = camera.height, camera.width
    npix = h * w
    f = float(np.sqrt(camera.K[0, 0] * camera.K[1, 1]))
    tan_max = math.tan(math.radians(max_incidence_deg))

    timing, timing_cpu = {"start": time.perf_counter()}, {"start": time.process_time()}
    total, px, py, pz = _project_stream(camera, surface, is_cancelled)
    report(30)
    timing['project'], timing_cpu['project'] = time.perf_counter(), time.process_time()
    if len(pz) == 0:
        raise SurfaceError(
            f"camera {camera.label!r} sees none of the {total} points of {surface.source}: "
            "check the camera pose (centre, rotation), the CRS of camera and surface, and that "
            "the scan covers the camera's view"
        )
    row = np.rint(py).astype(np.int32)
    np.clip(row, 0, h - 1, out=row)
    col = np.rint(px).astype(np.int32)
    np.clip(col, 0, w - 1, out=col)
    idx0 = row.astype(np.int64) * w + col
    del row, col
    idx0, order, nearest = _sort_by_pixel(idx0, pz, npix)
    if order is not None:
        # points in pixel order: every later per-point scatter and gather into the pixel grid
        # then walks it row by row instead of at random (several times faster: cache); the
        # result does not depend on the order of the points
        px, py, pz = px[order], py[order], pz[order]
        del order
    row = (idx0 // w).astype(np.int32)
    col = (idx0 - row.astype(np.int64) * w).astype(np.int32)

    count0 = np.bincount(idx0, minlength=npix).reshape(h, w)
    pyramid = [nearest.reshape(h, w)]
    del nearest
    for _ in range(MAX_LEVEL + 2):
        pyramid.append(_min_pool(pyramid[-1]))
    if is_cancelled is not None and is_cancelled():
        raise CancelledError("depth map cancelled")
    # local gap level (tiles of TILE px): a point of level c stands for a disc of ~2**c px
    tile_level = _tile_gap_levels(pyramid, f, tan_max)
    # a sparse surface that reaches into a tile dominated by a denser one keeps its own level:
    # occlusion and gap closing use the sparsest level of the 3×3 neighbouring tiles
    tile_near = cv2.dilate(tile_level.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(np.int8)
    cls = tile_near[row // TILE, col // TILE]
    report(40)
    timing['zbuffer'], timing_cpu['zbuffer'] = time.perf_counter(), time.process_time()

    # visibility: level 0 against every point, coarser levels against the sparse points only
    z_front = _erode3(pyramid[0]).ravel()
    d0 = 2.0 * math.sqrt(2.0)
    occluded = (pz - z_front[idx0]) > d0 * pz / f * tan_max
    for lev in range(1, MAX_LEVEL + 1):
        # up to one level beyond the measured gap (no empty quadrants); blocks of gap level 0
        # (≥ 90 % of pixels hold a front point) are served by the 3×3 test of level 0
        sel = cls >= max(lev - 1, 1)
        if not sel.any():
            break
        # occluders on the grid one level finer (the nearest point of every cell: the z-buffer
        # pyramid); a point is hidden only when nearer points lie on two opposite sides of it
        # (NE and SW, or NW and SE quadrants of 2**lev px): inside the sparse front surface,
        # not merely beside its outline
        g = lev - 1
        hg, wg = pyramid[g].shape
        buf = np.full((hg + 2, wg + 2), np.inf, np.float32)
        buf[1:-1, 1:-1] = pyramid[g]
        q_nw = np.minimum(np.minimum(buf[:-1, :-1], buf[:-1, 1:]),
                          np.minimum(buf[1:, :-1], buf[1:, 1:]))  # block with (i, j) at SE
        # the quadrant blocks of cell (i, j): NW q_nw[i, j], NE q_nw[i, j + 1],
        # SW q_nw[i + 1, j], SE q_nw[i + 1, j + 1]. "z − NE > tol and z − SW > tol" is
        # "z − max(NE, SW) > tol" (subtraction is monotone), so the test for opposite
        # quadrants is one comparison with a per-cell depth:
        q_opp = np.minimum(np.maximum(q_nw[:-1, :-1], q_nw[1:, 1:]),
                           np.maximum(q_nw[:-1, 1:], q_nw[1:, :-1])).ravel()
        # only points of sparse blocks need this level, and only those still visible
        test = np.nonzero(sel & ~occluded)[0]
        zt = pz[test]
        tol = (2 ** lev + 0.5) * math.sqrt(2.0) * zt / f * tan_max
        cell = (row[test] >> g).astype(np.int64) * wg + (col[test] >> g)
        occluded[test[(zt - q_opp[cell]) > tol]] = True
        del buf, q_nw, q_opp, sel, cell, tol, test, zt
        if is_cancelled is not None and is_cancelled():
            raise CancelledError("depth map cancelled")
    del pyramid
    report(50)
    timing['visibility'], timing_cpu['visibility'] = time.perf_counter(), time.process_time()

    # splat the visible points into their nearest pixel: mean depth and mean offset from the
    # pixel centre (the surface fit later moves the depth to the centre with the gradient)
    vis = ~occluded
    i = idx0[vis]

    def accumulate(what):
        if what == "n":
            return np.bincount(i, minlength=npix).astype(np.float64)
        if what in ("z", "z2"):
            vz = pz[vis].astype(np.float64)
            return np.bincount(i, vz if what == "z" else vz * vz, minlength=npix)
        if what == "dx":
            return np.bincount(i, px[vis] - col[vis], minlength=npix)
        return np.bincount(i, py[vis] - row[vis], minlength=npix)

    # the five sums are independent: two threads (bincount releases the GIL)
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=min(_THREADS, os.cpu_count() or 1)) as pool:
        acc_w, acc_z, acc_z2, acc_dx, acc_dy = pool.map(accumulate, ("n", "z", "z2", "dx", "dy"))
    i = None  # free the indices (the closure above holds the name)
    have = acc_w > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        zbar = acc_z / acc_w  # 0 / 0 = NaN where no point
        acc_w[~have] = 1.0  # the sums are 0 there: offsets 0
        offx = acc_dx / acc_w
        offy = acc_dy / acc_w
        var = acc_z2 / acc_w
        var -= zbar * zbar
        np.maximum(var, 0.0, out=var)  # NaN where no point; not used there
        # contributions that straddle a depth step: keep the front one, not their mean
        step = have & (np.sqrt(var) > 2.0 * math.sqrt(2.0) * zbar / f * tan_max)
    np.copyto(zbar, z_front, where=step)
    offx[step] = 0.0
    offy[step] = 0.0
    del acc_w, acc_z, acc_z2, acc_dx, acc_dy, var, step
    report(60)
    timing['splat'], timing_cpu['splat'] = time.perf_counter(), time.process_time()

    n_occ = np.bincount(idx0[occluded], minlength=npix).reshape(h, w)
    have = have.reshape(h, w) & np.isfinite(zbar.reshape(h, w))
    zbar, offx, offy = zbar.reshape(h, w), offx.reshape(h, w), offy.reshape(h, w)
    # gaps to fill: per splat class, the closing of that class's pixels with a disc of about
    # 2**c + 1 px (≈ 1.5–3 point spacings); a closing fills holes but never grows an outline
    level_px = np.repeat(np.repeat(tile_near, TILE, 0), TILE, 1)[:h, :w]
    fill = have.copy()
    pix_cls = np.repeat(np.repeat(tile_level, TILE, 0), TILE, 1)[:h, :w]
    classes = [int(c) for c in np.unique(tile_near)]
    kernels = {}
    for c in classes:
        k = max(3, 2 ** (c + 1) + 1)
        if max_gap_px is not None:
            k = max(3, min(k, math.ceil(max_gap_px) + 1))
        kernels[c] = k
        # close only around the tiles of this level (a rectangle of them plus the kernel)
        tr, tc = np.nonzero(tile_near == c)
        y0, y1 = max(0, tr.min() * TILE - k), min(h, (tr.max() + 1) * TILE + k)
        x0, x1 = max(0, tc.min() * TILE - k), min(w, (tc.max() + 1) * TILE + k)
        closed = cv2.morphologyEx(
            have[y0:y1, x0:x1].astype(np.uint8), cv2.MORPH_CLOSE,
            cv2.getStructuringElement(cv2.MORPH_RECT, (k, k)),
            borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
        fill[y0:y1, x0:x1] |= closed & (level_px[y0:y1, x0:x1] == c)
    del idx0
    fill_levels = math.ceil(math.log2(max(kernels.values()))) + 1
    # the fill separates layers only at steeper steps than any surface makes up to 85°
    fallback = _pull_push_fill(zbar.copy(), have, fill, fill_levels, f,
                               max(tan_max, math.tan(math.radians(85.0))))
    report(70)
    timing['fill'], timing_cpu['fill'] = time.perf_counter(), time.process_time()
    windows = {}
    for c in (int(c) for c in np.unique(tile_level)):
        win = (int(normal_window_px) if normal_window_px else max(9, 4 * 2 ** c + 1)) | 1
        users = fill & (pix_cls == c)
        if win in windows:
            windows[win] = (windows[win][0] | users, min(windows[win][1], c))
        else:
            windows[win] = (users, c)
    depth, normal, theta, gsd, rng = _surface_fit(
        zbar, offx, offy, have, fallback, fill, camera.K, camera.R, windows, f, tan_max)
    del fallback, zbar, offx, offy
    valid_px = np.isfinite(depth)
    report(90)
    timing['surface_fit'], timing_cpu['surface_fit'] = time.perf_counter(), time.process_time()

    # codes: outline of the projected scan (convex hull of the occupied 4×4 cells)
    occ4 = count0.reshape(h, w) > 0
    codes = np.full((h, w), NO_DATA, np.uint8)
    cells = _coarse_any(occ4, 4)
    rr = np.flatnonzero(cells.any(axis=1))
    if len(rr):
        # the hull of all occupied cells is the hull of the first and last cell of each row
        c_first = np.argmax(cells[rr], axis=1)
        c_last = cells.shape[1] - 1 - np.argmax(cells[rr, ::-1], axis=1)
        rr, cc = np.concatenate([rr, rr]), np.concatenate([c_first, c_last])
        pts = np.concatenate([
            np.column_stack([cc * 4 + dx, rr * 4 + dy]) for dx in (0, 3) for dy in (0, 3)
        ]).astype(np.int32)
        hull = cv2.convexHull(pts)
        inside = np.zeros((h, w), np.uint8)
        cv2.fillConvexPoly(inside, hull, 1)
        codes[inside == 0] = OUTSIDE
    codes[(n_occ > 0) & ~valid_px] = OCCLUDED
    codes[valid_px] = VALID

    report(100)
    timing['codes'], timing_cpu['codes'] = time.perf_counter(), time.process_time()
    meta = {
        "timing_s": _durations(timing),
        # CPU seconds of the whole process (all threads) per stage: less noisy than the
        # wall time on a shared machine
        "timing_cpu_s": _durations(timing_cpu),
        "points_read": int(total),
        "points_in_view": len(pz),
        "points_occluded": int(occluded.sum()),
        "gap_px_tiles": {str(2 ** c): int(n) for c, n in zip(*np.unique(
            tile_level, return_counts=True))},
        "fill_kernels_px": {str(2 ** c): k for c, k in kernels.items()},
        "normal_windows_px": sorted(int(k) for k in windows),
        "max_gap_px": max_gap_px,
        "max_incidence_deg": float(max_incidence_deg),
        "fraction_valid": float(valid_px.mean()),
        "surface": surface.identity() if hasattr(surface, "identity") else str(surface),
    }
    return DepthMap(camera=camera, depth=depth, normal=normal, range_m=rng, theta_deg=theta,
                    gsd_m=gsd, valid=codes, crs=s_crs or camera.crs, metadata=meta)


def _durations(marks: dict) -> dict:
    keys = list(marks)
    return {k: round(marks[k] - marks[p], 3) for p, k in zip(keys, keys[1:])}


def _coarse_any(mask: np.ndarray, step: int) -> np.ndarray:
    h, w = mask.shape
    h2, w2 = -(-h // step), -(-w // step)
    p = np.zeros((h2 * step, w2 * step), bool)
    p[:h, :w] = mask
    return p.reshape(h2, step, w2, step).any(axis=(1, 3))
