"""The run's bulk rows: a pair's node rows written column by column and the arrays the series
takes from the pairs just written (not read back), the series of some nodes only."""

from __future__ import annotations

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
