"""The run's bulk rows: a pair's node rows written column by column and the arrays the series
takes from the pairs just written (not read back), the series of some nodes only."""

from __future__ import annotations

import dataclasses

import numpy as np

from diphorm.core.pipeline._unit import PairOutcome, PairTask
from diphorm.core.store import Store
from diphorm.core.store import _monitoring as ms

CRS = "EPSG:32633"


def _outcome(n=7):
    task = PairTask(camera_id="cam1", ref_image="a.jpg", later_image="b.jpg", ref_path="a",
                    later_path="b", camera_file="c", depth_dir="d", epoch="e0", aoi_mask=None,
                    stable_mask=None, mask_space="undistorted")
    rng = np.random.default_rng(4)
    d = rng.normal(size=(n, 3))
    d[1] = np.nan                               # no depth
    d[2, 0] = np.inf                            # a value the store cannot hold: NULL
    sig = rng.uniform(0.1, 1.0, n).astype(np.float32)
    sig[3] = np.nan
    status = np.array(["ok", "no_depth", "ok", "low_ncc", "ok", "masked", "theta"][:n])
    return PairOutcome(task=task, status="done", u=rng.normal(size=n), v=rng.normal(size=n),
                       ncc=rng.uniform(0.7, 1.0, n).astype(np.float32), sigma=rng.uniform(size=n),
                       node_status=status, d_mm=d, sigma_mm=sig)


def test_pair_rows_hold_each_value_and_the_arrays_at_hand_equal_those_read_back(tmp_path):
    out = _outcome()
    with Store.open(tmp_path / "s.gpkg", crs=CRS) as store:
        pid = ms.write_pair(store, out, "2023-01-01T00:00:00Z", "2023-01-02T00:00:00Z", "s1",
                            "2023-01-03T00:00:00Z")
        rows = store.query("SELECT node_id, u_px, ncc, status, de_mm, sigma_mm FROM pair_nodes "
                           "WHERE pair_id = ? ORDER BY node_id", (pid,))
        assert [r[0] for r in rows] == list(range(7))
        # each value as the element-by-element conversion gave it: NaN and ±inf are NULL
        assert [r[1] for r in rows] == [float(x) for x in out.u]
        assert [r[2] for r in rows] == [float(x) for x in out.ncc]
        assert [r[3] for r in rows] == list(out.node_status)
        assert rows[1][4] is None and rows[2][4] is None and rows[3][5] is None
        assert rows[0][4] == float(out.d_mm[0, 0])
        read = ms.pair_arrays(store, [pid], 9)
        known = ms.pair_arrays(store, [pid], 9, known={pid: ms.pair_node_arrays(out)})
    for a, b in zip(read, known):
        assert a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    status, d, sig = known
    assert list(status[0, 7:]) == ["missing", "missing"] and np.isnan(d[0, 7:]).all()
    assert np.isnan(d[0, 2, 0]) and d[0, 2, 1] == out.d_mm[2, 1]


def test_an_outcome_without_nodes_gives_no_arrays():
    out = _outcome()
    out.node_status = None
    assert ms.pair_node_arrays(out) is None


def test_series_table_of_some_nodes(tmp_path):
    with Store.open(tmp_path / "s.gpkg", crs=CRS) as store:
        rows = [("cam1", n, "e0", f"2023-01-0{t}T00:00:00Z", f"2023-01-0{t}", float(n + t),
                 0.0, 0.0, float(n + t), 0.1, None, 0, 0, "ok", "network")
                for n in range(5) for t in (1, 2)]
        ms.write_series(store, "cam1", "network", rows)
        every = ms.series_table(store, "cam1")
        some = ms.series_table(store, "cam1", node_ids=np.array([3, 1]))
        none = ms.series_table(store, "cam1", node_ids=[])
    assert list(some["node_id"]) == [1, 1, 3, 3]
    assert list(some["de_mm"]) == [2.0, 3.0, 4.0, 5.0]
    keep = np.isin(every["node_id"], [1, 3])
    for k, v in some.items():
        a, b = np.asarray(every[k])[keep], np.asarray(v)
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), k
    assert len(none["node_id"]) == 0


def test_the_kept_pair_arrays_are_those_of_the_store_and_follow_a_replaced_pair(tmp_path):
    """A pair's arrays kept in the cache folder load as the store's rows read back; a corrupt
    file is read from the store again; a pair row written again (failed, computed anew) gets
    another file, the old one removed."""
    out = _outcome()
    cache = tmp_path / "pairs"
    with Store.open(tmp_path / "s.gpkg", crs=CRS) as store:
        pid = ms.write_pair(store, out, "2023-01-01T00:00:00Z", "2023-01-02T00:00:00Z", "s1",
                            "2023-01-03T00:00:00Z")
        read = ms.pair_arrays(store, [pid], 9, with_ncc=True)
        first = ms.pair_arrays(store, [pid], 9, with_ncc=True, cache_dir=cache)
        files = list(cache.glob("*.npz"))
        assert len(files) == 1
        # the store's rows are not read when the file is there: a changed row does not show
        store._conn.execute("UPDATE pair_nodes SET de_mm = 99 WHERE pair_id = ?", (pid,))
        kept = ms.pair_arrays(store, [pid], 9, with_ncc=True, cache_dir=cache)
        files[0].write_bytes(b"not a npz")
        again = ms.pair_arrays(store, [pid], 9, with_ncc=True, cache_dir=cache)
        assert np.nanmax(again[1]) == 99
        out2 = _outcome()
        out2.d_mm = out2.d_mm + 1.0
        pid2 = ms.write_pair(store, out2, "2023-01-01T00:00:00Z", "2023-01-02T00:00:00Z",
                             "s1", "2023-01-04T00:00:00Z")
        known = ms.pair_arrays(store, [pid2], 9, with_ncc=True, cache_dir=cache,
                               known={pid2: ms.pair_node_arrays(out2)})
        loaded = ms.pair_arrays(store, [pid2], 9, with_ncc=True, cache_dir=cache)
    for a, b, c in zip(read, first, kept):
        assert a.dtype == b.dtype == c.dtype and a.shape == b.shape == c.shape
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
        assert np.array_equal(a, c, equal_nan=a.dtype.kind == "f")
    for a, b in zip(known, loaded):
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    assert np.array_equal(loaded[1], read[1] + 1.0, equal_nan=True)
    assert len(list(cache.glob(f"pair{pid}_*.npz"))) == int(pid2 == pid)
    assert len(list(cache.glob(f"pair{pid2}_*.npz"))) == 1


def test_series_grid_and_node_positions_by_epoch(tmp_path):
    """The ROI nodes' series as dense arrays: a node's missing date, NULL values, restarts."""
    with Store.open(tmp_path / "s.gpkg", crs=CRS) as store:
        rows = [("cam1", n, "e1" if t == 3 and n == 2 else "e0", f"2023-01-0{t}T00:00:00Z",
                 f"2023-01-0{t}", float(n + t), None if n == 4 else 0.5, 0.0, None, 0.1, None,
                 0, int(t == 3 and n == 2), "ok" if n != 3 else "masked", "network")
                for n in range(5) for t in (1, 2, 3) if (n, t) != (1, 2)]
        ms.write_series(store, "cam1", "network", rows)
        g = ms.series_grid(store, "cam1", [4, 1, 2, 2, 7])
        empty = ms.series_grid(store, "cam1", [])
        xyz = np.array([[1.0, 2.0, 3.0], [np.nan, np.nan, np.nan]])
        ms.write_nodes(store, "cam1", "e0", [5.0, 6.0], [7.0, 8.0], xyz, [40.0, 50.0],
                       [0.1, 0.1], [1, 0], [0, 0], [0, 0])
        ms.write_nodes(store, "cam1", "e1", [5.0], [7.0], xyz[:1] + 1, [40.0], [0.1], [1],
                       [0], [0])
        pos = ms.node_positions_by_epoch(store, "cam1")
    assert g["times"] == [f"2023-01-0{t}T00:00:00Z" for t in (1, 2, 3)]
    assert list(g["node_id"]) == [1, 2, 4]
    assert g["present"].tolist() == [[True] * 3, [False, True, True], [True] * 3]
    assert g["disp"][0, :, 0].tolist() == [2.0, 3.0, 5.0] and np.isnan(g["disp"][1, 0]).all()
    assert np.isnan(g["disp"][:, 2, 1]).all() and np.isnan(g["mag"]).all()
    assert g["restart"].tolist() == [[False] * 3, [False] * 3, [False, True, False]]
    assert g["epoch"][2].tolist() == ["e0", "e1", "e0"] and g["status"][1, 0] == ""
    assert empty["times"] == [] and empty["disp"].shape == (0, 0, 3)
    assert sorted(pos) == ["e0", "e1"] and pos["e0"][0].tolist() == [0, 1]
    assert np.array_equal(pos["e0"][1], xyz, equal_nan=True)
    assert pos["e1"][1].tolist() == [[2.0, 3.0, 4.0]]


def test_coded_pair_arrays_are_the_pair_arrays_with_status_codes_and_chosen_nodes(tmp_path):
    """The statuses as codes into a sorted vocabulary give back the strings pair_arrays reads,
    for pairs at hand, kept in files and read from the store; the values are those of the
    nodes chosen (here: the nodes some pair measured), column for column."""
    outs = [_outcome(), _outcome()]
    outs[1].node_status = np.array(["theta", "ok", "masked", "ok", "low_ncc", "masked", "ok"])
    outs[1].d_mm = outs[1].d_mm + 2.0
    outs[1].task = dataclasses.replace(outs[1].task, later_image="c.jpg")
    cache = tmp_path / "pairs"
    with Store.open(tmp_path / "s.gpkg", crs=CRS) as store:
        pids = [ms.write_pair(store, o, "2023-01-01T00:00:00Z", f"2023-01-0{k + 2}T00:00:00Z",
                              "s1", "2023-01-05T00:00:00Z") for k, o in enumerate(outs)]
        full = ms.pair_arrays(store, pids, 9, with_ncc=True)
        known = {pids[0]: ms.pair_node_arrays(outs[0])}

        def measured(vocab, codes):
            return (codes == int(np.flatnonzero(vocab == "ok")[0])).any(axis=0)

        for kw in ({}, {"known": known, "cache_dir": cache}, {"cache_dir": cache}):
            c = ms.coded_pair_arrays(store, pids, 9, values_of=measured, **kw)
            assert list(c.vocab) == sorted(c.vocab) and c.codes.dtype == np.int8
            assert np.array_equal(c.vocab[c.codes], full[0])
            assert list(c.nodes) == [0, 1, 2, 3, 4, 6]       # node 5: masked in both
            for a, b in zip((c.d_mm, c.sigma_mm, c.ncc), full[1:]):
                assert np.array_equal(a, b[:, c.nodes], equal_nan=True)
            assert c.code("ok") == list(c.vocab).index("ok") and c.code("collapse") == -1
        every = ms.coded_pair_arrays(store, pids, 9)
        none = ms.coded_pair_arrays(store, [], 9)
    assert np.array_equal(every.nodes, np.arange(9))
    assert np.array_equal(every.d_mm, full[1], equal_nan=True)
    assert none.codes.shape == (0, 9) and none.d_mm.shape == (0, 9, 3)
