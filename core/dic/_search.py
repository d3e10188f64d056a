"""Integer-pixel search: zero-normalised cross-correlation of a batch of patches, by FFT.

For each node the zero-mean reference patch ``t`` (P×P) is correlated with a square window of
the deformed image, (P + 2R)² px, by a real FFT of the window size (``numpy.fft``, all nodes of
a batch in one call; no scipy import on this path); the window sums that normalise the
correlation come from cumulative sums in float64. Shifts whose patch would leave the deformed
image are invalid (NCC = −inf).
"""

from __future__ import annotations

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

__all__ = ["parabola_offset", "zncc_search"]


def _fast_len(n: int) -> int:
    """Smallest 2^a 3^b 5^c ≥ n (a size the FFT handles fast)."""
    best = 1 << max(int(n) - 1, 0).bit_length()
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            m = p35
            while m < n:
                m *= 2
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def _window_sums(win: np.ndarray, p: int) -> tuple[np.ndarray, np.ndarray]:
    """Sums and sums of squares of every p×p sub-window of windows (n, My, Mx).

    Float32 is enough: the windows are zero-mean, so there is no large offset to cancel.
    """
    n, my, mx = win.shape
    ii = np.zeros((n, my + 1, mx + 1), np.float32)
    np.cumsum(win, axis=1, out=ii[:, 1:, 1:])
    np.cumsum(ii[:, 1:, 1:], axis=2, out=ii[:, 1:, 1:])
    jj = np.zeros((n, my + 1, mx + 1), np.float32)
    np.cumsum(win * win, axis=1, out=jj[:, 1:, 1:])
    np.cumsum(jj[:, 1:, 1:], axis=2, out=jj[:, 1:, 1:])

    def box(a):
        return a[:, p:, p:] - a[:, :-p, p:] - a[:, p:, :-p] + a[:, :-p, :-p]

    return box(ii), box(jj)


def zncc_search(ref: np.ndarray, dfm: np.ndarray, top: np.ndarray, left: np.ndarray,
                patch: int, radius: int, start_dy: np.ndarray, start_dx: np.ndarray,
                workers: int = 1):
    """Exhaustive ZNCC search for a batch of nodes.

    Parameters
    ----------
    ref, dfm : ndarray (H, W) float32
        Reference and deformed grey images (same shape).
    top, left : ndarray (n,) int
        Row and column of the top-left pixel of each reference patch.
    patch, radius : int
        Patch side and search radius (px).
    start_dy, start_dx : ndarray (n,) int
        Centre of the search (integer displacement, rows and columns).
    workers : int
        Unused (kept for compatibility): the batches themselves run on a thread pool.

    Returns
    -------
    dy, dx : ndarray (n,) int
        Integer displacement (rows, cols) of the NCC peak.
    peak : ndarray (n,) float
        NCC at the peak (−inf where no shift was valid).
    ncc : ndarray (n, 2R+1, 2R+1) float32
        The NCC surface, index ``[R + ddy, R + ddx]`` relative to the search centre;
        −inf where the shifted patch would leave the image.
    at_border : ndarray (n,) bool
        The peak is on a shift where the patch touches the image border while the search
        range went farther: the true match may lie outside the image.
    """
    h, w = dfm.shape
    n = top.size
    m = patch + 2 * radius
    # Clamp the window into the image; shifts are mapped back to the search grid below.
    oy = np.clip(top + start_dy - radius, 0, max(h - m, 0))
    ox = np.clip(left + start_dx - radius, 0, max(w - m, 0))
    mh, mw = min(m, h), min(m, w)
    t = sliding_window_view(ref, (patch, patch))[top, left]
    t = t - t.mean(axis=(1, 2), keepdims=True)
    tnorm = np.sqrt(np.einsum("nij,nij->n", t, t).astype(np.float64))
    win = sliding_window_view(dfm, (mh, mw))[oy, ox]
    ny, nx = mh - patch + 1, mw - patch + 1
    npx = patch * patch
    win = win - win.mean(axis=(1, 2), keepdims=True)  # better float32 accuracy
    s1, s2 = _window_sums(win, patch)
    var = s2.astype(np.float64) - s1.astype(np.float64) ** 2 / npx
    shape = (_fast_len(max(mh, patch)), _fast_len(max(mw, patch)))
    ft = np.fft.rfft2(t, s=shape)
    fw = np.fft.rfft2(win, s=shape)
    corr = np.fft.irfft2(np.conj(ft) * fw, s=shape)[:, :ny, :nx]
    den = tnorm[:, None, None] * np.sqrt(np.maximum(var, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        ncc = np.where(den > 1e-12 * tnorm[:, None, None] ** 2, corr / den, -np.inf)
    # Search-grid index g ↔ window shift a = g − (o − (top + start − R)); invalid outside.
    g = np.arange(2 * radius + 1)
    ay = g[None, :] - (oy - (top + start_dy - radius))[:, None]
    ax = g[None, :] - (ox - (left + start_dx - radius))[:, None]
    vy = (ay >= 0) & (ay < ny)
    vx = (ax >= 0) & (ax < nx)
    grid = ncc[np.arange(n)[:, None, None], np.clip(ay, 0, ny - 1)[:, :, None],
               np.clip(ax, 0, nx - 1)[:, None, :]].astype(np.float32)
    grid[~(vy[:, :, None] & vx[:, None, :])] = -np.inf
    flat = grid.reshape(n, -1)
    best = np.argmax(flat, axis=1)
    peak = flat[np.arange(n), best].astype(np.float64)
    by, bx = best // (2 * radius + 1), best % (2 * radius + 1)
    dy = start_dy + by - radius
    dx = start_dx + bx - radius
    k = np.arange(n)
    last = 2 * radius
    at_border = (((by > 0) & ~vy[k, np.maximum(by - 1, 0)])
                 | ((by < last) & ~vy[k, np.minimum(by + 1, last)])
                 | ((bx > 0) & ~vx[k, np.maximum(bx - 1, 0)])
                 | ((bx < last) & ~vx[k, np.minimum(bx + 1, last)]))
    return dy, dx, peak, grid, at_border


def parabola_offset(cm: np.ndarray, c0: np.ndarray, cp: np.ndarray) -> np.ndarray:
    """Sub-pixel offset of the vertex of the parabola through (−1, cm), (0, c0), (1, cp).

    Returns 0 where a neighbour is invalid (−inf) or the three points are not a maximum.
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        den = cm - 2.0 * c0 + cp
        off = 0.5 * (cm - cp) / den
    ok = np.isfinite(off) & (den < 0) & (np.abs(off) <= 0.5)
    return np.where(ok, off, 0.0)
