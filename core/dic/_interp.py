"""B-spline interpolation of images at a common sub-pixel shift (used by the IC-GN refinement).

A translation warp samples a patch on a regular grid shifted by the same fraction ``(tx, ty)``
for every pixel, so B-spline interpolation is separable: a (order+1)-tap filter along y, then
along x, on the window of spline coefficients. The coefficients come from the image by the
inverse B-spline filter (Unser 1999), applied as a truncated FIR (|z|^J below 5e-5) with
OpenCV's separable filter; borders are mirrored (OpenCV ``BORDER_REFLECT_101`` = scipy
``mode="mirror"``).
"""

from __future__ import annotations

from functools import cache
from math import comb, factorial

import numpy as np

__all__ = ["bspline_weights", "gauss_kernel", "mirror_pad", "prefilter_kernel", "sep_filter",
           "tap_offsets"]

# Prefilter half-lengths: |pole|^J < 5e-5 (cubic pole −0.268, quintic dominant pole −0.431): a
# truncation error far below the 8-bit quantisation, with a quarter fewer taps than 2e-6.
_PREFILTER_HALF = {3: 8, 5: 12}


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


@cache
def _prefilter_kernel(order: int) -> np.ndarray:
    # The inverse of the sampled B-spline (1/B(z), B the B-spline at the integers) is a
    # symmetric filter decaying like |pole|^|k|: invert B's transfer function on a periodic grid
    # much longer than the kernel (the wrap-around error is |pole|^(n/2) ~ 1e-30) and keep the
    # centre. Pure numpy: no scipy import on the correlation path.
    half = _PREFILTER_HALF[order]
    n = 256
    taps = bspline(np.arange(-(order // 2), order // 2 + 1, dtype=np.float64), order)
    b = np.zeros(n)
    b[np.arange(-(order // 2), order // 2 + 1) % n] = taps
    inv = np.fft.irfft(1.0 / np.fft.rfft(b), n)
    kernel = inv[np.arange(-half, half + 1) % n]
    return (kernel / kernel.sum()).astype(np.float32)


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


def prefilter_kernel(order: int) -> np.ndarray:
    """FIR inverse B-spline filter of degree ``order`` (symmetric, odd length), float32."""
    return _prefilter_kernel(order)


def sep_filter(img: np.ndarray, kx: np.ndarray, ky: np.ndarray) -> np.ndarray:
    """Separable correlation (``kx`` along columns/x, ``ky`` along rows/y), mirrored borders
    (``BORDER_REFLECT_101``), float32."""
    return _sep(img, kx, ky)


def mirror_pad(a: np.ndarray, pad: int) -> None:
    """Fill, in place, the ``pad``-px frame of ``a`` by mirroring its interior about the edge
    pixels (OpenCV ``BORDER_REFLECT_101``)."""
    import cv2

    h, w = a.shape[0] - 2 * pad, a.shape[1] - 2 * pad
    if pad == 0:
        return
    if h < pad + 2 or w < pad + 2:  # tiny image: the mirror repeats, let OpenCV do it
        a[...] = cv2.copyMakeBorder(np.ascontiguousarray(a[pad:pad + h, pad:pad + w]),
                                    pad, pad, pad, pad, borderType=cv2.BORDER_REFLECT_101)
        return
    a[pad:pad + h, :pad] = a[pad:pad + h, 2 * pad:pad:-1]
    a[pad:pad + h, pad + w:] = a[pad:pad + h, pad + w - 2:w - 2:-1]
    a[:pad] = a[2 * pad:pad:-1]
    a[pad + h:] = a[pad + h - 2:h - 2:-1]
