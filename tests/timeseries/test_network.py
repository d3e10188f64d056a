"""The cumulative time series: known synthetic motion through the three pairing strategies."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.timeseries import pairs_for, solve_network


def _truth(t, n_nodes, rng):
    """Cumulative truth (T, N, 3): each node at its own velocity (mm/day) with acceleration."""
    vel = rng.uniform(-5, 5, size=(n_nodes, 3))
    acc = rng.uniform(-0.05, 0.05, size=(n_nodes, 3))
    tt = (t - t[0])[:, None, None]
    return vel[None] * tt + 0.5 * acc[None] * tt ** 2


def _observe(truth, pairs, sigma, rng, noise=True):
    d = np.stack([truth[j] - truth[i] for i, j in pairs])
    if noise:
        d = d + rng.normal(0, sigma, size=d.shape)
    return d


def test_pairs_of_each_strategy():
    assert pairs_for(4, "consecutive") == [(0, 1), (1, 2), (2, 3)]
    assert pairs_for(4, "network", k=2) == [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3)]
    assert pairs_for(5, "reference", epoch_starts=[3]) == [(0, 1), (0, 2), (0, 3), (3, 4)]
    with pytest.raises(ValueError, match="pairing"):
        pairs_for(3, "random")


@pytest.mark.parametrize("pairing", ["consecutive", "reference", "network"])
def test_noise_free_pairs_give_the_truth_exactly(pairing, rng):
    t = np.cumsum(rng.uniform(0.5, 3.0, size=12))
    truth = _truth(t, 40, rng)
    pairs = pairs_for(len(t), pairing, k=3)
    d = _observe(truth, pairs, 0, rng, noise=False)
    sol = solve_network(t, pairs, d, np.full(d.shape[:2], 2.0), np.ones(d.shape[:2], bool))
    # exact up to floating-point round-off (1e-9 mm)
    np.testing.assert_allclose(sol.disp_mm, truth, atol=1e-9)
    assert not sol.interpolated.any()
    assert sol.start[0].all() and not sol.start[1:].any()


def test_the_redundant_network_does_not_random_walk(rng):
    """60 dates, σ = 3 mm per pair: the chain's end error grows as √T·σ, the network's less."""
    t = np.arange(60, dtype=float)
    truth = _truth(t, 400, rng)
    err = {}
    for pairing in ("consecutive", "network"):
        pairs = pairs_for(len(t), pairing, k=4)
        d = _observe(truth, pairs, 3.0, rng)
        sol = solve_network(t, pairs, d, np.full(d.shape[:2], 3.0), np.ones(d.shape[:2], bool))
        e = sol.disp_mm[-1] - truth[-1]
        err[pairing] = float(np.sqrt(np.mean(e ** 2)))
        # the stated 1σ matches the scatter within 15 % (400 nodes × 3 components)
        assert err[pairing] == pytest.approx(float(np.median(sol.sigma_mm[-1])), rel=0.15)
    # chain: √59·3 ≈ 23 mm; a k = 4 network ties each date to 4 others: well under half of it
    assert err["consecutive"] == pytest.approx(3.0 * np.sqrt(59), rel=0.15)
    assert err["network"] < 0.5 * err["consecutive"]


def test_a_bad_pair_is_outvoted_in_the_network_but_not_in_the_chain(rng):
    t = np.arange(20, dtype=float)
    truth = _truth(t, 50, rng)
    res = {}
    for pairing in ("consecutive", "network"):
        pairs = pairs_for(len(t), pairing, k=3)
        d = _observe(truth, pairs, 0.5, rng)
        d[pairs.index((9, 10))] += 40.0          # one pair 40 mm wrong everywhere
        sol = solve_network(t, pairs, d, np.full(d.shape[:2], 0.5), np.ones(d.shape[:2], bool))
        res[pairing] = float(np.abs(sol.disp_mm[-1] - truth[-1]).mean())
    assert res["consecutive"] > 39.0             # the chain carries the whole error
    assert res["network"] < 0.3 * res["consecutive"]


def test_a_filtered_pair_is_interpolated_in_time_and_flagged(rng):
    """Constant velocity: the interpolated step is exact; only the node that lost the pair and
    only the date of the lost step are flagged."""
    t = np.array([0.0, 1.0, 2.0, 4.0, 5.0, 7.0])
    vel = np.array([[3.0, -2.0, 1.0], [1.0, 1.0, -1.0]])
    truth = (t - t[0])[:, None, None] * vel[None]
    pairs = pairs_for(len(t), "consecutive")
    d = _observe(truth, pairs, 0, rng, noise=False)
    valid = np.ones((len(pairs), 2), bool)
    valid[2, 0] = False                          # node 0 lost the pair (2, 3): dates 2 → 4
    sol = solve_network(t, pairs, d, np.full(d.shape[:2], 1.0), valid)
    np.testing.assert_allclose(sol.disp_mm, truth, atol=1e-9)
    assert sol.interpolated[:, 0].tolist() == [False, False, False, True, False, False]
    assert not sol.interpolated[:, 1].any()
    # the interpolated step adds uncertainty that the later dates keep
    assert sol.sigma_mm[3, 0] > sol.sigma_mm[3, 1]


@pytest.mark.parametrize("lost", [1, 2, 3])
def test_the_last_dates_without_data_continue_the_last_velocity(lost, rng):
    """A node whose pairs fail on the record's last ``lost`` dates (a network whose long pairs
    bridge the gap: 18 MP site, a node lost for its last 2 dates of 16): constant velocity, so
    the continuation is exact, and σ grows to a few times the measured dates'. Before, two or
    more such dates made the normal matrix singular (the continued velocity was free):
    arbitrary values and σ ≈ 5·10⁸ mm."""
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 8.0, 15.0])
    vel = np.array([[3.0, -2.0, 1.0], [1.0, 1.0, -1.0]])
    truth = (t - t[0])[:, None, None] * vel[None]
    pairs = pairs_for(len(t), "network", k=3)
    d = _observe(truth, pairs, 0, rng, noise=False)
    valid = np.ones((len(pairs), 2), bool)
    first_lost = len(t) - lost
    for q, (i, j) in enumerate(pairs):
        if j >= first_lost:
            valid[q, 0] = False                  # node 0: no pair reaches its last dates
    sol = solve_network(t, pairs, d, np.full(d.shape[:2], 1.0), valid)
    # exact up to round-off of the normal equations (1e-9 mm)
    np.testing.assert_allclose(sol.disp_mm, truth, atol=1e-9)
    assert sol.interpolated[first_lost:, 0].all() and not sol.interpolated[:first_lost, 0].any()
    assert not sol.interpolated[:, 1].any()
    # the continuation costs uncertainty, a few times the measured dates' (here up to ~10×),
    # not the ~1e8× of a singular solve
    assert np.all(sol.sigma_mm[first_lost:, 0] > sol.sigma_mm[first_lost - 1, 0])
    assert np.all(sol.sigma_mm[:, 0] < 100.0 * np.nanmax(sol.sigma_mm[:, 1]))


def test_a_node_with_no_valid_pair_is_never_interpolated():
    t = np.arange(4, dtype=float)
    pairs = pairs_for(4, "consecutive")
    d = np.ones((3, 2, 3))
    valid = np.array([[True, False]] * 3)
    sol = solve_network(t, pairs, d, np.ones((3, 2)), valid)
    assert np.isnan(sol.disp_mm[:, 1]).all() and not sol.interpolated[:, 1].any()
    assert sol.measured.tolist() == [True, False]


def test_a_restart_re_references_the_node_at_the_new_epoch(rng):
    """Node 1's ground changed at date 3: its record restarts at 0 there; node 0 carries on."""
    t = np.arange(6, dtype=float)
    truth = _truth(t, 2, rng)
    pairs = pairs_for(len(t), "network", k=2)
    d = _observe(truth, pairs, 0, rng, noise=False)
    sol = solve_network(t, pairs, d, np.ones(d.shape[:2]), np.ones(d.shape[:2], bool),
                        restart=np.array([0, 3]))
    np.testing.assert_allclose(sol.disp_mm[:, 0], truth[:, 0], atol=1e-9)
    np.testing.assert_allclose(sol.disp_mm[:3, 1], truth[:3, 1], atol=1e-9)
    np.testing.assert_allclose(sol.disp_mm[3:, 1], truth[3:, 1] - truth[3, 1], atol=1e-9)
    assert sol.start[:, 1].tolist() == [True, False, False, True, False, False]


def test_velocity_is_the_step_over_its_period():
    t = np.array([0.0, 2.0, 3.0])
    truth = np.array([[[0, 0, 0]], [[4, 0, 0]], [[4, 3, 0]]], dtype=float)
    pairs = pairs_for(3, "consecutive")
    d = np.stack([truth[j] - truth[i] for i, j in pairs])
    sol = solve_network(t, pairs, d, np.ones((2, 1)), np.ones((2, 1), bool))
    v = sol.velocity_mm_d(t)
    assert np.isnan(v[0, 0]) and v[1, 0] == pytest.approx(2.0) and v[2, 0] == pytest.approx(3.0)


def test_bad_shapes_are_named():
    with pytest.raises(ValueError, match="disp_mm must have shape"):
        solve_network([0, 1], [(0, 1)], np.zeros((2, 3, 3)), np.zeros((1, 3)),
                      np.ones((1, 3), bool))
    with pytest.raises(ValueError, match="strictly increasing"):
        solve_network([1, 0], [(0, 1)], np.zeros((1, 3, 3)), np.ones((1, 3)),
                      np.ones((1, 3), bool))
    with pytest.raises(ValueError, match="pair"):
        solve_network([0, 1], [(1, 0)], np.zeros((1, 3, 3)), np.ones((1, 3)),
                      np.ones((1, 3), bool))


def test_node_weighting_outvotes_one_nodes_bad_pair_that_pair_weighting_keeps(rng):
    """One node has a 30 mm error in one pair and says so (its σ there is 10× its others');
    the other nodes of that pair are fine, so the pair's median σ is unchanged. Weighting by
    the node's own σ moves that node's series 25× less than weighting by the pair's σ;
    the other nodes get the same answer either way (a tolerance of 1e-9 mm: round-off)."""
    t = np.arange(12, dtype=float)
    truth = _truth(t, 30, rng)
    pairs = pairs_for(len(t), "network", k=3)
    d = _observe(truth, pairs, 0, rng, noise=False)
    sig = np.full(d.shape[:2], 1.0)
    q = pairs.index((5, 6))
    d[q, 0] += 30.0
    sig[q, 0] = 10.0
    ok = np.ones(d.shape[:2], bool)
    err = {}
    for weighting in ("pair", "node"):
        sol = solve_network(t, pairs, d, sig, ok, weighting=weighting)
        err[weighting] = float(np.abs(sol.disp_mm[:, 0] - truth[:, 0]).max())
        np.testing.assert_allclose(sol.disp_mm[:, 1:], truth[:, 1:], atol=1e-9)
    assert err["pair"] > 5.0
    assert err["node"] < err["pair"] / 25.0


def test_node_weighting_gives_each_node_the_sigma_of_its_own_pairs(rng):
    """σ of the series from the node's own σ: a node measured twice as precisely in every pair
    has half the series σ (exact: the normal matrix scales with 1/σ²), and its stated σ matches
    the scatter of 400 noisy nodes within 15 %."""
    t = np.arange(20, dtype=float)
    truth = _truth(t, 400, rng)
    pairs = pairs_for(len(t), "network", k=3)
    sig = np.where(np.arange(400) < 200, 1.0, 2.0)[None, :].repeat(len(pairs), axis=0)
    noise = rng.normal(size=(len(pairs), 400, 3)) * sig[..., None]
    d = np.stack([truth[j] - truth[i] for i, j in pairs]) + noise
    sol = solve_network(t, pairs, d, sig, np.ones(sig.shape, bool), weighting="node")
    np.testing.assert_allclose(sol.sigma_mm[1:, 200], 2.0 * sol.sigma_mm[1:, 0], rtol=1e-9)
    for nodes in (slice(0, 200), slice(200, 400)):
        e = sol.disp_mm[-1, nodes] - truth[-1, nodes]
        assert np.sqrt(np.mean(e ** 2)) == pytest.approx(
            float(np.median(sol.sigma_mm[-1, nodes])), rel=0.15)


def test_an_unknown_weighting_is_named():
    with pytest.raises(ValueError, match="weighting"):
        solve_network([0, 1], [(0, 1)], np.zeros((1, 1, 3)), np.ones((1, 1)),
                      np.ones((1, 1), bool), weighting="median")
