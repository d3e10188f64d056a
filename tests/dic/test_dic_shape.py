"""The affine (first-order) shape function on a slide rim with a known smooth strain."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._synthetic import fractal_texture, warp_smooth
from diphorm.core.errors import ConfigError

H, W = 240, 480
X0, L = 160.0, 160.0  # the rim: the displacement ramps up between x = 160 and x = 320 px
GRAD = 0.5 / 40  # 0.5 px of change across 40 px (the slide rim)
PATCH = 40


def _ramp(x):
    return np.clip(x - X0, 0.0, L)


def u_true(x, y):
    return 1.0 + GRAD * _ramp(x)


def v_true(x, y):
    return -0.5 + 0.6 * GRAD * _ramp(x)  # the rim also shears: v changes along x


@pytest.fixture(scope="module")
def rim():
    ref = fractal_texture((H, W), beta=1.0, seed=31)
    dfm = warp_smooth(ref, u_true, v_true)
    out = {}
    for shape in ("translation", "affine"):
        out[shape] = match_grid(ref.astype(np.float32), dfm.astype(np.float32),
                                DicParams(patch=PATCH, spacing=20, search=6, percentile=100,
                                          shape=shape))
    return out


def _groups(r):
    half = (PATCH - 1) / 2
    strained = (r.x - half >= X0) & (r.x + half <= X0 + L)  # whole patch inside the ramp
    rigid = (r.x + half <= X0) | (r.x - half >= X0 + L)  # whole patch on one side
    return strained & r.ok, rigid & r.ok


def _rms(r, sel):
    e = np.hypot(r.u[sel] - u_true(r.x[sel], r.y[sel]), r.v[sel] - v_true(r.x[sel], r.y[sel]))
    return float(np.sqrt(np.mean(e ** 2)))


def test_affine_halves_the_error_on_strained_nodes(rim):
    tr, af = rim["translation"], rim["affine"]
    assert np.array_equal(tr.ok, af.ok)
    strained, rigid = _groups(af)
    assert strained.sum() >= 50 and rigid.sum() >= 100
    # Issue 13 target: RMS of affine ≤ half of translation on the strained nodes (we measure
    # 0.018 px → 0.002 px).
    assert _rms(af, strained) <= 0.5 * _rms(tr, strained)
    # …and no worse on the rigid ones (we measure 0.0003 px for both; 10 % slack for noise).
    assert _rms(af, rigid) <= 1.1 * _rms(tr, rigid)
    # The strained nodes did go through the affine solver; most rigid ones took the fast path.
    assert af.extra["affine"][strained].mean() > 0.9
    assert af.extra["affine"][rigid].mean() < 0.5
    assert "affine" not in tr.extra


def test_sigma_of_affine_nodes_is_of_the_order_of_their_error(rim):
    af = rim["affine"]
    strained, _ = _groups(af)
    s = np.median(af.sigma[strained])
    # sigma from the 6×6 Hessian: same order as the real error (within 5×).
    assert _rms(af, strained) / 5 < s < 5 * _rms(af, strained)


def test_affine_needs_icgn():
    with pytest.raises(ConfigError, match="shape"):
        DicParams(shape="affine", refine="parabola")
    with pytest.raises(ConfigError, match="shape"):
        DicParams(shape="quadratic")
