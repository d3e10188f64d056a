"""ROI statistics, cumulative curves, phase velocities and their products, with known truth."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pandas as pd
import pytest
from series_truth import CRS, T0, X0, Y0, field_mm, make_series, nodes_grid

from diphorm.core.analysis import (
    direction_deg,
    fit_piecewise_linear,
    monthly_distributions,
    nodes_in_rois,
    period_displacement,
    roi_curve,
    roi_statistics,
)

# phases of the synthetic ROI: breakpoints (days) and velocities (mm/day)
BREAKS = (40.3, 71.6)
VELS = (0.5, 3.0, 1.0)


def _three_phases(t):
    t = np.asarray(t, float)
    b1, b2 = BREAKS
    v1, v2, v3 = VELS
    return np.where(t < b1, v1 * t, np.where(t < b2, v1 * b1 + v2 * (t - b1),
                                             v1 * b1 + v2 * (b2 - b1) + v3 * (t - b2)))


def _rois():
    import geopandas as gpd
    from shapely.geometry import Polygon, box

    west = box(X0 - 1, Y0 - 1, X0 + 21, Y0 + 33)           # columns 0–5 of the node grid
    # a triangle with a hole: the hole takes out one node
    tri = Polygon([(X0 + 23, Y0 - 1), (X0 + 47, Y0 - 1), (X0 + 47, Y0 + 33)],
                  [[(X0 + 42, Y0 + 2), (X0 + 46, Y0 + 2), (X0 + 46, Y0 + 6), (X0 + 42, Y0 + 6)]])
    return gpd.GeoDataFrame({"roi": ["W", "E"]}, geometry=[west, tri], crs=CRS)


def test_direction_conventions():
    az, pl = direction_deg([1, 0, -1, 0], [0, 1, 0, -1], [0, 0, -1, 1])
    assert np.allclose(az, [90, 0, 270, 180])
    assert np.allclose(pl, [0, 0, 45, -45])   # plunge positive downwards


def test_membership_map_and_image_space():
    from shapely.geometry import box

    nodes = nodes_grid()
    m = nodes_in_rois(nodes, _rois())
    inside_w = nodes.loc[nodes["x"] <= X0 + 20, "node_id"]
    assert set(m.loc[m["roi"] == "W", "node_id"]) == set(inside_w)
    dx, dy = nodes["x"] - X0, nodes["y"] - Y0
    tri = (dx >= 24) & (dy <= (dx - 24) * 33 / 23 + 0.01) & ~((dx == 44) & (dy == 4))
    assert set(m.loc[m["roi"] == "E", "node_id"]) == set(nodes.loc[tri, "node_id"])
    assert 44 + X0 in set(nodes["x"]) and not ((m["roi"] == "E") & m["node_id"].isin(
        nodes.loc[(dx == 44) & (dy == 4), "node_id"])).any()
    # image space: a box over pixels col 0–60, row 0–45 in QGIS's image coordinates
    img = [("top_left", box(0.0, -46.0, 61.0, 0.0))]
    mi = nodes_in_rois(nodes, img, space="image")
    want = nodes.loc[(nodes["col"] + 0.5 <= 61) & (nodes["row"] + 0.5 <= 46), "node_id"]
    assert set(mi["node_id"]) == set(want) and len(want) == 6
    with pytest.raises(ValueError, match="space"):
        nodes_in_rois(nodes, img, space="pixels")


def test_roi_statistics_equal_the_constructed_field():
    nodes = nodes_grid()
    series = make_series(nodes, [0, 10, 30])
    period = period_displacement(series, T0, T0 + dt.timedelta(days=30))
    m = nodes_in_rois(nodes, _rois())
    st = roi_statistics(period, m, nodes).set_index("roi")
    for roi in ("W", "E"):
        ids = m.loc[m["roi"] == roi, "node_id"]
        nd = nodes.set_index("node_id").loc[ids]
        F = 3.0 * field_mm(nd["x"], nd["y"])            # f(30) − f(0)
        mean = F.mean(axis=0)
        mag = np.linalg.norm(F, axis=1)
        s = st.loc[roi]
        assert s["n"] == len(ids)
        assert np.allclose(s[["de_mm", "dn_mm", "dz_mm"]].to_numpy(float), mean, atol=1e-9)
        assert s["mean_mm"] == pytest.approx(np.linalg.norm(mean))
        az, pl = direction_deg(*mean)
        assert s["azimuth_deg"] == pytest.approx(float(az))
        assert s["plunge_deg"] == pytest.approx(float(pl))
        assert s["median_mm"] == pytest.approx(np.median(mag))
        assert s["p01_mm"] == pytest.approx(np.percentile(mag, 1))
        assert s["p99_mm"] == pytest.approx(np.percentile(mag, 99))
        assert s["std_mm"] == pytest.approx(np.std(mag, ddof=1))
        assert s["vel_mm_d"] == pytest.approx(np.linalg.norm(mean) / 30.0)
        assert s["days"] == pytest.approx(30.0)
        assert np.allclose(s[["x", "y", "z"]].to_numpy(float), nd[["x", "y", "z"]].mean())


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_piecewise_fit_recovers_breakpoints_and_phase_velocities(seed):
    # daily samples with 15 % of the days missing (weather), 1 mm noise: the issue asks for
    # breakpoints within ± 2 days and phase velocities within ± 10 %
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 120.0)
    t = t[rng.random(t.size) > 0.15]
    y = _three_phases(t) + rng.normal(0.0, 1.0, t.size)
    fit = fit_piecewise_linear(t, y)
    assert fit.n_segments == 3, fit.bic
    assert np.abs(fit.breakpoints - BREAKS).max() <= 2.0
    assert np.all(np.abs(fit.velocities - VELS) <= 0.10 * np.asarray(VELS))
    # the stated 1σ is honest: the errors are within 4σ (breakpoints too)
    assert np.all(np.abs(fit.velocities - VELS) <= 4 * fit.velocity_sigma)
    assert np.all(np.abs(fit.breakpoints - BREAKS) <= 4 * fit.breakpoint_sigma)
    assert fit.rmse_mm == pytest.approx(1.0, rel=0.25)
    assert np.abs(fit.predict(t) - _three_phases(t)).max() < 2.0


def test_one_straight_line_stays_one_segment():
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 60.0)
    fit = fit_piecewise_linear(t, 0.8 * t + rng.normal(0, 1.0, t.size))
    assert fit.n_segments == 1
    assert fit.velocities[0] == pytest.approx(0.8, rel=0.05)


def test_roi_curve_of_noisy_nodes_gives_the_phases():
    # 30 nodes of the ROI move along one direction with the three phases; 3 mm noise per node
    rng = np.random.default_rng(11)
    nodes = nodes_grid()
    days = [d for d in range(0, 120) if rng.random() > 0.1]
    u = np.array([0.6, -0.7, -0.3])
    u /= np.linalg.norm(u)
    rows = []
    for d in days:
        g = _three_phases(d)
        D = u * g + rng.normal(0, 3.0, (len(nodes), 3))
        rows.append(pd.DataFrame({"node_id": nodes["node_id"], "time_utc": T0 + dt.timedelta(
            days=d), "de_mm": D[:, 0], "dn_mm": D[:, 1], "dz_mm": D[:, 2], "status": "ok"}))
    series = pd.concat(rows, ignore_index=True)
    series["time_utc"] = pd.to_datetime(series["time_utc"], utc=True)
    m = nodes_in_rois(nodes, _rois())
    c = roi_curve(series, m, "W")
    assert len(c) == len(days) and (c["n"] == (m["roi"] == "W").sum()).all()
    t = (c["time_utc"] - pd.Timestamp(T0)).dt.total_seconds() / 86400
    # along the ROI direction the curve is the phase function (noise / sqrt(n))
    assert np.abs(c["disp_mm"] - _three_phases(t)).std() < 1.0
    fit = fit_piecewise_linear(t, c["disp_mm"])
    assert fit.n_segments == 3
    assert np.abs(fit.breakpoints - BREAKS).max() <= 2.0
    assert np.all(np.abs(fit.velocities - VELS) <= 0.10 * np.asarray(VELS))


def test_monthly_distributions_cover_each_month():
    nodes = nodes_grid()
    days = list(range(0, 70, 2))                   # 10 Oct → 17 Dec
    series = make_series(nodes, days, f=lambda t: t)
    m = nodes_in_rois(nodes, _rois())
    dist = monthly_distributions(series, m)
    labels = [lab for lab, _ in dist["W"]]
    assert labels == ["2023-10", "2023-11", "2023-12"]
    _, nov = dist["W"][1]
    ids = m.loc[m["roi"] == "W", "node_id"]
    nd = nodes.set_index("node_id").loc[ids]
    # November: the last sample of October (day 20, 30 Oct) to the last one of November (day 50)
    want = 30.0 * np.linalg.norm(field_mm(nd["x"], nd["y"]), axis=1)
    assert np.allclose(np.sort(nov), np.sort(want))


def test_roi_products_files(tmp_path):
    import geopandas as gpd

    from diphorm.core.io.layers import GPKG_USER_VERSION, gpkg_user_version
    from diphorm.core.products import write_roi_products

    nodes = nodes_grid()
    days = list(range(0, 70, 2))
    series = make_series(nodes, days, f=lambda t: _three_phases(t) / 5.0)
    rois = _rois()
    m = nodes_in_rois(nodes, rois)
    period = period_displacement(series, T0, T0 + dt.timedelta(days=68))
    stats = roi_statistics(period, m, nodes)
    curves = {r: roi_curve(series, m, r) for r in ("W", "E")}
    fits = {r: fit_piecewise_linear(
        (c["time_utc"] - pd.Timestamp(T0)).dt.total_seconds() / 86400, c["disp_mm"])
        for r, c in curves.items()}
    dist = monthly_distributions(series, m)
    paths = write_roi_products(tmp_path, stats, rois, CRS, curves=curves, fits=fits, t0=T0,
                               distributions=dist, exaggeration=100.0)
    for k in ("stats_csv", "gpkg", "curves_csv", "phases_csv", "curves_png", "violins_png"):
        assert paths[k].is_file() and paths[k].stat().st_size > 0, k
    assert gpkg_user_version(paths["gpkg"]) == GPKG_USER_VERSION
    poly = gpd.read_file(paths["gpkg"], layer="roi_stats")
    arrows = gpd.read_file(paths["gpkg"], layer="roi_arrows")
    assert len(poly) == 2 and len(arrows) == 2 and poly.crs.to_epsg() == 32633
    a = arrows.set_index("roi")
    for roi in ("W", "E"):
        xy = np.asarray(a.loc[roi].geometry.coords)
        s = stats.set_index("roi").loc[roi]
        assert np.allclose(xy[1] - xy[0], 0.1 * s[["de_mm", "dn_mm", "dz_mm"]].to_numpy(float))
    ph = pd.read_csv(paths["phases_csv"])
    assert set(ph["roi"]) == {"W", "E"}
    csv = pd.read_csv(paths["stats_csv"])
    assert list(csv["roi"]) == ["W", "E"]
    assert np.allclose(csv["mean_mm"], stats["mean_mm"], rtol=1e-4)
    from matplotlib.image import imread

    img = imread(str(paths["violins_png"]))
    assert img.shape[0] > 200 and img.std() > 0.01        # not blank


def test_a_restarted_node_is_carried_on_across_the_new_epoch():
    """The run restarts a node from zero when a new surface epoch changed its ground: the ROI
    curve continues from the node's last value instead of dropping back to zero."""
    import pandas as pd

    from diphorm.core.analysis import continue_over_restarts, roi_curve

    t = pd.date_range("2023-10-10", periods=6, freq="D", tz="UTC")
    east = {1: [0, 10, 20, 30, 40, 50],                 # a node that never restarts
            2: [0, 10, 20, 0, 10, 20]}                  # restarted on the 4th day
    rows = [{"node_id": n, "time_utc": t[k], "de_mm": float(v), "dn_mm": 0.0, "dz_mm": 0.0,
             "status": "ok", "restart": n == 2 and k == 3} for n, vals in east.items()
            for k, v in enumerate(vals)]
    series = pd.DataFrame(rows)
    carried = continue_over_restarts(series)
    got = carried[carried["node_id"] == 2].sort_values("time_utc")["de_mm"].tolist()
    assert got == [0, 10, 20, 20, 30, 40]               # offset by its value before the restart
    member = pd.DataFrame({"node_id": [1, 2], "roi": ["A", "A"]})
    curve = roi_curve(series, member, "A")
    assert np.allclose(curve["disp_mm"], [0, 10, 20, 25, 35, 45])
    # without restarts (or without the column) the series is unchanged
    plain = series.drop(columns="restart")
    assert continue_over_restarts(plain)["de_mm"].tolist() == plain.sort_values(
        ["node_id", "time_utc"])["de_mm"].tolist()


def _grid_of(frame):
    """The dense (date, node) arrays of a long series frame (what ``series_grid`` reads)."""
    from diphorm.core.pipeline._export import _dense_series

    return _dense_series(frame)


def test_roi_curves_of_a_dense_series_are_roi_curve_to_the_last_bit():
    """The early warning's curves from arrays are :func:`roi_curve`'s on the frame of the same
    rows, exactly (the alerts stored must not change): restarts (twice on one node, on a
    node's first row, after a NaN value), a date a node lacks, unusable statuses, a ROI
    without nodes and one without a usable value."""
    from diphorm.core.analysis import roi_curves

    rng = np.random.default_rng(7)
    t = pd.date_range("2023-10-10 11:30", periods=9, freq="D", tz="UTC")
    rows = []
    for n in range(1, 41):
        for k in range(9):
            if n == 5 and k == 4:
                continue                                # this node lacks a date
            d = rng.normal(0, 3, 3) + k * np.array([1.0, -2.0, 0.5])
            status = "ok" if rng.random() > 0.15 else rng.choice(["interpolated", "transient",
                                                                   "masked", "collapse"])
            if n == 7 and k == 2:
                d[1] = np.nan                           # the restart after it skips it
            if n >= 35:
                status = "masked"                       # ROI C: nothing usable
            restart = (n in (3, 7) and k == 3) or (n == 3 and k == 6) or (n == 9 and k == 0)
            rows.append({"node_id": n, "time_utc": t[k], "de_mm": d[0], "dn_mm": d[1],
                         "dz_mm": d[2], "mag_mm": float(np.linalg.norm(d)), "status": status,
                         "restart": restart})
    series = pd.DataFrame(rows)
    member = pd.DataFrame({"node_id": [*range(1, 21), *range(15, 31), *range(35, 41)],
                           "roi": ["A"] * 20 + ["B"] * 16 + ["C"] * 6})
    curves = roi_curves(_grid_of(series), member)
    assert set(curves) == {"A", "B", "C"} and curves["C"] is None
    for rid in ("A", "B"):
        pd.testing.assert_frame_equal(curves[rid], roi_curve(series, member, rid),
                                      check_exact=True)
    with pytest.raises(ValueError, match="no usable"):
        roi_curve(series, member, "C")
    # without any restart the stored magnitudes are the curves' (no recomputation)
    plain = series.assign(restart=False, mag_mm=series["mag_mm"] + 1.0)
    got = roi_curves(_grid_of(plain), member, rois=["A", "D"])
    assert got["D"] is None
    pd.testing.assert_frame_equal(got["A"], roi_curve(plain, member, "A"), check_exact=True)


def test_roi_curves_carry_a_restarted_node_on():
    """Known truth: a node restarted on the 4th day is offset by its value before."""
    from diphorm.core.analysis import roi_curves

    t = pd.date_range("2023-10-10", periods=6, freq="D", tz="UTC")
    east = {1: [0, 10, 20, 30, 40, 50], 2: [0, 10, 20, 0, 10, 20]}
    series = pd.DataFrame([{"node_id": n, "time_utc": t[k], "de_mm": float(v), "dn_mm": 0.0,
                            "dz_mm": 0.0, "mag_mm": abs(float(v)), "status": "ok",
                            "restart": n == 2 and k == 3}
                           for n, vals in east.items() for k, v in enumerate(vals)])
    curve = roi_curves(_grid_of(series), pd.DataFrame({"node_id": [1, 2], "roi": "A"}))["A"]
    assert curve["disp_mm"].tolist() == [0, 10, 20, 25, 35, 45]
    assert curve["n"].tolist() == [2] * 6
