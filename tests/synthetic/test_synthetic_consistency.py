"""Self-consistency of the synthetic site: checks that would catch a convention error.

Every expected value here is computed with code independent of the generator's renderer: the
camera file read as plain arrays, ``cv2.projectPoints``, the public ``true_displacement``, a
Metashape formula written out below, and another EXIF library.
"""

from __future__ import annotations

import csv
import dataclasses
import datetime as dt
import xml.etree.ElementTree as ET

import cv2
import numpy as np
import pytest
from scipy import ndimage

from diphorm.core.synthetic import render_photo, true_displacement


def _project(cam, xyz, distorted=True):
    rvec = cv2.Rodrigues(cam["R"])[0]
    xyz = np.asarray(xyz, dtype=np.float64)
    # project relative to the camera centre so that UTM-size coordinates keep their precision
    C = -cam["R"].T @ cam["t"]
    tvec = cam["R"] @ C + cam["t"]  # = 0 up to rounding; kept explicit for clarity
    uv, _ = cv2.projectPoints((xyz - C).reshape(-1, 1, 3), rvec, tvec, cam["K"],
                              cam["dist"] if distorted else None)
    return uv.reshape(-1, 2)


def _read_xyz(site, sid="e0"):
    import rasterio

    with rasterio.open(site / "truth" / "depth" / sid / "xyz.tif") as src:
        return src.read().astype(np.float64)


def _bilinear_xyz(xyz, x, y):
    return np.stack([ndimage.map_coordinates(b, [[y], [x]], order=1, mode="nearest")[0]
                     for b in xyz])


def _lk_shift(A, B, cx, cy, half=15, guess=(0.0, 0.0), iters=50):
    """Translation of the patch of A centred on integer (cx, cy) into B, by Gauss–Newton on
    the zero-normalised SSD with cubic-spline resampling of B (no integer locking)."""
    ys, xs = np.mgrid[cy - half:cy + half + 1, cx - half:cx + half + 1].astype(np.float64)
    a = A[cy - half:cy + half + 1, cx - half:cx + half + 1].astype(np.float64)
    a = (a - a.mean()) / a.std()
    coef = ndimage.spline_filter(B.astype(np.float64), order=3)
    gy, gx = np.gradient(B.astype(np.float64))
    u, v = guess
    for _ in range(iters):
        b = ndimage.map_coordinates(coef, [ys + v, xs + u], order=3, prefilter=False)
        bx = ndimage.map_coordinates(gx, [ys + v, xs + u], order=1)
        by = ndimage.map_coordinates(gy, [ys + v, xs + u], order=1)
        m, s = b.mean(), b.std()
        r = (b - m) / s - a
        J = np.stack([bx.ravel() / s, by.ravel() / s], axis=1)
        J -= J.mean(axis=0)
        step = np.linalg.lstsq(J, -r.ravel(), rcond=None)[0]
        u, v = u + step[0], v + step[1]
        if np.hypot(*step) < 1e-5:
            break
    return np.array([u, v])


HALF = 10  # correlation patch 21 × 21 px (≈ 14 m on the ground at 480 px)


@pytest.mark.parametrize("lighting", ["diffuse", "sun"])
def test_texture_moves_with_true_displacement(small_site, site_params, true_camera, lighting):
    """(1) Texture around high-contrast points moves by the projection of the 3D truth.

    A patch measures the mean motion of its texture, so the expected value is the mean of the
    projected truth over the patch, at points where that motion is close to linear. A copy of
    the site's settings with the collapse moved out of the way lets the slope move for 45 days
    (0.4–1.5 px); clean renders (diffuse light, no noise) at t0 and t0 + 45 d are correlated
    (Gauss–Newton, sub-pixel) around points of the moving zones. The expected shift projects
    X and X + true_displacement(X) with cv2.projectPoints, X being read from the truth depth
    map. Tolerance 0.05 px (the issue's): texture is band-limited to ~0.5 px,
    so interpolation bias of the correlation is ≲ 0.01 px.

    ``sun``: the same with direct sunlight and cast shadows, the sun held at the time of the
    first photo in both renders: the relief shading moves with the ground like the texture
    (cast shadows do not, so the points are taken where the sun is not hidden), same
    tolerance (the error budget, benchmarks/error_budget.py, shows the light of a pair, not
    the renderer, sets the floor of real pairs).
    """
    from diphorm.core.synthetic._model import site_model

    params = dataclasses.replace(site_params, collapse_day=60.0)
    t0 = params.t0
    t1 = t0 + dt.timedelta(days=45)
    if lighting == "diffuse":
        A = render_photo(params, t0)
        B = render_photo(params, t1)
    else:
        scene = site_model(params).scene
        A = scene.render_grey(t0, lighting="sun", sun_time=t0)
        B = scene.render_grey(t1, lighting="sun", sun_time=t0)
    xyz = _read_xyz(small_site, "e0")
    aoi = cv2.imread(str(small_site / "masks" / "cam1_aoi.png"), cv2.IMREAD_GRAYSCALE) > 0
    # candidate points: strongest texture inside the AOI, away from the borders
    gy, gx = np.gradient(ndimage.gaussian_filter(A, 1.0))
    energy = ndimage.uniform_filter(gx ** 2 + gy ** 2, 2 * HALF + 1)
    H, W = A.shape
    energy[:30, :] = energy[-30:, :] = 0
    energy[:, :30] = energy[:, -30:] = 0
    # the AOI mask is on the undistorted grid; near the centre it is within a few px of the
    # photo grid, so erode it generously
    energy[~ndimage.binary_erosion(aoi, iterations=20)] = 0
    K, dist = true_camera["K"], true_camera["dist"]
    C = -true_camera["R"].T @ true_camera["t"]

    def expected_shift(x, y):
        und = cv2.undistortPoints(np.array([[[x, y]]], float), K, dist, P=K).reshape(2)
        X = _bilinear_xyz(xyz, und[0], und[1])
        d = true_displacement(params, X, t1)[0]
        p0, p1 = _project(true_camera, np.stack([X, X + d]))
        return p1 - p0, X

    picks = []
    e = energy.copy()
    while len(picks) < 8 and e.max() > 0:
        y, x = np.unravel_index(np.argmax(e), e.shape)
        e[max(0, y - 30):y + 30, max(0, x - 30):x + 30] = 0
        exp, _ = expected_shift(x, y)
        if np.hypot(*exp) < 0.4:         # points of the fast zones only
            continue
        # a patch measures the mean motion of its texture: compare with the mean of the true
        # motion over the patch (3 × 3 samples), where that motion is close to linear (plane
        # fit residual < 0.01 px, total variation < 0.12 px; away from zone boundaries)
        offs = [(a, b) for a in (-HALF, 0, HALF) for b in (-HALF, 0, HALF)]
        got = [expected_shift(x + a, y + b) for a, b in offs]
        samples = np.array([g[0] for g in got])
        ranges = np.array([np.linalg.norm(g[1] - C) for g in got])
        G = np.column_stack([np.ones(9), np.array(offs, float)])
        resid = samples - G @ np.linalg.lstsq(G, samples, rcond=None)[0]
        # …and on one continuous surface (no ridge occluding the slope behind inside the
        # patch: the ranges are close to a plane)
        r_res = ranges - G @ np.linalg.lstsq(G, ranges, rcond=None)[0]
        if (np.abs(resid).max() < 0.01 and np.ptp(samples, axis=0).max() < 0.12
                and np.abs(r_res).max() < 1.0):
            picks.append((x, y, samples.mean(axis=0)))
    assert len(picks) >= 3
    errors, shifts = [], []
    for x, y, expected in picks:
        measured = _lk_shift(A, B, x, y, half=HALF, guess=tuple(expected.round()))
        errors.append(measured - expected)
        shifts.append(expected)
    errors = np.array(errors)
    shifts = np.array(shifts)
    assert np.hypot(*shifts.T).min() > 0.4, "the test points must really move (> 0.4 px)"
    assert np.abs(errors).max() <= 0.05, f"shifts {shifts.tolist()}, errors {errors.tolist()}"


def test_las_points_land_on_rendered_surface(small_site, true_camera):
    """(2) Scan points projected with cv2.projectPoints fall on the truth depth map surface.

    Ranges from the camera centre: the scan point's vs the depth map's (bilinear at the
    projected position of the undistorted image). The scanner stands 6 m beside the camera,
    so a few points it sees are hidden from the camera (range larger): at most 10 %. For the
    others the difference is the 3 mm scan noise plus the bilinear interpolation of a surface
    sampled every ~0.7 m (tiny site): median ≤ 5 cm, 90th percentile ≤ 30 cm.
    """
    import laspy

    las = laspy.read(str(small_site / "surfaces" / "scan_e0.laz"))
    P = np.column_stack([las.x, las.y, las.z]).astype(np.float64)
    sel = np.random.default_rng(0).choice(len(P), 5000, replace=False)
    P = P[sel]
    uv = _project(true_camera, P, distorted=False)
    xyz = _read_xyz(small_site, "e0")
    H, W = xyz.shape[1:]
    inside = (uv[:, 0] > 1) & (uv[:, 0] < W - 2) & (uv[:, 1] > 1) & (uv[:, 1] < H - 2)
    assert inside.mean() > 0.5
    uv, P = uv[inside], P[inside]
    S = np.stack([ndimage.map_coordinates(b, [uv[:, 1], uv[:, 0]], order=1) for b in xyz], 1)
    C = -true_camera["R"].T @ true_camera["t"]
    ok = np.isfinite(S).all(axis=1)
    dr = np.linalg.norm(P[ok] - C, axis=1) - np.linalg.norm(S[ok] - C, axis=1)
    hidden = dr > 0.3
    assert hidden.mean() < 0.10
    visible = np.abs(dr[~hidden])
    assert np.median(visible) <= 0.05, np.median(visible)
    assert np.percentile(visible, 90) <= 0.30, np.percentile(visible, 90)


def test_exif_times_match_labels(small_site):
    """(3) EXIF DateTimeOriginal (read with exifread) = local time of the truth record."""
    import exifread

    rows = list(csv.DictReader(open(small_site / "truth" / "conditions.csv")))
    labels = {r["image"]: r for r in csv.DictReader(open(small_site / "truth" / "labels.csv"))}
    assert len(rows) == 6 and set(labels) == {r["image"] for r in rows}
    for r in rows:
        with open(small_site / "incoming" / "cam1" / r["image"], "rb") as fh:
            tags = exifread.process_file(fh, details=False)
        stamp = str(tags["EXIF DateTimeOriginal"])
        local = dt.datetime.fromisoformat(r["datetime_local"])
        assert stamp == local.strftime("%Y:%m:%d %H:%M:%S")
        offset = str(tags["EXIF OffsetTimeOriginal"])
        utc = dt.datetime.strptime(stamp + offset.replace(":", ""), "%Y:%m:%d %H:%M:%S%z")
        assert utc == dt.datetime.fromisoformat(r["datetime_utc"].replace("Z", "+00:00"))
        assert 1 <= int(labels[r["image"]]["rating"]) <= 5


def _metashape_project(xml_path, xyz):
    """Metashape's documented frame-camera model, written out from the manual."""
    root = ET.parse(xml_path).getroot()
    chunk = root.find("chunk")
    cal = chunk.find("sensors/sensor/calibration")
    res = cal.find("resolution")
    w, h = float(res.get("width")), float(res.get("height"))
    g = {k: float(cal.findtext(k, "0")) for k in ("f", "cx", "cy", "k1", "k2", "k3", "p1", "p2",
                                                  "b1", "b2")}
    M = np.array(chunk.findtext("cameras/camera/transform").split(), float).reshape(4, 4)
    tr = chunk.find("transform")
    Rc = np.array(tr.findtext("rotation").split(), float).reshape(3, 3)
    Tc = np.array(tr.findtext("translation").split(), float)
    s = float(tr.findtext("scale"))
    internal = (np.asarray(xyz, float) - Tc) @ Rc / s          # Rcᵀ (W − T) / s
    cam = (internal - M[:3, 3]) @ M[:3, :3]                     # R_ciᵀ (I − C)
    x, y = cam[:, 0] / cam[:, 2], cam[:, 1] / cam[:, 2]
    r2 = x * x + y * y
    rad = 1 + g["k1"] * r2 + g["k2"] * r2 ** 2 + g["k3"] * r2 ** 3
    xd = x * rad + g["p1"] * (r2 + 2 * x * x) + 2 * g["p2"] * x * y
    yd = y * rad + g["p2"] * (r2 + 2 * y * y) + 2 * g["p1"] * x * y
    u = w * 0.5 + g["cx"] + xd * g["f"] + xd * g["b1"] + yd * g["b2"]
    v = h * 0.5 + g["cy"] + yd * g["f"]
    # Metashape pixel frame: origin at the top-left corner → OpenCV pixel centres
    return np.column_stack([u - 0.5, v - 0.5])


def test_metashape_xml_projects_gcps(small_site, true_camera):
    """(4) The Metashape XML, re-imported by its documented formula, projects the GCPs onto
    their picked pixels within the picking noise (1 px RMS → RMS ≤ 2 px), and onto the true
    camera's cv2.projectPoints pixels within 1e-6 px (the conversion itself is exact)."""
    rows = [r for r in csv.reader(ln for ln in open(small_site / "gcps.csv")
                                  if not ln.startswith("#"))]
    assert rows[0] == ["id", "x", "y", "z", "u", "v"]
    data = np.array([[float(v) for v in r[1:]] for r in rows[1:]])
    assert len(data) >= 10
    assert data[:, 0].min() > 2.9e5 and data[:, 1].min() > 5.1e6   # real UTM coordinates
    uv_ms = _metashape_project(small_site / "cameras" / "cam1_metashape.xml", data[:, :3])
    res = uv_ms - data[:, 3:]
    rms = np.sqrt(np.mean(np.sum(res ** 2, axis=1)))
    assert 0.2 < rms <= 2.0, rms
    uv_cv = _project(true_camera, data[:, :3])
    assert np.abs(uv_ms - uv_cv).max() < 1e-6


def test_true_displacement_rates_and_stable_zones(site_params):
    """Zone cores move at their nominal rates at t0, stable ground not at all, and
    material removed by the collapse has no displacement after it."""
    from diphorm.core.synthetic._model import site_model
    from diphorm.core.synthetic._motion import ZONES

    model = site_model(site_params)
    T = model.terrain
    t0 = site_params.t0
    dt_small = dt.timedelta(minutes=10)  # short: the accelerating zones barely speed up
    for z in ZONES:
        X = T.to_world(np.array([[z.cx, z.cy, float(T.height(np.array([z.cx]),
                                                               np.array([z.cy]), 0)[0])]]))
        d = true_displacement(site_params, X, t0 + dt_small)[0]
        rate = np.linalg.norm(d) * 1000 / (dt_small.total_seconds() / 86400)
        # ±1 % (or 0.1 mm/day for the ~0 zone): the zone weights leak < 1 % into a core
        assert rate == pytest.approx(z.rate_mm_day, rel=0.01, abs=0.1), z.name
    stable = T.to_world(np.array([[300.0, 60.0, 0.0], [232.0, -22.0, 0.0]]))
    assert np.all(true_displacement(site_params, stable, t0 + dt.timedelta(days=2)) == 0)
    tc = site_params.collapse_time
    scar = T.to_world(np.array([[150.0, 112.0, float(T.height(np.array([150.0]),
                                                               np.array([112.0]), 0)[0])]]))
    assert np.isfinite(true_displacement(site_params, scar, tc - dt.timedelta(hours=1))).all()
    assert np.isnan(true_displacement(site_params, scar, tc + dt.timedelta(hours=1))).all()
    with pytest.raises(ValueError, match="timezone-aware"):
        true_displacement(site_params, scar, dt.datetime(2023, 10, 11))


def test_true_displacement_reference_time(site_params):
    """A point given at its t_ref position moves by D(t) − D(t_ref) of the same material."""
    from diphorm.core.synthetic._model import site_model

    T = site_model(site_params).terrain
    t0 = site_params.t0
    ta, tb = t0 + dt.timedelta(days=1), t0 + dt.timedelta(days=1.5)
    X0 = T.to_world(np.array([[104.0, 70.0, float(T.height(np.array([104.0]),
                                                            np.array([70.0]), 0)[0])]]))
    da = true_displacement(site_params, X0, ta)
    db = true_displacement(site_params, X0, tb)
    d_ab = true_displacement(site_params, X0 + da, tb, t_ref=ta)
    assert np.allclose(d_ab, db - da, atol=1e-7)


def test_site_files_carry_crs_and_real_coordinates(small_site):
    """LAS (CRS in the VLRs), DEM GeoTIFF, targets, ROIs all in EPSG:32633 near Perarolo."""
    import geopandas as gpd
    import laspy
    import rasterio

    las = laspy.read(str(small_site / "surfaces" / "scan_e1.laz"))
    wkt = [v for v in las.header.vlrs if "Wkt" in type(v).__name__]
    assert wkt and "UTM zone 33N" in wkt[0].string
    assert 2.9e5 < las.x.min() < 3.0e5 and 5.14e6 < las.y.min() < 5.142e6
    assert len(las.points) <= 300_000
    with rasterio.open(small_site / "surfaces" / "dem_e0.tif") as src:
        assert src.crs.to_epsg() == 32633
        z = src.read(1)
        assert 500 < np.nanmin(z) < np.nanmax(z) < 800
    t = gpd.read_file(small_site / "rts" / "targets.shp")
    assert t.crs.to_epsg() == 32633 and len(t) == 14 and t.geometry.has_z.all()
    destroyed = t["destroyed"].fillna("").astype(str).str.strip()
    assert (destroyed != "").sum() == 2          # the two targets in the collapse scar
    rois = gpd.read_file(small_site / "rois.gpkg", layer="rois")
    assert len(rois) == 6 and rois.crs.to_epsg() == 32633
    series = list(csv.DictReader(open(small_site / "rts" / "series.csv")))
    assert list(series[0]) == ["target_id", "datetime", "E", "N", "H"]


def test_origin_is_perarolo():
    """The default origin (296180 E, 5140760 N, UTM 33N) is at 46.39 N, 12.35 E."""
    pyproj = pytest.importorskip("pyproj")
    from diphorm.core.synthetic._model import ORIGIN_LATLON

    try:
        tr = pyproj.Transformer.from_crs(32633, 4326, always_xy=True)
    except pyproj.exceptions.CRSError as exc:  # pragma: no cover - broken PROJ install
        pytest.skip(f"pyproj cannot find its database: {exc}")
    lon, lat = tr.transform(296180.0, 5140760.0)
    assert lat == pytest.approx(ORIGIN_LATLON[0], abs=1e-5)
    assert lon == pytest.approx(ORIGIN_LATLON[1], abs=1e-5)
    assert abs(lat - 46.39) < 0.01 and abs(lon - 12.35) < 0.01


def test_generated_site_toml_loads(small_site):
    """(5) The generated site.toml loads and validates, with two surface epochs in order."""
    from diphorm.core.site import load_site

    site = load_site(small_site)
    assert site.crs == "EPSG:32633" and site.timezone == "Europe/Rome"
    assert [s.id for s in site.surfaces] == ["e0", "e1"]
    tc = site.surfaces[1].valid_from
    assert site.surface_at(tc).id == "e1"
    assert site.surface_at(tc - dt.timedelta(seconds=1)).id == "e0"
    cam = site.camera("cam1")
    assert cam.file.is_file() and set(cam.masks) == {"aoi", "stable", "vegetation"}
    assert site.dic["patch"] == 40


def test_preview_and_labels(small_site):
    """The contact sheet and the displacement figure exist; every photo has a label."""
    assert (small_site / "preview" / "contact_sheet.png").stat().st_size > 10_000
    assert (small_site / "preview" / "displacement.png").stat().st_size > 10_000
    labels = list(csv.DictReader(open(small_site / "truth" / "labels.csv")))
    assert [list(r) for r in labels][0] == ["image", "rating", "reason"]
    photos = sorted(p.name for p in (small_site / "incoming" / "cam1").glob("*.jpg"))
    assert sorted(r["image"] for r in labels) == photos


def test_deterministic(small_site, tmp_path):
    """Same seed → byte-identical photos, CSVs, scans and rasters (GeoPackage and DBF
    headers hold write dates, so those are compared by content); progress is reported."""
    import hashlib

    import geopandas as gpd

    from diphorm.core.synthetic import generate_site
    from diphorm.core.synthetic._truth import params_of

    seen = []
    generate_site(tmp_path / "again", params_of(small_site), workers=1, progress=seen.append)
    # the progress callback: percentages rising from the start to 100, one per photo at least
    assert seen[0] <= 10 and seen[-1] == 100
    assert all(b >= a for a, b in zip(seen, seen[1:])), seen
    assert len(set(seen)) >= len(params_of(small_site).photo_times()) + 4
    files = [p.relative_to(small_site) for p in small_site.rglob("*")
             if p.is_file() and p.suffix not in {".gpkg", ".dbf"}
             and p.name != "generate_summary.json" and "preview" not in p.parts]
    assert len(files) > 20
    for rel in files:
        a = hashlib.sha1((small_site / rel).read_bytes()).hexdigest()
        b = hashlib.sha1((tmp_path / "again" / rel).read_bytes()).hexdigest()
        assert a == b, rel
    ra = gpd.read_file(small_site / "rois.gpkg", layer="rois")
    rb = gpd.read_file(tmp_path / "again" / "rois.gpkg", layer="rois")
    assert all(a.equals(b) for a, b in zip(ra.geometry, rb.geometry))


def test_the_model_cache_tells_apart_sites_that_differ_only_in_extra():
    """``SiteParams.extra`` is left out of the params' equality: the model cache must not give
    the model of a site with ``no_collapse`` to the same site with its collapse."""
    import dataclasses

    from diphorm.core.synthetic import site_params
    from diphorm.core.synthetic._model import site_model

    p = site_params("tiny", days=3, seed=0)
    q = dataclasses.replace(p, extra={"no_collapse": True})
    assert p == q                                      # what made the old cache share them
    mq = site_model(q)
    mp = site_model(p)
    assert mp is not mq
    assert mp.params.collapse_time is not None and mq.params.collapse_time is None
    assert site_model(p) is mp                         # still a cache


def test_a_shadow_map_does_not_depend_on_which_sun_asked_first():
    """Two suns of one cache bin (1.5° of azimuth, 1° of elevation), asked in either order by
    two fresh scenes: the same map — a photo's shadows must not depend on what its worker
    rendered before (with several workers the generated site changed between generations)."""
    import math

    from diphorm.core.synthetic import site_params
    from diphorm.core.synthetic._model import SiteModel

    def sun(az_deg, el_deg):
        a, e = math.radians(az_deg), math.radians(el_deg)
        return np.array([math.sin(a) * math.cos(e), math.cos(a) * math.cos(e), math.sin(e)])

    p = site_params("tiny", days=3, seed=0)
    s1, s2 = sun(250.2, 6.6), sun(250.7, 7.4)        # one bin: 250.2/1.5 ≈ 250.7/1.5 ≈ 167
    first = SiteModel(p).scene
    m1 = first.shadow_map(0, s1)[0]
    assert first.shadow_map(0, s2)[0] is m1           # still a cache
    second = SiteModel(p).scene
    m2 = second.shadow_map(0, s2)[0]
    np.testing.assert_array_equal(m1, m2)
    assert 0 < m1.mean() < 1                          # a low sun: some of the slope in shadow
