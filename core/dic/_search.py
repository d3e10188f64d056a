"""Integer-pixel search: zero-normalised cross-correlation of a batch of patches.

For each node the reference patch ``t`` (P×P) is correlated with the window of the deformed
image that its shifts ``[-R, R]²`` around the search centre cover, (P + 2R)² px clipped to the
image, by OpenCV's ``matchTemplate(TM_CCOEFF_NORMED)`` (compiled; one call per node, the GIL
released). Shifts whose patch would leave the deformed image are invalid (NCC = −inf).
"""

from __future__ import annotations

import numpy as np

__all__ = ["parabola_offset", "zncc_search"]


def zncc_search(ref: np.ndarray, dfm: np.ndarray, top: np.ndarray, left: np.ndarray,
                patch: int, radius: int, start_dy: np.ndarray, start_dx: np.ndarray):
    """Exhaustive ZNCC search for a batch of nodes.

    Parameters
    ----------
    ref, dfm : ndarray (H, W) uint8 or float32
        Reference and deformed grey images (same shape and dtype).
    top, left : ndarray (n,) int
        Row and column of the top-left pixel of each reference patch.
    patch, radius : int
        Patch side and search radius (px).
    start_dy, start_dx : ndarray (n,) int
        Centre of the search (integer displacement, rows and columns).

    Returns
    -------
    dy, dx : ndarray (n,) int
        Integer displacement (rows, cols) of the NCC peak.
    peak : ndarray (n,) float
        NCC at the peak (−inf where no shift was valid).
    ncc : ndarray (n, 2R+1, 2R+1) float32
        The NCC surface, index ``[R + ddy, R + ddx]`` relative to the search centre;
        −inf where the shifted patch would leave the image. (A flat patch or window gives 0.)
    at_border : ndarray (n,) bool
        The peak is on a shift where the patch touches the image border while the search
        range went farther: the true match may lie outside the image.
    """
    import cv2

    h, w = dfm.shape
    n = top.size
    side = 2 * radius + 1
    grid = np.full((n, side, side), -np.inf, np.float32)
    # Shift index 0 ↔ window origin (y0, x0); the valid indices are those whose patch stays in
    # the image: g ∈ [lo, hi].
    y0 = np.asarray(top + start_dy - radius, np.int64)
    x0 = np.asarray(left + start_dx - radius, np.int64)
    lo_y, lo_x = np.maximum(-y0, 0), np.maximum(-x0, 0)
    hi_y = np.minimum(h - patch - y0, side - 1)
    hi_x = np.minimum(w - patch - x0, side - 1)
    tm = cv2.matchTemplate
    method = cv2.TM_CCOEFF_NORMED
    for i, (t, lf, a, b, ly, lx, hy, hx) in enumerate(zip(
            top.tolist(), left.tolist(), y0.tolist(), x0.tolist(), lo_y.tolist(),
            lo_x.tolist(), hi_y.tolist(), hi_x.tolist())):
        if hy < ly or hx < lx:
            continue
        win = dfm[a + ly:a + hy + patch, b + lx:b + hx + patch]
        grid[i, ly:hy + 1, lx:hx + 1] = tm(win, ref[t:t + patch, lf:lf + patch], method)
    g = np.arange(side)
    vy = (g[None, :] >= lo_y[:, None]) & (g[None, :] <= hi_y[:, None])
    vx = (g[None, :] >= lo_x[:, None]) & (g[None, :] <= hi_x[:, None])
    flat = grid.reshape(n, -1)
    best = np.argmax(flat, axis=1)
    peak = flat[np.arange(n), best].astype(np.float64)
    by, bx = best // side, best % side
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
