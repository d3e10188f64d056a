"""The normalised median test (Westerweel & Scarano 2005) and the post-filter statuses."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.dic import STATUSES, DicParams, apply_filters, match_grid, median_test
from diphorm.core.dic._result import OK, OUTLIER, PERCENTILE
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture

ROWS, COLS = 30, 40


def _field(rng, noise=0.01):
    """A smooth slide with a fast core (up to 6 px) over a slow 0.5 px background."""
    yy, xx = np.mgrid[0:ROWS, 0:COLS].astype(float)
    # (A peak much sharper than this — ≥ 0.4 px of curvature between neighbours — can fail
    # the test at its very top: the 8 neighbours all lie below it.)
    core = np.exp(-(((xx - 25) / 8.0) ** 2 + ((yy - 12) / 6.0) ** 2))
    u = 0.5 + 5.5 * core + rng.normal(0, noise, core.shape)
    v = -0.2 - 2.0 * core + rng.normal(0, noise, core.shape)
    return u.ravel(), v.ravel(), core.ravel()


def test_finds_planted_outliers_and_keeps_the_fast_core():
    rng = np.random.default_rng(5)
    u, v, core = _field(rng)
    bad = rng.choice(u.size, 40, replace=False)
    u[bad] += rng.choice([-1, 1], bad.size) * rng.uniform(1.0, 4.0, bad.size)  # ≥ 1 px off
    good = np.ones(u.size, bool)
    fail = median_test(u, v, good, (ROWS, COLS))
    # Every planted error of ≥ 1 px is caught (1 px ≫ 2 × (spread 0.01 + ε 0.1)) …
    assert fail[bad].all()
    # … and the smooth fast core, 12× faster than the background, is not flagged: at most a
    # few clean nodes (next to two planted errors, whose neighbourhood spread is inflated, or
    # on the steepest flank) may be.
    clean = np.setdiff1d(np.arange(u.size), bad)
    assert fail[clean].sum() <= 3
    fast = core > 0.8
    assert not fail[np.intersect1d(np.flatnonzero(fast), clean)].any()


def test_nodes_not_good_are_neither_tested_nor_used():
    rng = np.random.default_rng(2)
    u, v, _ = _field(rng)
    good = np.ones(u.size, bool)
    good[::3] = False
    u[::3] = 1e6  # nonsense in the nodes that are not good: must not influence anything
    fail = median_test(u, v, good, (ROWS, COLS))
    assert not fail[~good].any()
    assert fail.sum() <= 2


def test_isolated_node_is_not_tested():
    u = np.zeros(9)
    u[4] = 50.0
    good = np.zeros(9, bool)
    good[[1, 4]] = True  # the centre has a single good neighbour (< 3)
    assert not median_test(u, np.zeros(9), good, (3, 3)).any()


def test_apply_filters_statuses_and_order():
    rng = np.random.default_rng(9)
    u, v, core = _field(rng)
    u[100] += 3.0
    status = np.full(u.size, OK, np.int8)
    apply_filters(u, v, status, (ROWS, COLS), DicParams(median_threshold=2.0, percentile=99))
    assert status[100] == OUTLIER
    # The percentile filter runs on what the median test kept: ~1 % of the remaining nodes,
    # all in the fast core (by construction of the paper's filter).
    pct = status == PERCENTILE
    assert 0 < pct.sum() <= 0.011 * (status != OUTLIER).sum() + 1
    assert core[pct].min() > 0.8
    assert "outlier" in STATUSES and STATUSES.index("outlier") == OUTLIER
    # Off: nothing changes.
    status2 = np.full(u.size, OK, np.int8)
    apply_filters(u, v, status2, (ROWS, COLS), DicParams(median_threshold=0, percentile=100))
    assert (status2 == OK).all()


def test_match_grid_marks_a_wrong_patch_as_outlier():
    """A block of the later image replaced by unrelated texture that still correlates: those
    nodes measure nonsense yet pass ncc_min; their neighbours expose them."""
    ref = fractal_texture((200, 240), seed=4)
    moved = fourier_shift(ref, 1.3, 0.6)
    other = fourier_shift(ref, -3.0, 2.0)  # same texture, wrong displacement
    moved[80:120, 100:140] = other[80:120, 100:140]
    r = match_grid(ref, moved, DicParams(patch=21, spacing=20, search=6, percentile=100,
                                         median_threshold=2.0))
    wrong = (np.abs(r.x - 120) < 12) & (np.abs(r.y - 100) < 12) & np.isfinite(r.u) & \
        (np.hypot(r.u - 1.3, r.v - 0.6) > 1.0)
    assert wrong.any()
    assert (r.status[wrong] == "outlier").all()
    right = np.hypot(r.u - 1.3, r.v - 0.6) < 0.05
    assert (r.status[right] == "ok").mean() > 0.97


@pytest.mark.parametrize("kw, words", [({"median_threshold": -1}, "median_threshold"),
                                       ({"median_eps_px": 0}, "median_eps_px")])
def test_bad_median_parameters(kw, words):
    from diphorm.core.errors import ConfigError

    with pytest.raises(ConfigError, match=words):
        DicParams(**kw)
