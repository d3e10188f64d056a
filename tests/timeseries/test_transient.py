"""Transient changes: a patch under snow on one photo alone (known truth through the real DIC).

The scene is a natural texture moving at a constant, exactly known velocity (Fourier shifts);
on one photo a snow patch — a partly opaque white veil with its own pattern — lies over some
nodes. Every pair that touches that photo is then off the same way for those nodes, which the
network cannot outvote (the bundled site's T07, whose baseline photo had 30 % snow). The test
of transient changes must find those nodes on that photo and no other, and the series must
bridge the photo by interpolation (or begin after it when it is the first).
"""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture
from diphorm.core.timeseries import pairs_for, solve_network, transient_changes

#: True velocity (px/day) and the photos' dates (days).
U, V = 0.31, -0.12
T_DAYS = np.arange(8, dtype=float)
#: The snow patch (x0, x1, y0, y1) in photo pixels, and its largest opacity: a thin veil that
#: leaves the NCC near 0.8 (the filter at 0.70 keeps the node) but pulls the match by
#: 0.07–0.17 px. (At 0.12 the pull is 0.02–0.06 px and the NCC margin 0.03: not flagged; at
#: 0.45 and more the NCC falls below 0.70 and the DIC's own filter drops the node.)
PATCH = (70, 150, 40, 110)
OPACITY = 0.3


def _photos(snow_on: int, shape=(160, 220)):
    ground = fractal_texture(shape, seed=11)
    snow_pattern = fractal_texture(shape, beta=2.0, seed=12, mean=0.0, std=1.0)   # blobs
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]]
    x0, x1, y0, y1 = PATCH
    inside = (xx >= x0) & (xx < x1) & (yy >= y0) & (yy < y1)
    # patchy snow: thick where its own pattern is high, none where it is low
    cover = OPACITY * inside * np.clip(0.5 + 1.5 * snow_pattern, 0.0, 1.0)
    photos = []
    for k, t in enumerate(T_DAYS):
        img = fourier_shift(ground, U * t, V * t)
        if k == snow_on:
            img = img * (1.0 - cover) + 245.0 * cover
        photos.append(img)
    return photos


def _pairs_of(photos, k=3):
    params = DicParams(patch=31, spacing=20, search=4)
    pairs = pairs_for(len(photos), "network", k=k)
    results = [match_grid(photos[i], photos[j], params) for i, j in pairs]
    r0 = results[0]
    d = np.stack([np.column_stack([r.u, r.v, np.zeros(len(r))]) for r in results])
    sig = np.stack([r.sigma for r in results])
    ncc = np.stack([r.ncc for r in results])
    ok = np.stack([r.ok for r in results])
    # nodes whose whole window lies in the snow patch
    half = (params.patch - 1) / 2.0
    x0, x1, y0, y1 = PATCH
    x, y = np.asarray(r0.x), np.asarray(r0.y)
    under = (x - half >= x0) & (x + half < x1) & (y - half >= y0) & (y + half < y1)
    clear = (x + half < x0) | (x - half >= x1) | (y + half < y0) | (y - half >= y1)
    return pairs, d, sig, ncc, ok, under, clear


@pytest.fixture(scope="module")
def snow_on_photo_3():
    return _pairs_of(_photos(snow_on=3))


def _truth(n_nodes):
    return np.stack([np.tile([U * t, V * t, 0.0], (n_nodes, 1)) for t in T_DAYS])


def test_the_snow_photo_biases_every_pair_that_touches_it(snow_on_photo_3):
    """The premise: without the test the network keeps the snow photo's error (the old series)."""
    pairs, d, sig, ncc, ok, under, clear = snow_on_photo_3
    assert under.sum() >= 4 and clear.sum() >= 20
    sol = solve_network(T_DAYS, pairs, d, sig, ok)
    err = np.linalg.norm(sol.disp_mm - _truth(d.shape[1]), axis=2)
    # clean nodes: IC-GN on a noise-free texture, ≤ 0.01 px; the snow nodes on photo 3: the
    # veil pulls their match by a tenth of a pixel or more and no pair outvotes it
    assert np.nanmax(err[:, clear]) < 0.01
    assert np.median(err[3, under]) > 0.05


def test_the_transient_test_finds_the_snow_nodes_and_the_series_bridges_them(snow_on_photo_3):
    pairs, d, sig, ncc, ok, under, clear = snow_on_photo_3
    flagged = transient_changes(pairs, ncc, ok, len(T_DAYS))
    # only photo 3 is flagged, at every node under the patch and at no clear node
    assert not np.delete(flagged, 3, axis=0).any()
    assert flagged[3, under].all()
    assert not flagged[3, clear].any()
    sol = solve_network(T_DAYS, pairs, d, sig, ok, transient=flagged)
    err = np.linalg.norm(sol.disp_mm - _truth(d.shape[1]), axis=2)
    # constant velocity: the interpolated date is exact up to the neighbours' own error
    # (≤ 0.01 px each, as above); the date is flagged interpolated, the others are not
    assert np.nanmax(err[:, under]) < 0.02
    assert sol.interpolated[3, under].all()
    assert not sol.interpolated[:, clear].any()
    # the clear nodes are untouched by the test
    before = solve_network(T_DAYS, pairs, d, sig, ok)
    np.testing.assert_array_equal(sol.disp_mm[:, clear], before.disp_mm[:, clear])


def test_a_record_whose_first_photo_is_under_snow_starts_on_its_first_clear_date():
    pairs, d, sig, ncc, ok, under, clear = _pairs_of(_photos(snow_on=0))
    flagged = transient_changes(pairs, ncc, ok, len(T_DAYS))
    assert flagged[0, under].all() and not flagged[0, clear].any()
    assert not flagged[1:].any()
    sol = solve_network(T_DAYS, pairs, d, sig, ok, transient=flagged)
    # nothing before the first clear date (no extrapolation), 0 on it
    assert np.isnan(sol.disp_mm[0, under]).all()
    assert sol.start[1, under].all() and not sol.start[0, under].any()
    truth = _truth(d.shape[1])
    err = np.linalg.norm(sol.disp_mm[1:, under] - (truth[1:, under] - truth[1, under]), axis=2)
    assert err.max() < 0.02          # the record from day 1 on, as exact as the clear nodes
    assert sol.start[0, clear].all() and np.isfinite(sol.disp_mm[:, clear]).all()


def test_a_lasting_change_or_a_chain_flags_nothing():
    """Only what one photo did alone: a change that lasts (the collapse) lowers the bridges too;
    consecutive pairs have no bridge; the newest photo waits for a later one."""
    T, N = 10, 3
    pairs = pairs_for(T, "network", k=3)
    ncc = np.full((len(pairs), N), 0.98)
    for q, (i, j) in enumerate(pairs):
        if j >= 6:
            ncc[q] = 0.80 if i < 6 else 0.95         # ground changed on date 6 for good
        if 9 in (i, j):
            ncc[q, 2] = 0.70                          # the newest photo is bad at node 2
    ok = np.ones_like(ncc, bool)
    flagged = transient_changes(pairs, ncc, ok, T)
    assert not flagged.any()
    chain = pairs_for(T, "consecutive")
    low = np.full((len(chain), N), 0.98)
    low[[3, 4]] = 0.5                                 # both pairs of date 4 poor
    assert not transient_changes(chain, low, np.ones_like(low, bool), T).any()
    # off, and the margin is what decides
    ncc2 = np.full((len(pairs), N), 0.98)
    for q, (i, j) in enumerate(pairs):
        if 4 in (i, j):
            ncc2[q, 1] = 0.95
    assert not transient_changes(pairs, ncc2, ok, T, drop=0).any()
    assert transient_changes(pairs, ncc2, ok, T, drop=0.02)[4, 1]
    assert not transient_changes(pairs, ncc2, ok, T, drop=0.04).any()


def test_a_run_of_two_photos_is_found_only_when_asked():
    """Two consecutive photos under the same cover agree with each other (their own pair is
    good), so the one-photo test keeps them; ``longest=2`` tests the pair of photos as one."""
    T, N = 10, 2
    pairs = pairs_for(T, "network", k=3)
    ncc = np.full((len(pairs), N), 0.98)
    for q, (i, j) in enumerate(pairs):
        if (i in (4, 5)) != (j in (4, 5)):
            ncc[q, 0] = 0.90                    # node 0 changed on photos 4 and 5
    ok = np.ones_like(ncc, bool)
    assert not transient_changes(pairs, ncc, ok, T).any()
    two = transient_changes(pairs, ncc, ok, T, longest=2)
    assert two[[4, 5], 0].all() and two.sum() == 2
    with pytest.raises(ValueError, match="longest"):
        transient_changes(pairs, ncc, ok, T, longest=0)


def test_bad_shapes_are_named():
    pairs = pairs_for(4, "network", k=2)
    with pytest.raises(ValueError, match="ncc and valid must have shape"):
        transient_changes(pairs, np.ones((2, 3)), np.ones((2, 3), bool), 4)
    d = np.zeros((len(pairs), 3, 3))
    s = np.ones((len(pairs), 3))
    with pytest.raises(ValueError, match="transient must have shape"):
        solve_network(np.arange(4.0), pairs, d, s, s > 0, transient=np.zeros((3, 3), bool))
