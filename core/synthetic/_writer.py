"""Writing a complete synthetic site folder (DESIGN §4) from its settings."""

from __future__ import annotations

import csv
import datetime as dt
import io
import json
import math
import os
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ..io.rasters import write_raster
from ._model import site_model
from ._motion import ZONES, apply_basis, landslide_weight, motion_basis, nominal_rates
from ._params import SiteParams
from ._render import Conditions
from ._scans import crs_wkt, dem_grid, simulate_scan, write_las
from ._terrain import MATERIALS, SCAR
from ._weather import rate, schedule

__all__ = ["generate_site", "SiteSummary"]


def _cpu_seconds() -> float:
    """User + system CPU time of this process and its finished children, seconds."""
    try:
        import resource
    except ImportError:  # pragma: no cover - Windows
        return time.process_time()
    a = resource.getrusage(resource.RUSAGE_SELF)
    b = resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


class SiteSummary(dict):
    """What :func:`generate_site` wrote (a dict: paths, counts, timings)."""


def _iso(t: dt.datetime) -> str:
    return t.astimezone(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


# ---------------------------------------------------------------------- photos
def _exif_jpeg(bgr: np.ndarray, local: dt.datetime, params) -> bytes:
    import cv2
    import piexif

    ok, buf = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, 92])
    if not ok:  # pragma: no cover - OpenCV always encodes a uint8 BGR array
        raise RuntimeError("JPEG encoding failed")
    stamp = local.strftime("%Y:%m:%d %H:%M:%S").encode()
    off = local.strftime("%z")
    off = (off[:3] + ":" + off[3:]).encode()
    exif = {
        "0th": {piexif.ImageIFD.Make: b"Canon", piexif.ImageIFD.Model: b"Canon EOS 600D",
                piexif.ImageIFD.DateTime: stamp,
                piexif.ImageIFD.Software: b"diphorm synthetic site"},
        "Exif": {piexif.ExifIFD.DateTimeOriginal: stamp,
                 piexif.ExifIFD.DateTimeDigitized: stamp,
                 piexif.ExifIFD.OffsetTimeOriginal: off,
                 piexif.ExifIFD.FocalLength: (int(round(params.focal_mm * 10)), 10),
                 piexif.ExifIFD.PixelXDimension: params.width,
                 piexif.ExifIFD.PixelYDimension: params.height},
    }
    out = io.BytesIO()
    piexif.insert(piexif.dump(exif), buf.tobytes(), out)
    return out.getvalue()


def _render_one(args):
    """Render, label and write one photo (runs in a worker process, or inline)."""
    params, i, item, folder = args
    model = site_model(params)
    scene = model.scene
    cond = Conditions(**item["cond"])
    bgr, info = scene.render(item["time"], cond, distorted=True, seed=i, return_info=True)
    t_days = params.days_since_t0(item["time"])
    ref = scene.reference(scene.epoch_at(t_days), True)
    rating, reason, extra = rate(cond, info, ref["moving"])
    local = item["time"].astimezone(params.tz)
    data = _exif_jpeg(bgr, local, params)
    path = Path(folder) / item["name"]
    tmp = path.with_name("." + path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)
    thumb = None
    if item.get("thumb"):
        import cv2

        tw = 200
        thumb = cv2.resize(bgr, (tw, int(round(tw * bgr.shape[0] / bgr.shape[1]))),
                           interpolation=cv2.INTER_AREA)
    return dict(i=i, rating=rating, reason=reason, sun_el=info["sun_el"], sun_az=info["sun_az"],
                glare=info["glare"], gain=info["exposure_gain"], thumb=thumb, **extra)


# ---------------------------------------------------------------------- main
def generate_site(out_dir: str | os.PathLike, params: SiteParams, preview: bool = False,
                  workers: int = 1, progress: Callable[[float], None] | None = None
                  ) -> SiteSummary:
    """Write a complete synthetic site into ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        Site folder (created; existing generated files are overwritten).
    params : SiteParams
        Generator settings (:func:`site_params`).
    preview : bool
        Also write ``preview/contact_sheet.png`` and ``preview/displacement.png``.
    workers : int
        Processes used to render the photos (fork; 1 = in this process).
    progress : callable, optional
        ``progress(percent)`` with percent in 0–100.

    Returns
    -------
    SiteSummary
        Paths (relative to ``out_dir``), counts and timings.
    """
    progress = progress or (lambda p: None)
    t_start = time.perf_counter()
    cpu_start = _cpu_seconds()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    timings = {}
    model = site_model(params)
    scene, T, cam = model.scene, model.terrain, model.camera
    label = params.camera_label
    t0 = params.t0
    tc = params.collapse_time
    progress(1)
    # geometry of the photo's pixel grid for both epochs, the texture and the surface terms
    # of the pixels at rest (the workers inherit them); the undistorted grid's geometry is
    # only needed by the truth files, written by this process while the workers render
    scene.ensure_texture()
    progress(6)
    for e in (0, 1):
        ref = scene.reference(e, True)
        scene.moving_state(ref, 0.0)
        scene.prepare(ref)
    timings["geometry_s"] = round(time.perf_counter() - t_start, 2)
    progress(10)

    # ------------------------------------------------------------------ photos
    items = schedule(params)
    img_dir = out / "incoming" / label
    img_dir.mkdir(parents=True, exist_ok=True)
    for f in img_dir.glob("*.jpg"):
        f.unlink()
    step = max(1, len(items) // 48)
    for k, it in enumerate(items):
        it["thumb"] = preview and (k % step == 0)
    jobs = [(params, i, it, str(img_dir)) for i, it in enumerate(items)]
    t1 = time.perf_counter()
    # The photos render in worker processes (forked: they inherit the geometry and texture)
    # while this process writes the scans, DEMs and truth files.
    pool = futures = None
    if workers > 1 and len(jobs) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("fork"))
        futures = [pool.submit(_render_one, job) for job in jobs]
    # progress: the truth files count for 25 %, the photos for 60 % (they run together)
    done = {"files": 0.0, "photos": 0}

    def report(files=None):
        if files is not None:
            done["files"] = files
        progress(10 + 25 * done["files"] / 100.0 + 60 * done["photos"] / len(jobs))

    try:
        others = _write_static_files(out, model, params, items, report)
        results = []
        if futures is not None:
            for f in futures:
                results.append(f.result())
                done["photos"] += 1
                report()
        else:
            for job in jobs:
                results.append(_render_one(job))
                done["photos"] += 1
                report()
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    timings["photos_and_files_s"] = round(time.perf_counter() - t1, 2)

    truth = out / "truth"
    truth.mkdir(exist_ok=True)
    with open(truth / "labels.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["image", "rating", "reason"])
        for it, r in zip(items, results):
            w.writerow([it["name"], r["rating"], r["reason"]])
    with open(truth / "conditions.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["image", "datetime_utc", "datetime_local", "weather", "fog_m", "rain",
                    "snow_cover", "obstruction", "glare", "shadow_fraction", "sun_azimuth_deg",
                    "sun_elevation_deg", "shake_rx_rad", "shake_ry_rad", "shake_rz_rad",
                    "shake_px", "surface"])
        for it, r in zip(items, results):
            c = it["cond"]
            local = it["time"].astimezone(params.tz)
            w.writerow([it["name"], _iso(it["time"]), local.isoformat(), c["weather"],
                        c["fog_m"] or "", round(c["rain"], 3), round(c["snow_cover"], 3),
                        int(c["obstruction"] is not None), round(r["glare"], 3),
                        r["shadow_fraction"], round(r["sun_az"], 2), round(r["sun_el"], 2),
                        *(f"{v:.9f}" for v in c["shake"]), round(it["shake_px"], 3),
                        "e1" if (tc is not None and it["time"] >= tc) else "e0"])

    C_w, chunk = others["C_w"], others["chunk"]
    surfaces, depth_info = others["surfaces"], others["depth_info"]
    disp_files = others["disp_files"]
    gcp_rows, rts = others["gcp_rows"], others["rts"]
    meta = dict(
        format="diphorm-synthetic-truth/1", generator=params.to_dict(),
        latlon_origin=list(model.latlon()), grid_convergence_deg=model.grid_convergence_deg,
        local_frame={"origin": list(params.origin), "M_local_to_world": T.M.tolist()},
        camera_centre=C_w.tolist(), t0_utc=_iso(t0),
        collapse_utc=_iso(tc) if tc is not None else None,
        collapse_volume_m3=round(T.scar_volume_m3, 1), scar=SCAR,
        zones={z.name: dict(rate_mm_day=nominal_rates()[z.name][0],
                            rate_at_collapse_mm_day=nominal_rates()[z.name][1],
                            rate_after_mm_day=nominal_rates()[z.name][2]) for z in ZONES},
        metashape_chunk=chunk, gsd_median_m=scene.gsd_median_m,
        texture_cell_m=scene.texture.cell,
    )
    (truth / "site_truth.json").write_text(json.dumps(meta, indent=2, default=str))
    _write_site_toml(out, params, surfaces, depth_info, disp_files)
    progress(95)
    summary = SiteSummary(
        site=str(out), images=len(items), image_size=[cam.width, cam.height],
        surfaces=[s["id"] for s in surfaces], scan_points=[s["points"] for s in surfaces],
        gcps=gcp_rows, rts_targets=rts["targets"], rts_rows=rts["rows"],
        ratings={str(k): sum(1 for r in results if r["rating"] == k) for k in range(1, 6)},
        collapse_utc=_iso(tc) if tc is not None else None,
    )
    if preview:
        from ._preview import contact_sheet, displacement_figure

        contact_sheet(out / "preview" / "contact_sheet.png", items, results)
        displacement_figure(out / "preview" / "displacement.png", out, model, params)
        summary["preview"] = ["preview/contact_sheet.png", "preview/displacement.png"]
    timings["total_s"] = round(time.perf_counter() - t_start, 2)
    timings["cpu_s"] = round(_cpu_seconds() - cpu_start, 2)  # this process + its workers
    summary["timings"] = timings
    progress(100)
    return summary


# ---------------------------------------------------------------------- helpers
def _write_static_files(out: Path, model, params, items, progress) -> dict:
    """Everything but the photos: camera files, truth depth, masks, scans, DEMs, GCPs, RTS,
    ROIs, truth displacement rasters. Returns what the summary and site.toml need."""
    from ..io.rasters import write_raster

    scene, T, cam = model.scene, model.terrain, model.camera
    label = params.camera_label
    t0 = params.t0
    tc = params.collapse_time
    truth = out / "truth"
    truth.mkdir(exist_ok=True)

    # ------------------------------------------------------------------ camera files
    from ..camera import Camera

    R_w, C_w = model.world_pose()
    camera = Camera.from_centre(cam.K, cam.dist, R_w, C_w, cam.width, cam.height,
                                crs=params.crs, label=label, rmse_px=0.0,
                                metadata={"source": "diphorm synthetic site (true camera)",
                                          "body": "Canon EOS 600D (APS-C, 22.3 mm)",
                                          "focal_mm": params.focal_mm})
    camera.save(out / "cameras" / f"{label}.json")
    from ._exports import metashape_xml

    wkt = crs_wkt(params.crs)
    gcp_photo = next(it["name"] for it in items if it["gcp_photo"])
    xml, chunk = metashape_xml(cam.K, cam.dist, R_w, C_w, cam.width, cam.height, wkt,
                               gcp_photo.rsplit(".", 1)[0], np.round(C_w, 0))
    (out / "cameras" / f"{label}_metashape.xml").write_text(xml)

    # ------------------------------------------------------------------ truth depth + masks
    epochs = [("e0", 0, t0)] + ([("e1", 1, tc)] if tc is not None else [])
    depth_info = {}
    for sid, e, te in epochs:
        ref = scene.reference(e, False)
        X0, Xt, rng, mv = scene.surface_state(ref, params.days_since_t0(te))
        xyz = np.full((cam.height * cam.width, 3), np.nan)
        xyz[ref["hit"]] = T.to_world(Xt)
        write_raster(truth / "depth" / sid / "xyz.tif",
                     xyz.T.reshape(3, cam.height, cam.width), crs=None, nodata=float("nan"),
                     descriptions=["X", "Y", "Z"],
                     tags={"crs": params.crs, "surface": sid, "time_utc": _iso(te),
                           "pixel_grid": "undistorted image of " + label})
        depth_info[sid] = f"truth/depth/{sid}/xyz.tif"
    _write_masks(out, model, label)
    progress(25)

    # ------------------------------------------------------------------ scans and DEMs
    surf = out / "surfaces"
    surf.mkdir(exist_ok=True)
    surfaces = []
    for sid, e, te in epochs:
        td = params.days_since_t0(te)
        xyz_l, inten = simulate_scan(model, e, td, params.tls_points, params.seed)
        xyz_w = T.to_world(xyz_l)
        gps = te.timestamp() - 315964800.0 - 1e9  # adjusted GPS time (LAS 1.4 convention)
        write_las(surf / f"scan_{sid}.laz", xyz_w, inten, params.crs, gps)
        z, gt = dem_grid(model, e, td)
        write_raster(surf / f"dem_{sid}.tif", z, geotransform=gt, crs=params.crs,
                     nodata=float("nan"), descriptions=["height_m"])
        surfaces.append(dict(id=sid, scan=f"surfaces/scan_{sid}.laz", dem=f"surfaces/dem_{sid}.tif",
                             valid_from=te, points=int(len(xyz_w))))
        progress(25 + 25 * len(surfaces) / len(epochs))

    # ------------------------------------------------------------------ GCPs, RTS, ROIs
    gcp_rows = _write_gcps(out, model, gcp_photo, params)
    rts = _write_rts(out, model, params)
    _write_rois(out, model, params)
    progress(70)

    disp_files = _write_truth_displacements(out, model, params, epochs)
    progress(100)
    return dict(R_w=R_w, C_w=C_w, chunk=chunk, surfaces=surfaces, depth_info=depth_info,
                gcp_rows=gcp_rows, rts=rts, disp_files=disp_files)


def _write_masks(out: Path, model, label: str) -> None:
    """AOI, stable anchors and vegetation as PNG masks of the undistorted image (255 = in)."""
    import cv2

    scene, T, cam = model.scene, model.terrain, model.camera
    ref = scene.reference(0, False)
    X = ref["X"]
    hit = ref["hit"]
    mat = np.zeros(hit.size, dtype=np.uint8)
    mat[hit] = T.material(X[hit, 0], X[hit, 1], 0)
    w = np.zeros(hit.size)
    w[hit] = landslide_weight(X[hit, 0], X[hit, 1])
    aoi = hit & (w > 0.02)
    stable = hit & (w == 0) & np.isin(mat, [MATERIALS["bedrock"], MATERIALS["concrete"]])
    veg = hit & (mat == MATERIALS["vegetation"])
    d = out / "masks"
    d.mkdir(exist_ok=True)
    for name, m in (("aoi", aoi), ("stable", stable), ("vegetation", veg)):
        img = (m.reshape(cam.height, cam.width) * 255).astype(np.uint8)
        cv2.imwrite(str(d / f"{label}_{name}.png"), img)


def _write_gcps(out: Path, model, image_name: str, params) -> int:
    """15 GCPs on stable, visible points; u, v in the original photo with ~1 px picking noise."""
    scene, T, cam = model.scene, model.terrain, model.camera
    ref = scene.reference(0, False)
    hit = ref["hit"]
    X = ref["X"]
    W, H = cam.width, cam.height
    mat = np.zeros(hit.size, dtype=np.uint8)
    mat[hit] = T.material(X[hit, 0], X[hit, 1], 0)
    w = np.zeros(hit.size)
    w[hit] = landslide_weight(X[hit, 0], X[hit, 1])
    ok = hit & (w == 0) & (mat != MATERIALS["water"])
    rng = np.random.default_rng([params.seed, 8])
    ys, xs = np.divmod(np.arange(hit.size), W)
    rows = []
    # one GCP per cell of a 5 × 3 grid over the image (well spread, non-planar)
    for gy in range(3):
        for gx in range(5):
            sel = ok & (xs >= gx * W / 5 + 0.05 * W / 5) & (xs < (gx + 1) * W / 5 - 0.05 * W / 5)
            sel &= (ys >= gy * H / 3 + 0.05 * H / 3) & (ys < (gy + 1) * H / 3 - 0.05 * H / 3)
            cand = np.flatnonzero(sel)
            if cand.size == 0:
                continue
            k = int(rng.choice(cand))
            rows.append(X[k])
    P = np.array(rows)
    uv, _ = cam.project(P, distorted=True)
    noise = rng.normal(0.0, 1.0 / math.sqrt(2.0), uv.shape)   # 1 px RMS (radial)
    uvn = uv + noise
    Wd = T.to_world(P)
    with open(out / "gcps.csv", "w", newline="") as fh:
        fh.write(f"# GCPs of camera {params.camera_label}, photo {image_name}; x, y, z in "
                 f"{params.crs} (m); u, v = pixel (col, row) of the original photo, top-left "
                 "pixel centre (0, 0); picking noise 1 px RMS\n")
        w_ = csv.writer(fh)
        w_.writerow(["id", "x", "y", "z", "u", "v"])
        for i, (p, q) in enumerate(zip(Wd, uvn), start=1):
            w_.writerow([f"GCP{i:02d}", f"{p[0]:.3f}", f"{p[1]:.3f}", f"{p[2]:.3f}",
                         f"{q[0]:.2f}", f"{q[1]:.2f}"])
    with open(out / "truth" / "gcps_true.csv", "w", newline="") as fh:
        w_ = csv.writer(fh)
        w_.writerow(["id", "u_true", "v_true"])
        for i, q in enumerate(uv, start=1):
            w_.writerow([f"GCP{i:02d}", f"{q[0]:.4f}", f"{q[1]:.4f}"])
    return len(rows)


#: RTS targets: id, zone, local (x, y), installed day (fraction of the series), comment.
TARGETS = (
    ("T01", "upper", 120.0, 165.0, 0.0), ("T02", "upper", 190.0, 172.0, 0.0),
    ("T03", "central", 90.0, 55.0, 0.0), ("T04", "central", 125.0, 75.0, 0.0),
    ("T05", "central", 100.0, 88.0, 0.3), ("T06", "lateral", 215.0, 50.0, 0.0),
    ("T07", "lateral", 236.0, 76.0, 0.3), ("T08", "front", 142.0, 110.0, 0.0),
    ("T09", "front", 160.0, 115.0, 0.0), ("T10", "front", 178.0, 100.0, 0.0),
    ("T11", "toe", 150.0, 14.0, 0.0), ("T12", "stable", 300.0, 60.0, 0.0),
    ("T13", "stable", 5.0, 40.0, 0.0), ("T14", "stable", 232.0, -22.0, 0.0),
)


def _write_rts(out: Path, model, params) -> dict:
    """rts/targets.shp (PointZ, install positions) and rts/series.csv (hourly, 2 mm noise)."""
    import geopandas as gpd
    from shapely.geometry import Point

    T = model.terrain
    tc = params.collapse_time
    tc_days = model.scene.t_collapse
    rng = np.random.default_rng([params.seed, 9])
    t_first = params.t0.replace(minute=0, second=0)
    t_end = params.photo_times()[-1] + dt.timedelta(hours=6)
    hours = int((t_end - t_first).total_seconds() // 3600)
    rows, feats, truth_rows = [], [], []
    for tid, zone, x, y, inst in TARGETS:
        z = float(T.height(np.array([x]), np.array([y]), 0)[0])
        X0 = np.array([[x, y, z]])
        t_inst = t_first + dt.timedelta(hours=math.ceil(inst * params.days * 24))
        in_scar = ((x - SCAR["cx"]) / SCAR["ax"]) ** 2 + ((y - SCAR["cy"]) / SCAR["ay"]) ** 2 < 1
        destroyed = tc if (tc is not None and in_scar) else None
        gaps = []
        for _ in range(2):
            g0 = rng.uniform(0, hours)
            gaps.append((g0, g0 + rng.uniform(6, 36)))
        pos_inst = None
        basis = motion_basis(T, X0[:, 0], X0[:, 1])    # D(X0, t) = apply_basis(basis, t)
        for h in range(hours + 1):
            t = t_first + dt.timedelta(hours=h)
            if t < t_inst or (destroyed is not None and t >= destroyed):
                continue
            d = apply_basis(basis, params.days_since_t0(t), tc_days)
            Wp = T.to_world(X0 + d)[0]
            if pos_inst is None:
                pos_inst = Wp
            truth_rows.append([tid, _iso(t), *(f"{v:.4f}" for v in Wp)])
            if any(a <= h < b for a, b in gaps):
                continue
            noisy = Wp + rng.normal(0.0, 0.002, 3)
            rows.append([tid, _iso(t), *(f"{v:.4f}" for v in noisy)])
        feats.append(dict(id=tid, zone=zone, E=round(pos_inst[0], 4), N=round(pos_inst[1], 4),
                          H=round(pos_inst[2], 4), installed=t_inst.strftime("%Y-%m-%d %H:%M"),
                          destroyed=destroyed.strftime("%Y-%m-%d %H:%M") if destroyed else "",
                          geometry=Point(*pos_inst)))
    rows.sort(key=lambda r: (r[1], r[0]))
    d = out / "rts"
    d.mkdir(exist_ok=True)
    with open(d / "series.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["target_id", "datetime", "E", "N", "H"])
        w.writerows(rows)
    with open(out / "truth" / "rts_true.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["target_id", "datetime", "E", "N", "H"])
        w.writerows(truth_rows)
    gdf = gpd.GeoDataFrame(feats, geometry="geometry", crs=params.crs)
    for f in d.glob("targets.*"):
        f.unlink()
    gdf.to_file(d / "targets.shp", driver="ESRI Shapefile")
    return {"targets": len(feats), "rows": len(rows)}


def _ellipse(cx, cy, ax, ay, n=48):
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.column_stack([cx + ax * np.cos(a), cy + ay * np.sin(a), np.zeros(n)])


def _write_rois(out: Path, model, params) -> None:
    """rois.gpkg: layer ``rois`` (six polygons) and layer ``aoi`` (the landslide outline)."""
    import geopandas as gpd
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    T = model.terrain
    rates = nominal_rates()
    recs = []
    for i, z in enumerate(ZONES, start=1):
        ring = T.to_world(_ellipse(z.cx, z.cy, 0.45 * z.ax, 0.45 * z.ay))[:, :2]
        recs.append(dict(roi=f"ROI{i}", zone=z.name, rate_mm_day=rates[z.name][0],
                         geometry=Polygon(ring)))
    ring = T.to_world(_ellipse(300.0, 95.0, 9.0, 28.0))[:, :2]
    recs.append(dict(roi="ROI6", zone="stable", rate_mm_day=0.0, geometry=Polygon(ring)))
    from ..io.layers import to_gpkg

    # GeoPackage 1.2: QGIS 3.22 (GDAL 3.6) opens it without a warning
    to_gpkg(gpd.GeoDataFrame(recs, geometry="geometry", crs=params.crs), out / "rois.gpkg",
            "rois")
    aoi = unary_union([Polygon(T.to_world(_ellipse(z.cx, z.cy, z.ax, z.ay, 96))[:, :2])
                       for z in ZONES])
    to_gpkg(gpd.GeoDataFrame([dict(name="landslide")], geometry=[aoi], crs=params.crs),
            out / "rois.gpkg", "aoi")


def _truth_dates(params, tc) -> list[dt.datetime]:
    """Times of the truth displacement rasters: the last photo of every 7th day, the last
    photo before the collapse, the first after it and the last photo."""
    times = params.photo_times()
    per_day = len(params.times)
    picks = {times[min(len(times) - 1, d * per_day + per_day - 1)]
             for d in range(0, params.days, 7)}
    picks.add(times[-1])
    if tc is not None:
        before = [t for t in times if t < tc]
        after = [t for t in times if t >= tc]
        if before:
            picks.add(before[-1])
        if after:
            picks.add(after[0])
    return sorted(p for p in picks if p > times[0])


def _write_truth_displacements(out: Path, model, params, epochs) -> list[str]:
    """truth/displacement/<YYYYmmdd_HHMM>.tif: per undistorted pixel, the true displacement
    since the start of the surface epoch valid then (bands de_mm, dn_mm, dz_mm, u_px, v_px)."""
    from ._truth import true_displacement_local

    scene, T, cam = model.scene, model.terrain, model.camera
    files = []
    for t in _truth_dates(params, params.collapse_time):
        sid, e, te = [ep for ep in epochs if ep[2] <= t][-1]
        ref = scene.reference(e, False)
        _, Xe, _, _ = scene.surface_state(ref, params.days_since_t0(te))
        d = true_displacement_local(model, Xe, t, te)
        bands = np.full((5, cam.height * cam.width), np.nan)
        hit = ref["hit"]
        dw = d @ T.M.T
        bands[0, hit], bands[1, hit], bands[2, hit] = (dw * 1000.0).T
        p0, _ = cam.project(Xe, distorted=False)
        p1, _ = cam.project(Xe + np.nan_to_num(d), distorted=False)
        bands[3, hit] = p1[:, 0] - p0[:, 0]
        bands[4, hit] = p1[:, 1] - p0[:, 1]
        bands[3:, hit] = np.where(np.isnan(d[:, :2].T), np.nan, bands[3:, hit])
        name = f"truth/displacement/{t.astimezone(params.tz):%Y%m%d_%H%M}.tif"
        write_raster(out / name, bands.reshape(5, cam.height, cam.width).astype(np.float32),
                     nodata=float("nan"), descriptions=["de_mm", "dn_mm", "dz_mm", "u_px", "v_px"],
                     tags={"time_utc": _iso(t), "reference_utc": _iso(te), "surface": sid,
                           "pixel_grid": "undistorted image of " + params.camera_label})
        files.append(name)
    return files


def _toml_str(s: str) -> str:
    return json.dumps(s, ensure_ascii=False)


def _write_site_toml(out: Path, params, surfaces, depth_info, disp_files) -> None:
    label = params.camera_label
    tz = params.tz
    lines = [
        "# DIPHORM site file (format: docs/site_toml.md). Written by `diphorm sample`.",
        'format = "diphorm-site/1"',
        f"name = {_toml_str('Synthetic landslide (Perarolo di Cadore), seed ' + str(params.seed))}",
        f"crs = {_toml_str(params.crs)}",
        f"timezone = {_toml_str(params.timezone)}",
        "",
        "[[cameras]]",
        f"id = {_toml_str(label)}",
        f'file = "cameras/{label}.json"',
        f'images = "images/{label}"',
        f'metashape = "cameras/{label}_metashape.xml"',
        'gcps = "gcps.csv"',
        f'masks = {{ space = "undistorted", aoi = "masks/{label}_aoi.png", '
        f'stable = "masks/{label}_stable.png", vegetation = "masks/{label}_vegetation.png" }}',
        "",
        "[[sources]]",
        f"camera = {_toml_str(label)}",
        'type = "folder"',
        f'path = "incoming/{label}"',
        'pattern = "*.jpg"',
        "",
    ]
    for s in surfaces:
        lines += [
            "[[surfaces]]",
            f"id = {_toml_str(s['id'])}",
            f"file = {_toml_str(s['scan'])}",
            f"dem = {_toml_str(s['dem'])}",
            f"valid_from = {s['valid_from'].astimezone(tz).isoformat()}",
            "",
        ]
    lines += [
        "[rois]",
        'file = "rois.gpkg"',
        'layer = "rois"',
        'id_field = "roi"',
        "",
        "[targets]",
        'points = "rts/targets.shp"',
        'series = "rts/series.csv"',
        'id_field = "id"',
        "",
        "[dic]",
        "patch = 40",
        "spacing = 20",
        "search = 16",
        "ncc_min = 0.70",
        "percentile = 99.0",
        "",
        "[projection]",
        "theta_max_deg = 70.0",
        "",
        "[quality]",
        "min_rating = 3",
        "",
        "[stabilise]",
        "max_shift_px = 10.0",
        "",
        "[run]",
        "# the stable ROI is held out of the camera-motion fit: diphorm evaluate's control zone",
        'control_roi = "ROI6"',
        "",
        "[truth]",
        'labels = "truth/labels.csv"',
        'conditions = "truth/conditions.csv"',
        'rts = "truth/rts_true.csv"',
        'metadata = "truth/site_truth.json"',
        "depth = { " + ", ".join(f"{k} = {_toml_str(v)}" for k, v in depth_info.items()) + " }",
        "displacement = [" + ", ".join(_toml_str(f) for f in disp_files) + "]",
        "",
        "[generator]",
        f"size = {_toml_str(params.size)}",
        f"seed = {params.seed}",
        f"days = {params.days}",
        f"start = {_toml_str(params.start)}",
        f"width = {params.width}",
        "",
    ]
    (out / "site.toml").write_text("\n".join(lines))
