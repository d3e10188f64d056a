"""B-spline sampling of images at a common sub-pixel shift (used by the IC-GN refinement).

A translation warp samples a patch on a regular grid shifted by the same fraction ``(tx, ty)``
for every pixel, so B-spline evaluation is separable: a (order+1)-tap filter along y, then
along x, on the window of spline coefficients. The engine uses the B-spline *approximation*
of an image (the coefficients are the pixels themselves, no interpolating prefilter): it
low-passes like a Gaussian of σ = sqrt((order + 1)/12) px, the pre-smoothing that the
sub-pixel estimate wants anyway (see :class:`._match._Images`). Filters are OpenCV's separable
filter with mirrored borders (``BORDER_REFLECT_101`` = scipy ``mode="mirror"``).
"""

from __future__ import annotations

from functools import cache
from math import comb, factorial

import numpy as np

__all__ = ["bspline", "bspline_weights", "gauss_kernel", "sep_filter", "tap_offsets"]


def bspline(x: np.ndarray, order: int, deriv: int = 0) -> np.ndarray:
    """Centred B-spline of degree ``order`` (or its first derivative) at ``x``."""
    x = np.asarray(x, dtype=np.float64)
    n = order - deriv
    out = np.zeros_like(x)
    for k in range(order + 2):
        arg = x + (order + 1) / 2.0 - k
        term = np.where(arg > 0, arg, 0.0) ** n
        out += (-1) ** k * comb(order + 1, k) * term
    return out / factorial(n)


def _gauss(sigma: float) -> np.ndarray:
    if sigma <= 0:
        return np.ones(1)
    half = int(np.ceil(4 * sigma))
    k = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    return k / k.sum()


def _sep(img: np.ndarray, kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
    import cv2

    return cv2.sepFilter2D(np.ascontiguousarray(img, dtype=np.float32), cv2.CV_32F,
                           np.asarray(kx, np.float32), np.asarray(ky, np.float32),
                           borderType=cv2.BORDER_REFLECT_101)


def tap_offsets(order: int) -> np.ndarray:
    """Integer offsets ``k`` of the coefficients that weigh on ``floor(x) + t``."""
    kmin = -((order - 1) // 2)
    return np.arange(kmin, kmin + order + 1)


@cache
def _weight_polynomials(order: int) -> np.ndarray:
    # On t in [0, 1) each tap weight β(t − k) is one polynomial piece: fit it exactly.
    t = np.linspace(0.0, 1.0, 2 * order + 3)[:-1]
    k = tap_offsets(order)
    vals = bspline(t[:, None] - k[None, :], order)
    return np.stack([np.polyfit(t, vals[:, j], order) for j in range(k.size)], axis=1)


def bspline_weights(t: np.ndarray, order: int) -> np.ndarray:
    """Weights (n, order+1), float32, of the :func:`tap_offsets` taps for fractions t ∈ [0, 1)."""
    coeffs = _weight_polynomials(order)  # (order+1 powers, order+1 taps), highest power first
    t = np.asarray(t, dtype=np.float64)[:, None]
    out = np.broadcast_to(coeffs[0], (t.shape[0], coeffs.shape[1])).copy()
    for c in coeffs[1:]:
        out = out * t + c
    return out.astype(np.float32)


def gauss_kernel(sigma: float) -> np.ndarray:
    """Normalised Gaussian of standard deviation ``sigma`` px (±4σ taps; [1] for 0), float32."""
    return _gauss(sigma).astype(np.float32)


def sep_filter(img: np.ndarray, kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
    """Separable correlation (``kx`` along columns/x, ``ky`` along rows/y), mirrored borders
    (``BORDER_REFLECT_101``), float32."""
    return _sep(img, kx, ky)
