"""Accuracy of the correlation against known truth: DIC Challenge Sample 5, exact sub-pixel shifts.

Tolerances are the targets of issue 2 (DIC Challenge Sample 5: mean error ≤ 0.003 px, standard
deviation ≤ 0.008 px; systematic error ≤ 0.01 px at every sub-pixel shift of natural texture).
"""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_files, match_grid
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture

#: The shape functions under test: translation, and the affine one forced on every node
#: (``affine_min_px=0`` disables its fast path, so its own solver is what is measured).
SHAPES = {"translation": {}, "affine": {"shape": "affine", "affine_min_px": 0.0}}

SAMPLE5_SHIFTED = "Sample5-001_X0.10_Y0.10_N2_C100_R20.tif"
SAMPLE5_ZERO = "Sample5-000_X0.00_Y0.00_N2_C75_R10.tif"


@pytest.fixture(scope="module")
def sample5(shared_data):
    folder = shared_data / "dic_challenge" / "sample5"
    if not (folder / "Sample5_Reference.tif").is_file():
        pytest.skip(f"DIC Challenge sample 5 not found in {folder}")
    return folder


def _run(folder, image, **kw):
    params = DicParams(spacing=12, search=4, **kw)
    return match_files(folder / "Sample5_Reference.tif", folder / image, params)


def _affine_used(r, kw):
    if kw:  # the affine solver really ran on (nearly) every node
        assert r.extra["affine"].mean() > 0.9


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("patch", [35, 41])
def test_sample5_shift_0p1_icgn(sample5, patch, shape):
    r = _run(sample5, SAMPLE5_SHIFTED, patch=patch, **SHAPES[shape])
    _affine_used(r, SHAPES[shape])
    ok = r.ok
    assert ok.sum() > 0.95 * len(r)  # a clean speckle image: nearly every node is ok
    for comp in (r.u, r.v):
        err = comp[ok] - 0.10
        # Issue 2 targets: |mean error| ≤ 0.003 px, std ≤ 0.008 px (we measure ≈ 0.0003, 0.0025).
        assert abs(err.mean()) <= 0.003
        assert err.std() <= 0.008
        # sigma is an estimate of that scatter: same order (we measure 1.3×).
        assert 0.5 * err.std() < np.median(r.sigma[ok]) < 3 * err.std()


@pytest.mark.parametrize("shape", SHAPES)
def test_sample5_zero_shift_icgn(sample5, shape):
    r = _run(sample5, SAMPLE5_ZERO, patch=41, **SHAPES[shape])
    _affine_used(r, SHAPES[shape])
    ok = r.ok
    # Issue 2 target: |mean| ≤ 0.002 px for the noise-only image.
    assert abs(r.u[ok].mean()) <= 0.002
    assert abs(r.v[ok].mean()) <= 0.002


def test_sample5_parabola_is_biased(sample5):
    """The 3-point parabola under-estimates the 0.1 px shift (issue: about −0.011 px)."""
    r = _run(sample5, SAMPLE5_SHIFTED, patch=41, refine="parabola")
    ok = r.ok
    for comp in (r.u, r.v):
        mean_err = comp[ok].mean() - 0.10
        # We measure −0.013 px; it must be clearly worse than the 0.003 px IC-GN bound.
        assert -0.03 < mean_err < -0.005


@pytest.fixture(scope="module")
def texture():
    return fractal_texture((192, 192), beta=1.0, seed=7)


def _systematic_errors(texture, refine, **kw):
    """Mean error of (u, v) over the grid for exact Fourier shifts 0.0 … 0.9 px."""
    errors = []
    params = DicParams(patch=31, spacing=16, search=3, refine=refine, percentile=100, margin=2,
                       **kw)
    for s in np.arange(0.0, 1.0, 0.1):
        dx, dy = s, -0.6 * s
        moved = fourier_shift(texture, dx, dy)
        r = match_grid(texture.astype(np.float32), moved.astype(np.float32), params)
        assert r.ok.sum() == len(r)
        _affine_used(r, kw)
        errors.append((r.u[r.ok].mean() - dx, r.v[r.ok].mean() - dy))
    return np.abs(np.array(errors))


@pytest.mark.parametrize("shape", SHAPES)
def test_icgn_does_not_pixel_lock(texture, shape):
    err = _systematic_errors(texture, "icgn", **SHAPES[shape])
    # Issue 2 target: systematic error ≤ 0.01 px at every shift (we measure ≤ 0.002 px).
    assert err.max() <= 0.01


def test_parabola_pixel_locks(texture):
    """The comparison: the parabola's systematic error is several times the bound."""
    err = _systematic_errors(texture, "parabola")
    assert err.max() > 0.03
    assert err[0].max() < 0.005  # …while an integer shift is found exactly


@pytest.mark.parametrize("order", [3, 5])
def test_large_smooth_displacement(order):
    """A shift of several px in both directions, larger than the coarse level's quantum."""
    ref = fractal_texture((160, 224), seed=3)
    moved = fourier_shift(ref, -5.37, 3.81)
    r = match_grid(ref, moved, DicParams(patch=40, spacing=20, search=8, interp_order=order,
                                         percentile=100))
    ok = r.ok
    # The grid touches the borders: the left column and bottom row move out of the image.
    st = r.grid(r.status)
    assert (st[:, 0] == "edge").all() and (st[-1, :] == "edge").all()
    assert (st[:-1, 1:] == "ok").all()
    # Interpolation bias with the default smoothing: ≤ 0.006 px cubic, ≤ 0.003 px quintic.
    assert np.abs(r.u[ok] + 5.37).max() < 0.02
    assert np.abs(r.v[ok] - 3.81).max() < 0.02
    assert abs(r.u[ok].mean() + 5.37) < 0.006


def test_sigma_tracks_noise():
    """sigma grows with image noise and is of the order of the real scatter."""
    rng = np.random.default_rng(1)
    ref = fractal_texture((192, 192), seed=5)
    moved = fourier_shift(ref, 0.25, 0.4)
    out = []
    for noise in (0.5, 4.0):
        r = match_grid(ref + rng.normal(0, noise, ref.shape),
                       moved + rng.normal(0, noise, ref.shape),
                       DicParams(patch=31, spacing=16, search=3, percentile=100))
        ok = r.ok
        scatter = np.std(r.u[ok] - 0.25)
        out.append((np.median(r.sigma[ok]), scatter))
    (s_lo, _e_lo), (s_hi, e_hi) = out
    assert s_hi > 3 * s_lo  # 8× the noise → several times the sigma
    # Same order as the real scatter (sigma ignores residual correlation: factor ≤ 4).
    assert e_hi / 4 < s_hi < 4 * e_hi
