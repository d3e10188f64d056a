"""Map-view GeoTIFF, arrow and node-series layers against a constructed field (series_truth)."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest
from series_truth import CRS, T0, X0, Y0, field_mm, make_series, nodes_grid

from diphorm.core.analysis import period_displacement
from diphorm.core.io.layers import GPKG_USER_VERSION, gpkg_user_version
from diphorm.core.io.rasters import write_raster
from diphorm.core.products import (
    MAP_BANDS,
    NODATA,
    Grid,
    aligned_grid,
    grid_from_raster,
    sample_grid,
    write_arrows,
    write_map_raster,
    write_node_series,
)

DAYS = [0, 5, 10, 20, 30]
HOLE = (40, 41, 42, 52, 53, 54, 64, 65, 66)   # a 3 × 3 block of nodes rejected at day 20


def _hole(day, nodes, st):
    if day == 20:
        st[np.isin(nodes["node_id"].to_numpy(), HOLE)] = "low_ncc"
    return st


@pytest.fixture
def scene(tmp_path):
    nodes = nodes_grid()
    series = make_series(nodes, DAYS, status_of=_hole)
    # a DEM whose origin is not a multiple of its 0.5 m cell (so alignment is really tested)
    dem_gt = (X0 - 10.25, 0.5, 0.0, Y0 + 45.75, 0.0, -0.5)
    dem = tmp_path / "dem.tif"
    write_raster(dem, np.zeros((130, 150), np.float32), geotransform=dem_gt, crs=CRS,
                 nodata=float("nan"))
    return nodes, series, dem, dem_gt


def test_aligned_grid_is_on_the_dem_lines():
    dem = Grid((100.25, 0.5, 0.0, 900.75, 0.0, -0.5), (100, 80))
    g = aligned_grid(dem, 3, bounds=(110.1, 860.2, 120.0, 870.0))
    x0, s, _, y0, _, _ = g.geotransform
    assert s == 1.5
    assert ((x0 - 100.25) / 0.5) == round((x0 - 100.25) / 0.5)
    assert ((900.75 - y0) / 0.5) == round((900.75 - y0) / 0.5)
    assert x0 <= 110.1 and x0 + s * g.shape[1] >= 120.0
    assert y0 >= 870.0 and y0 - s * g.shape[0] <= 860.2
    assert aligned_grid(dem, 1).shape == (100, 80)
    with pytest.raises(ValueError, match="integer"):
        aligned_grid(dem, 1.5)


def test_map_raster_values_crs_bands_alignment(scene, tmp_path):
    import rasterio

    nodes, series, dem, dem_gt = scene
    # (day 10, day 20]: the block rejected on day 20 has no usable value in the period
    t_from, t_to = T0 + dt.timedelta(days=10), T0 + dt.timedelta(days=20)
    period = period_displacement(series, t_from, t_to).merge(nodes, on="node_id")
    path, grid = write_map_raster(tmp_path / "map.tif", period, dem, CRS, max_distance_m=3.0,
                                  factor=2, tags={"date_from": t_from.isoformat()})
    with rasterio.open(path) as src:
        assert src.crs.to_epsg() == 32633
        assert src.count == 6 and src.dtypes[0] == "float32"
        assert list(src.descriptions) == [d for _, d in MAP_BANDS]
        assert src.nodata == NODATA
        assert src.profile["tiled"] and src.profile["compress"] == "deflate"
        assert src.tags()["date_from"] == t_from.isoformat()
        gt = src.transform.to_gdal()
        data = src.read().astype(np.float64)
    # alignment: origin on a DEM cell corner, step = 2 DEM cells
    assert gt[1] == 2 * dem_gt[1] and gt[5] == 2 * dem_gt[5]
    for k in (0, 3):
        n = (gt[k] - dem_gt[k]) / dem_gt[1]
        assert abs(n - round(n)) < 1e-9
    assert grid_from_raster(path).geotransform == tuple(gt)

    # values at the node positions equal the node values within 1 mm (the bound)
    good = period["status"].eq("ok").to_numpy()
    assert good.sum() == len(nodes) - len(HOLE)
    data[data == NODATA] = np.nan
    at = sample_grid(data, grid, period["x"], period["y"])
    for b, (col, _) in enumerate(MAP_BANDS):
        err = np.abs(at[b, good] - period[col].to_numpy()[good])
        assert np.nanmax(err) <= 1.0, col
        assert np.isfinite(at[b, good]).all(), col
    # a cell holding a node shows that node's value (float32 storage)
    for b, (col, _) in enumerate(MAP_BANDS):
        assert np.abs(at[b, good] - period[col].to_numpy()[good]).max() < 1e-4, col
    # elsewhere: linear field, linear interpolation, exact at interior cell centres
    X, Y = grid.centres()
    node_cell = np.zeros(grid.shape, bool)
    r, c = grid.index(period["x"], period["y"])
    node_cell[r, c] = True
    truth = 1.0 * field_mm(X.ravel(), Y.ravel())[:, 0].reshape(X.shape)
    inner = np.isfinite(data[0]) & (X > X0 + 1) & (X < X0 + 43) & (Y > Y0 + 1) & (Y < Y0 + 31)
    inner &= (np.hypot(X - (X0 + 20), Y - (Y0 + 16)) > 7)      # away from the hole's edges
    inner &= ~node_cell
    assert inner.sum() > 500
    assert np.abs(data[0][inner] - truth[inner]).max() < 1e-3
    # velocity = magnitude / 10 days
    v = data[5][np.isfinite(data[5])]
    m = data[4][np.isfinite(data[5])]
    assert np.allclose(v, m / 10.0, atol=1e-4)
    # never extrapolated: nothing farther than 3 m from a node with a value
    from scipy.spatial import cKDTree

    P = period.loc[good, ["x", "y"]].to_numpy()
    dist, _ = cKDTree(P).query(np.column_stack([X.ravel(), Y.ravel()]))
    has = np.isfinite(data[0]).ravel()
    assert dist[has].max() <= 3.0 + 1e-9
    # the rejected 3 × 3 block leaves a hole: its centre node's cell is empty
    centre = period.set_index("node_id").loc[53]
    r, c = grid.index(centre["x"], centre["y"])
    assert np.isnan(data[0][r, c])


def test_arrow_geometry_equals_the_vectors(scene, tmp_path):
    import geopandas as gpd

    nodes, series, _, _ = scene
    t_from, t_to = T0 + dt.timedelta(days=5), T0 + dt.timedelta(days=30)
    period = period_displacement(series, t_from, t_to)
    path = write_arrows(tmp_path / "arrows.gpkg", period, nodes, CRS, exaggeration=500.0)
    assert gpkg_user_version(path) == GPKG_USER_VERSION
    g = gpd.read_file(path, layer="arrows")
    assert g.crs.to_epsg() == 32633
    assert len(g) == len(nodes)
    for f in ("date_from", "date_to", "de_mm", "dn_mm", "dz_mm", "mag_mm", "vel_mm_d", "ncc",
              "theta_deg", "gsd_m", "sigma_mm", "status"):
        assert f in g.columns, f
    g = g.merge(nodes, on="node_id")
    F = field_mm(g["x"], g["y"]) * (3.0 - 0.5)          # f(30) − f(5)
    coords = np.array([np.asarray(ls.coords) for ls in g.geometry])
    start, end = coords[:, 0], coords[:, 1]
    assert np.abs(start - g[["x", "y", "z"]].to_numpy()).max() < 1e-6
    # end − start = 500 · d / 1000 m, to a micrometre
    assert np.abs((end - start) - 0.5 * F).max() < 1e-6
    assert np.allclose(g[["de_mm", "dn_mm", "dz_mm"]].to_numpy(), F, atol=1e-9)
    assert np.allclose(g["vel_mm_d"], np.linalg.norm(F, axis=1) / 25.0)
    assert (g["status"] == "ok").all()
    df = gpd.pd.to_datetime(g["date_from"], utc=True)
    assert (df == gpd.pd.Timestamp(t_from)).all()
    assert (gpd.pd.to_datetime(g["date_to"], utc=True) == gpd.pd.Timestamp(t_to)).all()


def test_rejected_nodes_keep_their_row_without_geometry(scene, tmp_path):
    import geopandas as gpd

    nodes, series, _, _ = scene
    # the period ends on day 20, where the block is rejected: its last usable row is day 10
    period = period_displacement(series, T0 + dt.timedelta(days=12), T0 + dt.timedelta(days=20))
    hole = period["node_id"].isin(HOLE).to_numpy()
    assert (period.loc[hole, "status"] == "low_ncc").all()
    assert period.loc[hole, "de_mm"].isna().all()
    g = gpd.read_file(write_arrows(tmp_path / "a.gpkg", period, nodes, CRS), layer="arrows")
    assert len(g) == len(nodes)
    empty = g.geometry.isna() | g.geometry.is_empty
    assert set(g.loc[empty, "node_id"]) == set(HOLE)


def test_node_series_layer_for_the_temporal_controller(scene, tmp_path):
    import geopandas as gpd

    nodes, series, _, _ = scene
    path = write_node_series(tmp_path / "series.gpkg", series, nodes, CRS)
    assert gpkg_user_version(path) == GPKG_USER_VERSION
    g = gpd.read_file(path, layer="node_series")
    assert len(g) == len(nodes) * len(DAYS)
    t = gpd.pd.to_datetime(g["time_utc"], utc=True)
    assert sorted(set(t)) == [gpd.pd.Timestamp(T0 + dt.timedelta(days=d)) for d in DAYS]
    assert g.crs.to_epsg() == 32633
    assert g.geometry.has_z.all()
    row = g[(g["node_id"] == 7) & (t == gpd.pd.Timestamp(T0 + dt.timedelta(days=30)))]
    n7 = nodes.set_index("node_id").loc[7]
    assert np.allclose(row[["de_mm", "dn_mm", "dz_mm"]].to_numpy()[0],
                       3.0 * field_mm([n7["x"]], [n7["y"]])[0])


@pytest.mark.parametrize("layout", ["scattered", "lattice"])
def test_interpolation_is_scipys_linear_interpolation_to_the_last_bit(layout):
    """The cells are scipy's ``LinearNDInterpolator``'s exactly, the cells holding a point
    outside the triangulation that point's value, none beyond ``max_distance``:
    scattered nodes, and nodes on a pixel lattice with a hole, whose cell centres fall on the
    triangles' edges; the grid reaches well beyond the nodes (cells outside the hull)."""
    from scipy.interpolate import LinearNDInterpolator
    from scipy.spatial import cKDTree

    from diphorm.core.products import interpolate_to_grid

    rng = np.random.default_rng(3)
    if layout == "scattered":
        xy = rng.uniform(0.0, 60.0, (400, 2))
    else:
        xy = np.mgrid[0:15, 0:12].reshape(2, -1).T * 4.0 + 0.5
        xy = xy[rng.random(len(xy)) < 0.7]
    vals = rng.normal(size=(2, len(xy)))
    vals[1, ::7] = np.nan                          # a second pattern of points with a value
    grid = Grid((-20.0, 0.5, 0.0, 80.0, 0.0, -0.5), (200, 200))
    got = interpolate_to_grid(xy[:, 0], xy[:, 1], vals, grid, max_distance=6.0,
                              exact_at_points=False)
    X, Y = grid.centres()
    q = np.column_stack([X.ravel(), Y.ravel()])
    ox, oy = float(np.nanmean(xy[:, 0])), float(np.nanmean(xy[:, 1]))   # its local origin
    for k in range(2):
        good = np.isfinite(vals[k])
        p = xy[good] - (ox, oy)
        ref = LinearNDInterpolator(p, vals[k, good])(q - (ox, oy)).ravel()
        dist, near = cKDTree(p).query(q - (ox, oy))
        hole = ~np.isfinite(ref) & (dist <= grid.step * np.sqrt(0.5))
        ref[hole] = vals[k, good][near[hole]]
        ref[dist > 6.0] = np.nan
        g = got[k].ravel()
        assert np.array_equal(np.isnan(g), np.isnan(ref))
        assert np.array_equal(g[np.isfinite(g)], ref[np.isfinite(ref)])
        assert np.isfinite(g).sum() > 1000 and np.isnan(g).sum() > 1000
