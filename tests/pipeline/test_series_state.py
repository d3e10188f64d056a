"""What the series step keeps per pair and node: statuses as codes, the values of the measured
nodes only, and the series cache of the nodes that have values — each the same numbers as the
whole arrays gave."""

from __future__ import annotations

import numpy as np

from diphorm.core.pipeline._run import _cache_series, _cached_series, _never_status
from diphorm.core.timeseries import pairs_for, solve_network


def _never_from_strings(status):
    """The most frequent status of each node, ties to the first in alphabetical order — as
    the series step computed it from the (P, N) strings (the reference)."""
    P, N = status.shape
    vals, codes = np.unique(status, return_inverse=True)
    counts = np.zeros((vals.size, N), np.int64)
    np.add.at(counts, (codes.reshape(P, N), np.arange(N)[None, :]), 1)
    return vals[np.argmax(counts, axis=0)]


def test_the_never_status_from_codes_is_the_one_from_the_strings():
    """Random statuses with many ties (4 pairs, 5 statuses): the same status for every node."""
    names = np.array(["masked", "missing", "no_depth", "ok", "theta"])
    rng = np.random.default_rng(8)
    for P in (1, 2, 4, 7):
        codes = rng.integers(0, names.size, size=(P, 500)).astype(np.int8)
        assert np.array_equal(_never_status(names, codes), _never_from_strings(names[codes]))
    assert list(_never_status(names, np.zeros((0, 3), np.int8))) == ["missing"] * 3


def test_the_network_of_the_measured_nodes_alone_gives_their_numbers_bit_for_bit():
    """The series step solves the nodes some pair measured only: their solution (values, σ,
    flags) is the whole grid's, column for column, to the last bit — with gaps, transient
    cells and restarts among them."""
    rng = np.random.default_rng(11)
    T, N = 9, 400
    pairs = pairs_for(T, "network", k=3)
    t = np.cumsum(rng.uniform(0.5, 2.0, T))
    d = rng.normal(size=(len(pairs), N, 3))
    sig = rng.uniform(0.05, 0.5, (len(pairs), N))
    valid = rng.random((len(pairs), N)) < 0.85
    valid[:, ::3] = False                          # a third of the grid never measured
    transient = rng.random((T, N)) < 0.05
    restart = np.where(rng.random(N) < 0.1, 5, 0)
    whole = solve_network(t, pairs, d, sig, valid, restart=restart, transient=transient)
    cols = np.flatnonzero(valid.any(axis=0))
    part = solve_network(t, pairs, d[:, cols], sig[:, cols], valid[:, cols],
                         restart=restart[cols], transient=transient[:, cols])
    assert part.n_patterns == whole.n_patterns
    for name in ("disp_mm", "sigma_mm", "interpolated", "start"):
        a, b = getattr(whole, name), getattr(part, name)
        assert np.array_equal(a[:, cols], b, equal_nan=True)
    rest = np.setdiff1d(np.arange(N), cols)
    assert np.isnan(whole.disp_mm[:, rest]).all() and not whole.measured[rest].any()
    assert not whole.start[:, rest].any() and not whole.interpolated[:, rest].any()


def test_the_series_cache_keeps_the_nodes_with_values_and_reads_back_the_whole(tmp_path):
    """The cache file holds the values of the nodes that have one; read back, it is the whole
    (T, N, 6) array (NaN elsewhere); a file of another key or pairing, with node ids beyond the
    grid, or of the former layout (every node) read as such."""
    T, N = 3, 50
    vals = np.full((T, N, 6), np.nan)
    vals[:, [2, 7, 40]] = np.arange(T * 3 * 6, dtype=float).reshape(T, 3, 6)
    flags = np.zeros((T, N, 4), np.int8)
    flags[:, :, 1] = 2
    path = tmp_path / "series" / "cam1.npz"
    times = ["2023-01-01T00:00:00Z", "2023-01-02T00:00:00Z", "2023-01-03T00:00:00Z"]
    _cache_series(path, "k1", "network", times, vals, flags, ["masked", "ok"], ["e0"])
    with np.load(path) as z:
        assert list(z["cols"]) == [2, 7, 40] and z["vals"].shape == (T, 3, 6)
    c = _cached_series(path, "k1", N, "network")
    assert np.array_equal(c["vals"], vals, equal_nan=True)
    assert np.array_equal(c["flags"], flags) and list(c["times"]) == times
    assert _cached_series(path, "k2", N, "network") is None
    assert _cached_series(path, "k1", N, "consecutive") is None
    assert _cached_series(path, "k1", 40, "network") is None       # node 40 beyond the grid
    np.savez(path, key=np.array("k1"), pairing=np.array("network"), times=np.array(times),
             vals=vals, flags=flags, status_vocab=np.array(["masked", "ok"]),
             epoch_vocab=np.array(["e0"]))
    old = _cached_series(path, "k1", N, "network")
    assert np.array_equal(old["vals"], vals, equal_nan=True)
