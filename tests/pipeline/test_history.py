"""The click → history data: a node's series, a ROI's mean, the nearest RTS target, the CSV.

The store is written with the store API and known values (no run), so every number below is
exact; comparisons use 1e-9 mm (floating point of a mean of a few values) unless stated.
:func:`make_history_site` is also used by tests/qgis/test_history_dock.py.
"""

from __future__ import annotations

import csv
import datetime as dt
import math
from pathlib import Path

import numpy as np
import pytest

from diphorm.core.pipeline import _history as hist
from diphorm.core.store import Store

CRS = "EPSG:32633"
X0, Y0, Z0 = 500000.0, 4500000.0, 100.0
SPACING = 2.0
TIMES = [f"2024-01-0{d}T12:00:00Z" for d in range(1, 6)]
INTERPOLATED_DAY = 2        # index into TIMES
MASKED_NODE = 8             # masked on every date: no usable value, not clickable
MASKED_DAY_OF_NODE4 = 3     # node 4 is masked on this date only
RESTART_DAY = 3             # every node restarts (a new surface) on this date
TARGET_OFFSET = (1.0, 0.0)  # the RTS target, m from node 4


def node_xy(k: int) -> tuple[float, float]:
    """Nodes 0…8 on a 3 × 3 grid, 2 m apart (node k at column k % 3, row k // 3)."""
    return X0 + SPACING * (k % 3), Y0 + SPACING * (k // 3)


def node_value(k: int, i: int) -> tuple[float, float, float, float]:
    """Known series of node k on date i: ``de, dn, dz, sigma`` (mm)."""
    return 1.0 * k * i, -0.5 * i, 0.1 * k * i, 0.5 + 0.1 * k


def node_status(k: int, i: int) -> str:
    if k == MASKED_NODE or (k == 4 and i == MASKED_DAY_OF_NODE4):
        return "masked"
    return "interpolated" if i == INTERPOLATED_DAY else "ok"


def make_history_site(root: Path, with_targets: bool = True) -> Path:
    """A site folder with a store (cam1, epoch e0, the 3 × 3 nodes and their series), a
    site.toml and, optionally, one RTS target 1 m east of node 4 moving 2 mm/day east."""
    root.mkdir(parents=True, exist_ok=True)
    store_path = root / "diphorm.gpkg"
    from diphorm.core.store._monitoring import write_nodes, write_series

    with Store.open(store_path, crs=CRS) as store:
        n = 9
        xyz = np.array([[*node_xy(k), Z0] for k in range(n)])
        write_nodes(store, "cam1", "e0", np.arange(n) * 10.0, np.zeros(n), xyz,
                    np.full(n, 30.0), np.full(n, 0.01), np.ones(n, bool), np.zeros(n, bool),
                    np.zeros(n, bool))
        rows = []
        for k in range(n):
            for i, t in enumerate(TIMES):
                de, dn, dz, s = node_value(k, i)
                st = node_status(k, i)
                mag = math.sqrt(de * de + dn * dn + dz * dz)
                if st == "masked":
                    de = dn = dz = mag = None
                rows.append(("cam1", k, "e0", t, t[:10], de, dn, dz, mag, s, None,
                             int(i == INTERPOLATED_DAY), int(i == RESTART_DAY), st, "daily"))
        write_series(store, "cam1", "daily", rows)
    toml = ['crs = "EPSG:32633"', 'timezone = "UTC"', "[[cameras]]", 'id = "cam1"',
            'file = "cam1.json"']
    if with_targets:
        import geopandas as gpd
        from shapely.geometry import Point

        tx, ty = node_xy(4)
        tx, ty = tx + TARGET_OFFSET[0], ty + TARGET_OFFSET[1]
        gpd.GeoDataFrame({"id": ["T1", "T2"]},
                         geometry=[Point(tx, ty, Z0), Point(X0 + 500.0, Y0, Z0)],
                         crs=CRS).to_file(root / "targets.gpkg", driver="GPKG")
        lines = ["target_id,datetime,E,N,H"]
        for d in range(7):  # 2023-12-31 … 2024-01-06 at 00:00 UTC, +2 mm/day east
            t = (dt.datetime(2023, 12, 31, tzinfo=dt.timezone.utc) + dt.timedelta(days=d))
            lines.append(f"T1,{t:%Y-%m-%dT%H:%M:%SZ},{tx + 0.002 * d:.4f},{ty:.4f},{Z0:.4f}")
            lines.append(f"T2,{t:%Y-%m-%dT%H:%M:%SZ},{X0 + 500.0:.4f},{Y0:.4f},{Z0:.4f}")
        (root / "rts.csv").write_text("\n".join(lines) + "\n")
        toml += ["[targets]", 'points = "targets.gpkg"', 'series = "rts.csv"', 'id_field = "id"']
    (root / "site.toml").write_text("\n".join(toml) + "\n")
    return root


@pytest.fixture
def site(tmp_path):
    return make_history_site(tmp_path / "site")


@pytest.fixture
def store(site):
    with Store.open(site / "diphorm.gpkg", create=False) as s:
        yield s


def test_node_index_has_the_positions_and_spacing(store):
    index = hist.node_index(store)
    assert index.node_id.tolist() == list(range(9))
    assert set(index.camera.tolist()) == {"cam1"}
    assert index.x.tolist() == [node_xy(k)[0] for k in range(9)]
    assert index.y.tolist() == [node_xy(k)[1] for k in range(9)]
    assert index.spacing_m == pytest.approx(SPACING, abs=1e-9)


def test_nearest_node_within_tolerance(store):
    index = hist.node_index(store)
    x, y = node_xy(4)
    assert hist.nearest_node(store, index, x + 0.3, y - 0.4, tolerance_m=1.0) == \
        ("cam1", 4, pytest.approx(0.5, abs=1e-9))
    assert hist.nearest_node(store, index, x + 50, y, tolerance_m=3.0) is None
    # the masked node is never picked: the click beside it goes to its neighbour within 2 m
    mx, my = node_xy(MASKED_NODE)
    assert hist.nearest_node(store, index, mx, my, tolerance_m=1.0) is None
    assert hist.nearest_node(store, index, mx, my, tolerance_m=2.5)[1] in (5, 7)


def test_node_history_has_the_stored_values(store):
    h = hist.node_history(store, "cam1", 4)
    assert h.time_utc == TIMES and h.label == "cam1 node 4"
    assert (h.x, h.y, h.z) == (*node_xy(4), Z0)
    for i in range(len(TIMES)):
        de, dn, dz, s = node_value(4, i)
        if i == MASKED_DAY_OF_NODE4:  # not usable: a gap in the curves, kept in the status
            assert np.isnan([h.de_mm[i], h.dn_mm[i], h.dz_mm[i], h.mag_mm[i]]).all()
            assert h.status[i] == "masked" and h.n_nodes[i] == 0
            continue
        assert (h.de_mm[i], h.dn_mm[i], h.dz_mm[i]) == pytest.approx((de, dn, dz), abs=1e-9)
        assert h.mag_mm[i] == pytest.approx(math.sqrt(de ** 2 + dn ** 2 + dz ** 2), abs=1e-9)
        assert h.sigma_mm[i] == pytest.approx(s, abs=1e-9)
    assert h.interpolated.tolist() == [i == INTERPOLATED_DAY for i in range(5)]
    assert h.restart.tolist() == [i == RESTART_DAY for i in range(5)]
    with pytest.raises(ValueError, match="no series for node 99"):
        hist.node_history(store, "cam1", 99)


def test_roi_history_is_the_mean_of_its_nodes(store):
    from shapely.geometry import box

    # nodes 0, 1, 3, 4 (the lower-left 2 × 2 of the grid)
    poly = box(X0 - 1, Y0 - 1, X0 + SPACING + 1, Y0 + SPACING + 1)
    h = hist.roi_history(store, poly.wkt, name="A")
    assert sorted(h.node_ids.tolist()) == [0, 1, 3, 4]
    assert h.label == "A: mean of 4 nodes (cam1)"
    for i in range(len(TIMES)):
        members = [k for k in (0, 1, 3, 4) if node_status(k, i) != "masked"]
        v = np.array([node_value(k, i) for k in members])
        assert h.n_nodes[i] == len(members)
        mean = v[:, :3].mean(axis=0)
        assert (h.de_mm[i], h.dn_mm[i], h.dz_mm[i]) == pytest.approx(tuple(mean), abs=1e-9)
        assert h.mag_mm[i] == pytest.approx(float(np.linalg.norm(mean)), abs=1e-9)
        assert h.sigma_mm[i] == pytest.approx(float(v[:, 3].mean()), abs=1e-9)
    assert h.interpolated.tolist() == [i == INTERPOLATED_DAY for i in range(5)]
    assert (h.x, h.y) == pytest.approx((X0 + 1.0, Y0 + 1.0), abs=1e-9)
    far = box(X0 + 100, Y0 + 100, X0 + 110, Y0 + 110)
    with pytest.raises(ValueError, match="no node with a position"):
        hist.roi_history(store, far, name="far")
    mx, my = node_xy(MASKED_NODE)
    with pytest.raises(ValueError, match="all masked"):
        hist.roi_history(store, box(mx - 0.5, my - 0.5, mx + 0.5, my + 0.5), name="m")


def test_target_history_is_re_referenced_to_the_first_date(site, store):
    targets, disp = hist.load_targets(site / "site.toml")
    h = hist.node_history(store, "cam1", 4)
    tg = hist.target_history(h, targets, disp, radius_m=5.0)
    assert tg.target_id == "T1" and tg.distance_m == pytest.approx(1.0, abs=1e-6)
    # observations at 00:00 of Jan 2…5 (inside the node's dates, Jan 1 12:00 … Jan 5 12:00);
    # the target moved 3 mm by Jan 1 12:00 (interpolated): 4 − 3, 6 − 3, 8 − 3 mm; the node
    # restarts on Jan 4 12:00, when the target had moved 9 mm: 10 − 9 on Jan 5.
    # Tolerance 1e-6 mm: positions are written with 0.1 mm decimals in metres (exact here).
    assert tg.time_utc == [f"2024-01-0{d}T00:00:00Z" for d in (2, 3, 4, 5)]
    assert tg.de_mm == pytest.approx([1.0, 3.0, 5.0, 1.0], abs=1e-6)
    assert tg.dn_mm == pytest.approx([0, 0, 0, 0], abs=1e-6)
    assert tg.mag_mm == pytest.approx([1.0, 3.0, 5.0, 1.0], abs=1e-6)
    assert tg.segment.tolist() == [0, 0, 0, 1]
    # node 0 is √13 = 3.6 m from T1: within 5 m, not within 3 m
    h0 = hist.node_history(store, "cam1", 0)
    assert hist.target_history(h0, targets, disp, radius_m=5.0).target_id == "T1"
    assert hist.target_history(h0, targets, disp, radius_m=3.0) is None


def test_site_without_targets_gives_none(tmp_path):
    site = make_history_site(tmp_path / "bare", with_targets=False)
    assert hist.load_targets(site / "site.toml") is None


def test_csv_has_one_row_per_date_then_the_target(site, store, tmp_path):
    targets, disp = hist.load_targets(site / "site.toml")
    h = hist.node_history(store, "cam1", 4)
    h.target = hist.target_history(h, targets, disp)
    out = hist.write_history_csv(h, tmp_path / "h.csv")
    lines = out.read_text().splitlines()
    assert lines[0].startswith("# DIPHORM displacement history: cam1 node 4")
    rows = list(csv.DictReader(lines[1:]))
    assert len(rows) == len(TIMES) + 4
    assert [r["time_utc"] for r in rows] == sorted(r["time_utc"] for r in rows)
    node_rows = [r for r in rows if r["status"]]
    assert [r["time_utc"] for r in node_rows] == TIMES
    assert float(node_rows[1]["de_mm"]) == pytest.approx(4.0, abs=1e-3)  # 3 decimals written
    assert node_rows[MASKED_DAY_OF_NODE4]["de_mm"] == ""
    assert node_rows[MASKED_DAY_OF_NODE4]["status"] == "masked"
    assert [r["interpolated"] for r in node_rows] == ["0", "0", "1", "0", "0"]
    rts_rows = [r for r in rows if r["rts_target"]]
    assert [float(r["rts_de_mm"]) for r in rts_rows] == pytest.approx([1, 3, 5, 1], abs=1e-3)


def test_a_postgis_copy_of_the_store_gives_the_same_histories(store, postgis_server):
    """The record copied into PostGIS (``copy_store``, as ``diphorm store copy``): the node
    index, a node's series, the nearest-node search and a ROI's mean read through the PostGIS
    store are the GeoPackage's, value for value (float64 both ways: exact)."""
    from diphorm.core.store import copy_store

    schema = "history_core"
    try:
        with Store.open_postgis(postgis_server.url, schema, crs=CRS) as pg:
            copy_store(store, pg)
        with Store.open_postgis(postgis_server.url, schema, create=False) as pg:
            a, b = hist.node_index(store), hist.node_index(pg)
            for key in ("camera", "node_id", "x", "y", "z"):
                np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
            assert a.spacing_m == b.spacing_m == pytest.approx(SPACING, abs=1e-9)
            x, y = node_xy(MASKED_NODE)
            found = hist.nearest_node(pg, b, x, y, 2.5)
            assert found == hist.nearest_node(store, a, x, y, 2.5)
            assert found[1] != MASKED_NODE and found[2] == pytest.approx(SPACING, abs=1e-9)
            polygon = (f"POLYGON(({X0 - 1} {Y0 - 1}, {X0 + 3} {Y0 - 1}, {X0 + 3} {Y0 + 3}, "
                       f"{X0 - 1} {Y0 + 3}, {X0 - 1} {Y0 - 1}))")
            for got, want in ((hist.node_history(pg, "cam1", 4),
                               hist.node_history(store, "cam1", 4)),
                              (hist.roi_history(pg, polygon, "A"),
                               hist.roi_history(store, polygon, "A"))):
                assert (got.label, got.time_utc, got.status, got.x, got.y, got.z) == \
                    (want.label, want.time_utc, want.status, want.x, want.y, want.z)
                for key in ("node_ids", "de_mm", "dn_mm", "dz_mm", "mag_mm", "sigma_mm",
                            "interpolated", "restart", "n_nodes"):
                    np.testing.assert_array_equal(getattr(got, key), getattr(want, key))
            with pytest.raises(ValueError, match="no series for node 99 of camera 'cam1'"):
                hist.node_history(pg, "cam1", 99)
    finally:
        postgis_server.drop_schema(schema)
