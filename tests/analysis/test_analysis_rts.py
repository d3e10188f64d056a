"""RTS comparison, IDW and the difference raster against constructed series (known truth)."""

from __future__ import annotations

import datetime as dt
import math

import numpy as np
import pandas as pd
import pytest
from series_truth import CRS, T0, X0, Y0, Z0, field_mm, make_series, nodes_grid

from diphorm.core.analysis import (
    compare_with_targets,
    difference_statistics,
    direction_vector,
    idw_grid,
    target_period_values,
)
from diphorm.core.products import Grid

DAYS = list(range(0, 21))


def _z(x, y):
    return Z0 + 0.3 * (y - Y0) + 0.05 * (x - X0)


def _targets():
    xy = [("T1", X0 + 20, Y0 + 16), ("T2", X0 + 2, Y0 + 2), ("T3", X0 + 500, Y0)]
    return pd.DataFrame({"target_id": [t for t, _, _ in xy],
                         "x": [x for _, x, _ in xy], "y": [y for _, _, y in xy],
                         "z": [_z(x, y) for _, x, y in xy]})


def _rts(targets, error=lambda t_days: np.zeros(3), drop=None):
    """Hourly RTS positions (m): the constructed field (f(t) = t/10) plus ``error`` (mm)."""
    rows = []
    for tid, x, y, z in targets.itertuples(index=False):
        F = field_mm([x], [y])[0]
        for h in range(-2, 24 * 21 + 3):
            t = T0.replace(minute=0) + dt.timedelta(hours=h)
            td = (t - T0).total_seconds() / 86400.0
            if drop is not None and drop(td):
                continue
            d = (F * td / 10.0 + error(td)) / 1000.0
            rows.append((tid, t, x + d[0], y + d[1], z + d[2]))
    df = pd.DataFrame(rows, columns=["target_id", "time_utc", "E", "N", "H"])
    df["time_utc"] = pd.to_datetime(df["time_utc"], utc=True)
    return df


def test_direction_vector():
    assert np.allclose(direction_vector(0, 0), [0, 0, -1])
    assert np.allclose(direction_vector(90, 90), [1, 0, 0])
    s, c = math.sin(math.radians(43)), math.cos(math.radians(43))
    assert np.allclose(direction_vector(180, 43), [0, -s, -c])


def test_exact_field_gives_zero_error_and_the_node_counts():
    nodes = nodes_grid()
    series = make_series(nodes, DAYS)
    targets = _targets()
    res = compare_with_targets(series, nodes, targets, _rts(targets), radius_m=5.0)
    m = res.metrics
    # T1 sits on a node: itself and its 4 neighbours at ≈ 4.0–4.2 m (3D) are within 5 m, the
    # diagonals (5.7 m) are not; the mean of a linear field over a symmetric set is its value
    # at the target, so DIPHORM and RTS agree to rounding
    p1 = res.pairs[res.pairs["target_id"] == "T1"]
    assert (p1["n_nodes"] == 5).all()
    assert (res.pairs.loc[res.pairs["target_id"] == "T2", "n_nodes"] == 4).all()
    for tid in ("T1", "T2"):
        assert m[tid]["n"] == len(DAYS) - 1          # every date but the common baseline
        assert m[tid]["rmse_mm"] < 1e-6 and abs(m[tid]["bias_mm"]) < 1e-6
        assert m[tid]["r"] == pytest.approx(1.0)
    assert m["T3"] == {"rmse_mm": None, "bias_mm": None, "r": None, "n": 0}
    assert m["overall"]["n"] == 2 * (len(DAYS) - 1)
    # the magnitudes compared are the true ones: |field| · t/10
    F = np.linalg.norm(field_mm([X0 + 20], [Y0 + 16])[0])
    t = (p1["time_utc"] - pd.Timestamp(T0)).dt.total_seconds() / 86400
    assert np.allclose(p1["rts_mm"], F * t / 10, atol=1e-6)


def test_known_rts_error_along_a_direction_is_measured():
    nodes = nodes_grid()
    series = make_series(nodes, DAYS)
    targets = _targets().iloc[:1]

    def err(td):                       # a known error of the RTS: east, 0.8 mm, 5-day period
        return np.array([0.8 * math.sin(2 * math.pi * td / 5.0) + 0.05 * td, 0.0, 0.0])

    direction = (90.0, 90.0)           # due east, horizontal: the compared value is de
    res = compare_with_targets(series, nodes, targets, _rts(targets, err), radius_m=5.0,
                               direction=direction)
    # RTS error at the DIPHORM dates (11:30, interpolated between hourly fixes), re-referenced
    # to the first date; DIPHORM − RTS = −(e(t) − e(t0))
    td = np.array(DAYS, float)
    # the hourly fixes are at HH:00 and the photos at 11:30: linear interpolation between them
    e = np.array([0.5 * (err(d - 0.5 / 24)[0] + err(d + 0.5 / 24)[0]) for d in td])
    want = -(e[1:] - e[0])
    got = res.pairs.sort_values("time_utc")["diff_mm"].to_numpy()
    assert np.allclose(got, want, atol=1e-6)
    m = res.metrics["T1"]
    assert m["rmse_mm"] == pytest.approx(float(np.sqrt(np.mean(want ** 2))), abs=1e-6)
    assert m["bias_mm"] == pytest.approx(float(np.mean(want)), abs=1e-6)
    assert m["n"] == len(DAYS) - 1
    d = res.to_dict()
    assert d["overall"]["n"] == m["n"] and d["direction"]["inclination_deg"] == 90.0


def test_rts_gaps_longer_than_the_limit_are_not_interpolated():
    nodes = nodes_grid()
    series = make_series(nodes, DAYS)
    targets = _targets().iloc[:1]
    # no RTS fix from day 4.9 to day 5.3 (a 10-hour gap around the day-5 photo at 11:30)
    rts = _rts(targets, drop=lambda td: 4.9 < td < 5.3)
    res = compare_with_targets(series, nodes, targets, rts, max_gap_hours=6.0)
    days = ((res.pairs["time_utc"] - pd.Timestamp(T0)).dt.total_seconds() / 86400).round()
    assert 5 not in set(days) and res.metrics["T1"]["n"] == len(DAYS) - 2
    res = compare_with_targets(series, nodes, targets, rts, max_gap_hours=12.0)
    assert res.metrics["T1"]["n"] == len(DAYS) - 1


def test_idw_grid():
    grid = Grid((0.0, 1.0, 0.0, 10.0, 0.0, -1.0), (10, 10))
    # a point on a cell centre takes its value; halfway between two points: their mean
    v = idw_grid([2.5, 6.5], [7.5, 7.5], [10.0, 20.0], grid, power=2, radius=3.0)
    assert v[2, 2] == 10.0 and v[2, 6] == 20.0
    assert v[2, 4] == pytest.approx(15.0, abs=1e-12)        # 2 m from both
    x, y = grid.centres()
    far = (np.hypot(x - 2.5, y - 7.5) > 3) & (np.hypot(x - 6.5, y - 7.5) > 3)
    assert np.isnan(v[far]).all() and np.isfinite(v[~far]).all()
    # weights 1/d^p at a cell centre 1.0 from A and 3.0 from B (power 1)
    w = idw_grid([2.5, 6.5], [5.5, 5.5], [0.0, 8.0], grid, power=1, radius=None)
    assert w[4, 3] == pytest.approx((0 / 1 + 8 / 3) / (1 / 1 + 1 / 3))
    # a constant field stays constant
    c = idw_grid([1.5, 8.5, 4.5], [1.5, 3.5, 8.5], [4.0, 4.0, 4.0], grid, power=3)
    assert np.allclose(c, 4.0)


def test_target_period_values_and_difference_statistics(tmp_path):
    from diphorm.core.analysis import period_displacement
    from diphorm.core.io.rasters import read_raster
    from diphorm.core.products import write_idw_comparison, write_map_raster

    nodes = nodes_grid()
    series = make_series(nodes, DAYS)
    targets = _targets().iloc[:2]
    t_from, t_to = T0, T0 + dt.timedelta(days=20)
    tv = target_period_values(_rts(targets), targets, t_from, t_to)
    F = field_mm(targets["x"], targets["y"]) * 2.0          # f(20) − f(0)
    assert np.allclose(tv[["de_mm", "dn_mm", "dz_mm"]].to_numpy(), F, atol=1e-6)
    assert np.allclose(tv["value_mm"], np.linalg.norm(F, axis=1), atol=1e-6)
    # the DIPHORM raster of the same period and the IDW of the two targets
    period = period_displacement(series, t_from, t_to).merge(nodes, on="node_id")
    grid = Grid((X0 - 2.0, 1.0, 0.0, Y0 + 34.0, 0.0, -1.0), (38, 48))
    _, grid = write_map_raster(tmp_path / "map.tif", period, grid, CRS, 3.0)
    bands, meta = read_raster(tmp_path / "map.tif")
    bands = np.where(bands == meta["nodata"], np.nan, bands)
    out = write_idw_comparison(tmp_path, bands, grid, tv, CRS, power=2, radius=6.0)
    idw, _ = read_raster(out["idw_tif"])
    diff, dmeta = read_raster(out["diff_tif"])
    diff = np.where(diff == dmeta["nodata"], np.nan, diff)[0].astype(float)
    ours = bands[4].astype(float)
    ref = idw_grid(tv["x"], tv["y"], tv["value_mm"], grid, 2, 6.0)
    want = ours - ref
    both = np.isfinite(want)
    assert both.sum() > 50
    assert np.allclose(diff[both], want[both], atol=1e-3)
    assert np.isnan(diff[~both]).all()
    s = out["statistics"]
    assert s["n"] == both.sum()
    assert s["mean_mm"] == pytest.approx(float(np.mean(want[both])), abs=1e-3)
    assert s["rmse_mm"] == pytest.approx(float(np.sqrt(np.mean(want[both] ** 2))), abs=1e-3)
    assert difference_statistics(np.array([1.0, np.nan]), np.array([np.nan, 1.0]))["n"] == 0


def test_read_rts_files(tmp_path):
    import geopandas as gpd
    from shapely.geometry import Point

    from diphorm.core.errors import InputError
    from diphorm.core.io.rts import read_rts_series, read_rts_targets

    targets = _targets()
    gdf = gpd.GeoDataFrame({"id": targets["target_id"]}, crs=CRS,
                           geometry=[Point(x, y, z) for _, x, y, z in targets.itertuples(
                               index=False)])
    gdf.to_file(tmp_path / "targets.shp")
    t = read_rts_targets(tmp_path / "targets.shp", crs=CRS)
    assert list(t["target_id"]) == ["T1", "T2", "T3"]
    assert np.allclose(t[["x", "y", "z"]].to_numpy(), targets[["x", "y", "z"]].to_numpy())
    with pytest.raises(InputError, match="no field 'name'"):
        read_rts_targets(tmp_path / "targets.shp", id_field="name")
    with pytest.raises(InputError, match="reproject"):
        read_rts_targets(tmp_path / "targets.shp", crs="EPSG:4326")
    rts = _rts(targets.iloc[:1])
    csv = tmp_path / "series.csv"
    out = rts.rename(columns={"time_utc": "datetime"})
    out["datetime"] = out["datetime"].dt.strftime("%Y-%m-%dT%H:%M:%SZ")
    out.to_csv(csv, index=False, float_format="%.4f")
    back = read_rts_series(csv)
    assert len(back) == len(rts) and str(back["time_utc"].dt.tz) == "UTC"
    assert (back["time_utc"] == rts["time_utc"]).all()
    naive = tmp_path / "naive.csv"
    naive.write_text("target_id,datetime,E,N,H\nT1,2023-10-10 12:00,1,2,3\n")
    with pytest.raises(InputError, match="no offset"):
        read_rts_series(naive)
    assert read_rts_series(naive, timezone="Europe/Rome")["time_utc"][0].hour == 10


def test_fig14_plot(tmp_path):
    from matplotlib.image import imread

    from diphorm.core.products import plot_rts_comparison

    nodes = nodes_grid()
    targets = _targets()
    res = compare_with_targets(make_series(nodes, DAYS), nodes, targets,
                               _rts(targets, lambda td: np.array([0.5 * math.sin(td), 0, 0])))
    p = plot_rts_comparison(tmp_path / "fig14.png", res.pairs, res.metrics)
    img = imread(str(p))
    assert img.shape[0] > 300 and img.std() > 0.01
