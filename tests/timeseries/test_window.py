"""The windowed solve (:func:`solve_window`): the last dates of a record solved with the earlier
ones frozen — the whole solve when nothing is frozen, the truth from noise-free pairs, a chain's
running sum and σ exactly, and the frozen values as the network's known dates."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.timeseries import pairs_for, solve_network, solve_window


def _record(T, N, rng, k=3, sigma=2.0, noise=True):
    t = np.cumsum(rng.uniform(0.5, 2.0, size=T))
    vel = rng.uniform(-4, 4, size=(N, 3))
    truth = vel[None] * (t - t[0])[:, None, None]
    pairs = pairs_for(T, "network", k=k)
    d = np.stack([truth[j] - truth[i] for i, j in pairs])
    if noise:
        d = d + rng.normal(0, sigma, size=d.shape)
    return t, truth, pairs, d, np.full(d.shape[:2], sigma), np.ones(d.shape[:2], bool)


def _windowed(t, pairs, d, s, ok, window, reach=6, **kw):
    """The record's windowed series: each date from the solve whose window it opens."""
    T = t.size
    vals, sig = {}, {}
    for n in range(window, T + 1):
        first = n - window
        lo = max(0, first - reach)
        q = [x for x, (i, j) in enumerate(pairs) if i >= lo and j < n]
        loc = [(pairs[x][0] - lo, pairs[x][1] - lo) for x in q]
        fd = np.stack([vals[x] for x in range(lo, first)]) if first else np.zeros((0, *d.shape[1:]))
        fs = np.stack([sig[x] for x in range(lo, first)]) if first else np.zeros((0, d.shape[1]))
        sol = solve_window(t[lo:n], loc, d[q], s[q], ok[q], fd, fs, **kw)
        for x in ([first] if n < T else range(first, T)):
            vals[x], sig[x] = sol.disp_mm[x - lo], sol.sigma_mm[x - lo]
    return np.stack([vals[x] for x in range(T)]), np.stack([sig[x] for x in range(T)])


def test_nothing_frozen_is_the_whole_solve_bit_for_bit(rng):
    t, _, pairs, d, s, ok = _record(12, 30, rng)
    a = solve_network(t, pairs, d, s, ok)
    b = solve_window(t, pairs, d, s, ok, np.zeros((0, 30, 3)), np.zeros((0, 30)))
    assert np.array_equal(a.disp_mm, b.disp_mm) and np.array_equal(a.sigma_mm, b.sigma_mm)


def test_noise_free_pairs_give_the_truth_through_the_frozen_dates(rng):
    t, truth, pairs, d, s, ok = _record(30, 20, rng, noise=False)
    vals, _ = _windowed(t, pairs, d, s, ok, window=5)
    np.testing.assert_allclose(vals, truth, atol=1e-9)      # round-off only


def test_a_chain_windowed_is_its_running_sum_and_random_walk_sigma(rng):
    """Consecutive pairs have no redundancy: the windowed values and σ are the whole solve's
    (to round-off, 1e-9 mm), σ the running √Σσ² — the frozen error carried exactly."""
    T, N = 20, 15
    t = np.arange(T, dtype=float)
    pairs = pairs_for(T, "consecutive")
    d = rng.normal(0, 2, size=(len(pairs), N, 3))
    s = rng.uniform(1, 3, size=(len(pairs), N))
    ok = np.ones(s.shape, bool)
    full = solve_network(t, pairs, d, s, ok)
    vals, sig = _windowed(t, pairs, d, s, ok, window=4, reach=3)
    np.testing.assert_allclose(vals, full.disp_mm, atol=1e-9)
    np.testing.assert_allclose(sig, full.sigma_mm, rtol=1e-9, atol=1e-12)


def test_a_window_of_ten_dates_is_the_whole_solve_to_a_fraction_of_the_noise(rng):
    """60 dates, k = 3, σ = 2 mm per pair: the windowed values differ from the whole solve's
    by less than 1 % of σ (measured 0.1 %); their error against the truth is the same to
    1 %. The stated σ is conservative: above the whole solve's, by less than 30 % (measured
    ≈ 16 %: the frozen errors taken as independent increments)."""
    t, truth, pairs, d, s, ok = _record(60, 300, rng)
    full = solve_network(t, pairs, d, s, ok)
    vals, sig = _windowed(t, pairs, d, s, ok, window=10)
    assert np.median(np.abs(vals - full.disp_mm)) < 0.01 * 2.0
    e_w = np.sqrt(np.mean((vals[-1] - truth[-1]) ** 2))
    e_f = np.sqrt(np.mean((full.disp_mm[-1] - truth[-1]) ** 2))
    assert e_w == pytest.approx(e_f, rel=0.01)
    ratio = np.median(sig[1:] / full.sigma_mm[1:])
    assert 1.0 <= ratio < 1.3, ratio


def test_the_window_ties_a_gap_a_restart_and_a_new_node_to_the_record(rng):
    """Noise-free pairs with, inside the window: a node whose pairs of one date are filtered
    (interpolated, exact at constant velocity), a node that restarts (0 at its restart, the
    truth since then), a node first measured in the window (0 on the window's first date,
    NaN before) and a node whose last dates have no pair (it continues its velocity)."""
    T, N = 16, 4
    t = np.arange(T, dtype=float)
    vel = np.array([[1.0, -2.0, 0.5]] * N)
    truth = vel[None] * t[:, None, None]
    pairs = pairs_for(T, "network", k=3)
    d = np.stack([truth[j] - truth[i] for i, j in pairs])
    s = np.full(d.shape[:2], 1.0)
    ok = np.ones(d.shape[:2], bool)
    ij = np.array(pairs)
    ok[(ij == 12).any(axis=1), 0] = False            # node 0: date 12 unconnected
    restart = np.array([0, 11, 0, 0])                 # node 1: restarts at date 11
    ok[(ij[:, 1] < 12), 2] = False                    # node 2: measured from date 12 on
    ok[(ij[:, 1] >= 14), 3] = False                   # node 3: its last two dates without pair
    F = 10                                            # dates 0…9 frozen
    fd = np.where(np.arange(N)[None, :, None] == 2, np.nan, truth[:F])
    fs = np.where(np.arange(N)[None, :] == 2, np.nan, np.full((F, N), 0.1))
    sol = solve_window(t, pairs, d, s, ok, fd, fs, restart=restart)
    x = sol.disp_mm
    np.testing.assert_allclose(x[F:, 0], truth[F:, 0], atol=1e-9)
    assert sol.interpolated[12, 0] and not sol.interpolated[13, 0]
    np.testing.assert_allclose(x[F:11, 1], truth[F:11, 1], atol=1e-9)
    np.testing.assert_allclose(x[11:, 1], truth[11:, 1] - truth[11, 1], atol=1e-9)
    assert sol.start[11, 1]
    # node 2's pairs into date 12 reach back to the window's first date: its record starts
    # there (the frozen dates keep no value)
    assert np.isnan(x[:F, 2]).all() and sol.start[F, 2]
    np.testing.assert_allclose(x[F:, 2], truth[F:, 2] - truth[F, 2], atol=1e-9)
    np.testing.assert_allclose(x[F:, 3], truth[F:, 3], atol=1e-9)   # continued velocity
    assert sol.measured.all()
    # the frozen dates are the values given
    assert np.array_equal(x[:F, 0], truth[:F, 0]) and np.isfinite(sol.sigma_mm[F:, 0]).all()


def test_bad_frozen_arrays_are_named(rng):
    t, _, pairs, d, s, ok = _record(6, 5, rng)
    with pytest.raises(ValueError, match="frozen_disp_mm must have shape"):
        solve_window(t, pairs, d, s, ok, np.zeros((2, 4, 3)), np.zeros((2, 4)))
    with pytest.raises(ValueError, match="leave no date"):
        solve_window(t, pairs, d, s, ok, np.zeros((6, 5, 3)), np.zeros((6, 5)))
