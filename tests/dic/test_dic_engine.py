"""The engine's building blocks against direct computations: the band-wise reference filters,
the matchTemplate search, and the 8-bit path against float input."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._icgn import reference_patches
from diphorm.core.dic._interp import sep_filter
from diphorm.core.dic._match import _Images
from diphorm.core.dic._search import zncc_search
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture


@pytest.fixture(scope="module")
def pair():
    ref = np.clip(np.rint(fractal_texture((150, 190), seed=4)), 0, 255).astype(np.uint8)
    dfm = np.clip(np.rint(fourier_shift(ref.astype(float), 1.35, -0.6)), 0, 255).astype(np.uint8)
    return ref, dfm


@pytest.mark.parametrize("order", [3, 5])
def test_band_filters_equal_the_whole_image_filters(pair, order):
    """Patches filtered band by band (halo rows/columns, mirrored only at the image border)
    equal those of the whole-image filter, at the border too."""
    ref, dfm = pair
    img = _Images(ref, dfm, DicParams(interp_order=order, smooth_sigma=0), (0.0, 0.0))
    p = img.patch
    # first rows, an inner band (side by side), overlapping patches, the last rows
    top = np.array([0, 0, 0, 37, 37, 60, 60, 60, 110, 110])
    left = np.array([0, 40, 150, 3, 90, 10, 30, 50, 0, 150])
    kmat, std = img.reference(top, left)
    whole = [sep_filter(ref.astype(np.float32), kx, ky)
             for kx, ky in ((img.kb, img.kb), (img.kd, img.kb), (img.kb, img.kd))]
    want = reference_patches(*whole, top, left, p)
    want[:, 1] -= want[:, 1].mean(axis=1, keepdims=True)  # f comes centred
    # float32 rounding of the same 5-tap sums
    np.testing.assert_allclose(kmat, want, atol=1e-3, rtol=0)
    for i, (t, lf) in enumerate(zip(top, left)):
        assert std[i] == pytest.approx(ref[t:t + p, lf:lf + p].astype(float).std(), rel=1e-9)


def test_search_equals_a_direct_zncc(pair):
    """The NCC surface of every valid shift equals the ZNCC computed directly; shifts whose
    patch leaves the image are −inf and flagged at the border."""
    ref, dfm = pair
    p, radius = 21, 4
    top = np.array([2, 60, 129])
    left = np.array([3, 80, 165])
    sdy = np.array([0, 1, 0])
    sdx = np.array([-1, 2, 0])
    dy, dx, peak, surf, border = zncc_search(ref, dfm, top, left, p, radius, sdy, sdx)
    h, w = dfm.shape
    for i in range(top.size):
        t = ref[top[i]:top[i] + p, left[i]:left[i] + p].astype(float)
        t -= t.mean()
        for gy in range(2 * radius + 1):
            for gx in range(2 * radius + 1):
                y = top[i] + sdy[i] + gy - radius
                x = left[i] + sdx[i] + gx - radius
                if y < 0 or x < 0 or y + p > h or x + p > w:
                    assert surf[i, gy, gx] == -np.inf
                    continue
                g = dfm[y:y + p, x:x + p].astype(float)
                g -= g.mean()
                want = (t * g).sum() / np.sqrt((t * t).sum() * (g * g).sum())
                # OpenCV's float32 correlation
                assert surf[i, gy, gx] == pytest.approx(want, abs=2e-4)
    k = np.arange(top.size)
    assert np.array_equal(peak, surf.reshape(top.size, -1).max(axis=1))
    assert np.all(surf[k, dy - sdy + radius, dx - sdx + radius] == surf.reshape(3, -1).max(1))
    assert not border[1]  # the inner node's whole search range is in the image


@pytest.mark.parametrize("kind", ["float32", "uint16"])
def test_uint8_and_other_inputs_agree(pair, kind):
    """8-bit images are used as they are; the same photos as float32 (float arrays
    throughout) or as 16-bit × 257 (mean ≈ 33 000: centred float32 copies) give the same field
    to float rounding (NCC ignores the gain; texture_min scales with the bit depth)."""
    ref, dfm = pair
    params = DicParams(patch=31, spacing=20, search=4)
    a = match_grid(ref, dfm, params)
    conv = (lambda x: x.astype(np.float32)) if kind == "float32" else (
        lambda x: x.astype(np.uint16) * np.uint16(257))
    b = match_grid(conv(ref), conv(dfm), params)
    assert list(a.status) == list(b.status)
    ok = a.ok
    assert ok.sum() > 0.8 * len(a)
    np.testing.assert_allclose(a.u[ok], b.u[ok], atol=1e-4)  # far below the 1e-3 px tolerance
    np.testing.assert_allclose(a.v[ok], b.v[ok], atol=1e-4)
    assert np.abs(a.u[ok] - 1.35).max() < 0.02 and np.abs(a.v[ok] + 0.6).max() < 0.02
