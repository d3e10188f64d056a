"""Large camera motion: a coarse global estimate before the dense grid (§2.2, §3.3).

A shake of tens of pixels does not fit a ±16 px search, and a ±40 px dense search costs
(2·40 + 1)² correlations per node. Instead the two images are reduced (block means), the
global shift is found by a phase correlation of the reduced images (weighted by the stable
mask when there is one), the stable anchors are then correlated at that resolution around it
and the motion model fitted there. Carried back to full resolution, :meth:`CameraMotion.predict`
is every node's initial displacement (``match_grid(..., initial=motion.predict)``): the dense
search then only covers the slope's own motion.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ._models import CameraMotion, estimate_motion

__all__ = ["coarse_motion", "reduction_factor", "stabilised_image", "warp_exact"]


def reduction_factor(width: int, height: int, target_px: int = 480) -> int:
    """Power of two that brings the longer image side near ``target_px``."""
    return int(2 ** max(0, round(math.log2(max(width, height) / target_px))))


def _reduce(a: np.ndarray, f: int) -> np.ndarray:
    """Block means of ``f × f`` pixels (float32); reduced pixel x ↔ full ``(x + 0.5)·f − 0.5``."""
    import cv2

    if f == 1:
        return np.ascontiguousarray(a, dtype=np.float32)
    h, w = a.shape[0] // f, a.shape[1] // f
    return cv2.resize(np.ascontiguousarray(a[:h * f, :w * f], dtype=np.float32), (w, h),
                      interpolation=cv2.INTER_AREA)


def _phase_shift(ref: np.ndarray, later: np.ndarray, weight: np.ndarray | None):
    """Global shift ``(dx, dy)`` (px) of ``later`` relative to ``ref`` and the peak response."""
    import cv2

    h, w = ref.shape
    win = cv2.createHanningWindow((w, h), cv2.CV_32F)
    if weight is not None:
        win = win * weight.astype(np.float32)
    a = (ref - float(ref.mean())).astype(np.float32)
    b = (later - float(later.mean())).astype(np.float32)
    (dx, dy), resp = cv2.phaseCorrelate(a, b, win)
    return float(dx), float(dy), float(resp)


def _translation(dx: float, dy: float, size) -> CameraMotion:
    w, h = size
    H = np.array([[1.0, 0, dx], [0, 1.0, dy], [0, 0, 1.0]])
    return CameraMotion(model="translation", params={"tx_px": dx, "ty_px": dy},
                        param_sigma={}, H=H, n_used=0, n_rejected=0,
                        residual_rms_px=float("nan"), shift_px=math.hypot(dx, dy),
                        vector=np.array([dx, dy]), covariance=None,
                        conditioning=(((w - 1) / 2.0, (h - 1) / 2.0), max(w, h) / 2.0))


def coarse_motion(ref: np.ndarray, later: np.ndarray, stable_mask: np.ndarray | None = None,
                  K: np.ndarray | None = None, model: str = "rotation", factor: int | None = None,
                  search_px: int = 4, min_anchors: int = 8) -> CameraMotion:
    """Coarse camera motion between two photos of any size of shake, at full resolution.

    Parameters
    ----------
    ref, later : ndarray (H, W) or (H, W, 3)
        The (undistorted) reference and later photos, indexed ``[row, col]``.
    stable_mask : ndarray (H, W) bool, optional
        Stable ground (True). The phase correlation is weighted by it and the reduced
        anchors are taken in it; without a mask the whole image is used.
    K : ndarray (3, 3), optional
        Camera matrix of the full-resolution images (needed for ``rotation``; without it a
        similarity is fitted instead).
    model : str
        Model fitted on the reduced anchors (see :data:`MODELS`).
    factor : int, optional
        Reduction factor; default :func:`reduction_factor` (long side ≈ 480 px).
    search_px : int
        Search radius of the reduced anchors around the phase-correlation shift, reduced px
        (covers the part of the motion that is not a translation: a roll, a zoom).
    min_anchors : int
        Fewer ok reduced anchors than this: the phase-correlation translation is returned.

    Returns
    -------
    CameraMotion
        At full resolution; ``predict`` is the initial displacement of every node. When the
        reduced anchors could not be fitted it is the phase-correlation translation
        (``n_used`` 0).
    """
    from ..dic import DicParams, match_grid
    from ..io.images import to_grey

    a = to_grey(np.asarray(ref))
    b = to_grey(np.asarray(later))
    if a.shape != b.shape:
        raise InputError(f"reference and later photos differ in size: {a.shape[1]}×{a.shape[0]}"
                         f" vs {b.shape[1]}×{b.shape[0]} px")
    h, w = a.shape
    f = int(factor) if factor else reduction_factor(w, h)
    ra, rb = _reduce(a, f), _reduce(b, f)
    rm = None
    if stable_mask is not None:
        m = np.asarray(stable_mask, dtype=bool)
        if m.shape != a.shape:
            raise InputError(f"stable mask is {m.shape[1]}×{m.shape[0]} px, the photos "
                             f"{w}×{h} px")
        rm = _reduce(m.astype(np.float32), f)
    dx, dy, _ = _phase_shift(ra, rb, rm)
    if model == "rotation" and K is None:
        model = "similarity"
    hr, wr = ra.shape
    patch = int(np.clip(min(hr, wr) // 10, 15, 41))
    # a few hundred reduced anchors at most: the coarse model only has to land every node
    # within the dense search
    spacing = max(patch, int(np.sqrt(hr * wr / 300.0)))
    params = DicParams(patch=patch, spacing=spacing, search=int(search_px), percentile=100.0,
                       coarse_levels=0, seed_step=1, max_iter=10, tol_px=0.01)
    fallback = _translation(dx, dy, (wr, hr)).scaled(f)
    try:
        anchors = match_grid(ra, rb, params, mask=None if rm is None else rm > 0.5,
                             initial=lambda x, y: (np.full(x.shape, dx), np.full(x.shape, dy)))
    except InputError:  # reduced image smaller than a patch: the translation is all we have
        return fallback
    Kr = None
    if K is not None:
        S = np.array([[1.0 / f, 0, 0.5 / f - 0.5], [0, 1.0 / f, 0.5 / f - 0.5], [0, 0, 1.0]])
        Kr = S @ np.asarray(K, dtype=np.float64)
    try:
        motion = estimate_motion(anchors, Kr, model, min_anchors=min_anchors,
                                 max_shift_px=np.inf, residual_max_px=np.inf,
                                 rejected_max_fraction=1.0, image_size=(wr, hr))
    except InputError:
        return fallback
    return motion.scaled(f)


def stabilised_image(later: np.ndarray, motion: CameraMotion,
                     interpolation: str = "cubic") -> np.ndarray:
    """The later photo remapped into the reference geometry (for viewing and animation).

    Pixel ``p`` of the result is the later photo at ``H p``: fixed ground stays still from
    photo to photo. Pixels that fall outside the later photo are 0. Same dtype and channels.
    """
    import cv2

    img = np.asarray(later)
    h, w = img.shape[:2]
    flag = {"linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC}[interpolation]
    out = cv2.warpPerspective(img, np.asarray(motion.H, dtype=np.float64), (w, h),
                              flags=flag | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_CONSTANT,
                              borderValue=0)
    return out


def warp_exact(later: np.ndarray, H: np.ndarray, region: np.ndarray | None = None) -> np.ndarray:
    """Grey float32 later photo remapped into the reference geometry for measuring.

    Pixel ``p`` of the result is the later photo at ``H p``, by cubic B-spline interpolation at
    the exact position (OpenCV's ``remap`` rounds positions to 1/32 px, a bias of up to
    0.016 px that a measurement cannot afford). Only the pixels of ``region`` (bool, default
    all) are computed; the others are 0.
    """
    from scipy.ndimage import map_coordinates, spline_filter

    from ..io.images import to_grey
    from ._models import homography_apply

    g = to_grey(np.asarray(later)).astype(np.float32)
    h, w = g.shape
    out = np.zeros((h, w), np.float32)
    if region is None:
        rows, cols = np.mgrid[0:h, 0:w]
        rows, cols = rows.ravel(), cols.ravel()
    else:
        rows, cols = np.nonzero(region)
    if rows.size == 0:
        return out
    xs, ys = homography_apply(np.asarray(H, dtype=np.float64), cols, rows)
    # the spline coefficients of the part of the later photo the region maps to (+ margin)
    x0 = int(max(np.floor(xs.min()) - 4, 0))
    x1 = int(min(np.ceil(xs.max()) + 5, w))
    y0 = int(max(np.floor(ys.min()) - 4, 0))
    y1 = int(min(np.ceil(ys.max()) + 5, h))
    if x1 <= x0 or y1 <= y0:
        return out
    coef = spline_filter(g[y0:y1, x0:x1], order=3, mode="mirror")
    vals = map_coordinates(coef, [ys - y0, xs - x0], order=3, mode="mirror", prefilter=False)
    inside = (xs >= -0.5) & (xs <= w - 0.5) & (ys >= -0.5) & (ys <= h - 0.5)
    out[rows, cols] = np.where(inside, vals, 0.0)
    return out
