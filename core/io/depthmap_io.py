"""The depth-map folder: image-space GeoTIFFs + a JSON description, and its cache (DESIGN §4).

A folder written by :func:`write_depth_map` holds rasters on the pixel grid of the camera's
undistorted image (image-space transform, so they overlay the photo in QGIS; no raster CRS, since
the grid is not a map — the CRS of the *values* is in ``depthmap.json``):

``xyz.tif``        3 bands float64: world X, Y, Z (site CRS, metres), NaN where not valid
``normal.tif``     3 bands float32: unit normal (E, N, Up components), towards the camera
``theta_deg.tif``  float32: angle between normal and line of sight, degrees
``gsd_m.tif``      float32: GSD along the surface, metres per pixel
``range_m.tif``    float32: distance from the camera centre, metres
``valid.tif``      uint8: 1 valid, 0 no data / sky, 2 occluded, 3 outside the scan
``depthmap.json``  format, camera, CRS, codes, files, construction parameters, statistics
``arrays/*.npy``   (written by ``read_depth_map(mmap=True)``) depth, normal, valid, θ, GSD,
                   range as the reader holds them, memory-mapped by the run's workers
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..camera import Camera
from ..errors import InputError
from ..surface import VALID, VALID_CODES, DepthMap, build_depth_map, open_surface
from .rasters import read_raster, write_raster

__all__ = [
    "DEPTHMAP_FORMAT",
    "cached_depth_map",
    "camera_hash",
    "file_hash",
    "read_depth_map",
    "write_depth_figures",
    "write_depth_map",
]

DEPTHMAP_FORMAT = "diphorm-depthmap/1"
NAN32 = np.float32(np.nan)


def write_depth_map(depth_map: DepthMap, out_dir, figures: bool = False) -> Path:
    """Write ``depth_map`` into ``out_dir`` (created); returns the JSON path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dm = depth_map
    tags = {"diphorm": DEPTHMAP_FORMAT, "world_crs": dm.crs or ""}
    xyz = np.moveaxis(dm.xyz, -1, 0)
    write_raster(out / "xyz.tif", xyz.astype(np.float64), nodata=float("nan"),
                 descriptions=["X (m)", "Y (m)", "Z (m)"], tags=tags)
    write_raster(out / "normal.tif", np.moveaxis(dm.normal, -1, 0).astype(np.float32),
                 nodata=float("nan"), descriptions=["normal E", "normal N", "normal Up"],
                 tags=tags)
    for name, desc in (("theta_deg", "theta (deg)"), ("gsd_m", "GSD along surface (m/px)"),
                       ("range_m", "range (m)")):
        write_raster(out / f"{name}.tif", getattr(dm, name).astype(np.float32),
                     nodata=float("nan"), descriptions=[desc], tags=tags)
    write_raster(out / "valid.tif", dm.valid.astype(np.uint8),
                 descriptions=["validity code"], tags=tags)
    ok = dm.valid == VALID
    stats = {}
    for name in ("theta_deg", "gsd_m", "range_m"):
        a = getattr(dm, name)[ok]
        a = a[np.isfinite(a)]
        stats[name] = ({"min": float(a.min()), "median": float(np.median(a)),
                        "max": float(a.max())} if a.size else None)
    meta = {
        "format": DEPTHMAP_FORMAT,
        "crs": dm.crs,
        "width": dm.camera.width,
        "height": dm.camera.height,
        "pixel_convention": "x = col, y = row, top-left pixel centre (0, 0); undistorted image",
        "files": {
            "xyz": "xyz.tif", "normal": "normal.tif", "theta_deg": "theta_deg.tif",
            "gsd_m": "gsd_m.tif", "range_m": "range_m.tif", "valid": "valid.tif",
        },
        "valid_codes": {str(k): v for k, v in VALID_CODES.items()},
        "fraction_valid": float(ok.mean()),
        "stats": stats,
        "camera": dm.camera.to_dict(),
        "metadata": dm.metadata,
    }
    if figures:
        meta["figures"] = [p.name for p in write_depth_figures(dm, out)]
    path = out / "depthmap.json"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(meta, indent=2, default=str))
    os.replace(tmp, path)
    return path


#: The arrays of a depth map as the monitoring run reads them (``arrays/<name>.npy``).
_ARRAYS = ("depth", "normal", "valid", "theta_deg", "gsd_m", "range_m")


def _save_npy(path: Path, array: np.ndarray) -> None:
    """``array`` as ``path`` (.npy), written to a hidden temporary name and renamed."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        np.save(fh, np.ascontiguousarray(array))
    os.replace(tmp, path)


def _mapped(folder: Path, jpath: Path):
    """The arrays of ``folder`` memory-mapped from ``arrays/`` (None if not written yet)."""
    adir = folder / "arrays"
    paths = [adir / f"{k}.npy" for k in _ARRAYS]
    if not all(p.is_file() for p in paths):
        return None
    if min(p.stat().st_mtime for p in paths) < jpath.stat().st_mtime:
        return None                      # older than the depth map: rebuilt since
    return {k: np.load(p, mmap_mode="r") for k, p in zip(_ARRAYS, paths)}


def read_depth_map(folder, mmap: bool = False) -> DepthMap:
    """Read a folder written by :func:`write_depth_map`.

    ``mmap=True`` memory-maps the arrays from ``folder/arrays/*.npy`` (written from the
    GeoTIFFs the first time, the same numbers to the last bit): a reader that samples a few
    thousand nodes then touches a few pages instead of decoding ~1 GB at 18 MP (float64 XYZ,
    normals, bands). The arrays are read-only.
    """
    d = Path(folder)
    jpath = d / "depthmap.json"
    if not jpath.is_file():
        raise InputError(
            f"{d} is not a depth-map folder (no depthmap.json): build one with 'diphorm depthmap'"
        )
    try:
        meta = json.loads(jpath.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"cannot read {jpath}: {exc}") from exc
    if meta.get("format") != DEPTHMAP_FORMAT:
        raise InputError(f"{jpath}: not a DIPHORM depth map (format {meta.get('format')!r})")
    camera = Camera.from_dict(meta["camera"], source=str(jpath))
    if mmap:
        arrays = _mapped(d, jpath)
        if arrays is None:
            dm = read_depth_map(d)
            (d / "arrays").mkdir(exist_ok=True)
            for k in _ARRAYS:
                _save_npy(d / "arrays" / f"{k}.npy", getattr(dm, k))
            arrays = _mapped(d, jpath)
        if arrays["depth"].shape != (camera.height, camera.width):
            raise InputError(f"{d}/arrays: depth is {arrays['depth'].shape[1]}×"
                             f"{arrays['depth'].shape[0]} but the camera is {camera.width}×"
                             f"{camera.height}; delete the folder to rebuild the depth map")
        return DepthMap(camera=camera, crs=meta.get("crs"), metadata=meta.get("metadata", {}),
                        **arrays)
    files = meta["files"]
    xyz = read_raster(d / files["xyz"])[0]
    normal = read_raster(d / files["normal"])[0]
    valid = read_raster(d / files["valid"])[0][0].astype(np.uint8)
    bands = {k: read_raster(d / files[k])[0][0].astype(np.float32)
             for k in ("theta_deg", "gsd_m", "range_m")}
    if xyz.shape[1:] != (camera.height, camera.width):
        raise InputError(f"{d}: xyz.tif is {xyz.shape[2]}×{xyz.shape[1]} but the camera is "
                         f"{camera.width}×{camera.height}; rebuild the depth map")
    xyz = np.moveaxis(xyz, 0, -1).astype(np.float64)
    depth = (xyz - camera.centre) @ camera.R[2]
    depth[valid != VALID] = np.nan
    return DepthMap(camera=camera, depth=depth, normal=np.moveaxis(normal, 0, -1),
                    valid=valid, crs=meta.get("crs"), metadata=meta.get("metadata", {}),
                    **bands)


def write_depth_figures(depth_map: DepthMap, out_dir) -> list:
    """θ, GSD and range maps as PNG figures (like the paper's Fig. 11)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    ok = depth_map.valid == VALID
    specs = (
        ("theta_deg", "θ: angle between normal and line of sight (°)", "viridis", (0, 90)),
        ("gsd_m", "GSD along the surface (m/px)", "magma", None),
        ("range_m", "range from the camera (m)", "cividis", None),
    )
    for name, title, cmap, lim in specs:
        a = np.where(ok, getattr(depth_map, name), np.nan)
        fig, ax = plt.subplots(figsize=(8, 8 * depth_map.shape[0] / depth_map.shape[1] + 0.6))
        finite = a[np.isfinite(a)]
        if lim is None and finite.size:
            lim = (float(np.percentile(finite, 1)), float(np.percentile(finite, 99)))
        im = ax.imshow(a, cmap=cmap, vmin=lim[0] if lim else None, vmax=lim[1] if lim else None,
                       interpolation="nearest")
        ax.set_title(f"{depth_map.camera.label}: {title}")
        ax.set_xlabel("x (px)")
        ax.set_ylabel("y (px)")
        fig.colorbar(im, ax=ax, shrink=0.8)
        p = out / f"{name}.png"
        fig.savefig(p, dpi=100, bbox_inches="tight")
        plt.close(fig)
        paths.append(p)
    return paths


def file_hash(path, block: int = 1 << 20) -> str:
    """SHA-256 of a file's bytes (hex, first 16 characters)."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(block), b""):
            h.update(chunk)
    return h.hexdigest()[:16]


def camera_hash(camera: Camera, **params) -> str:
    """Hash of a camera's geometry (and of construction parameters)."""
    d = camera.to_dict()
    key = {k: d[k] for k in ("K", "R", "t", "width", "height", "crs")}
    key["params"] = params
    return hashlib.sha256(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:16]


def cached_depth_map(camera: Camera, surface_path, cache_dir, crs: str | None = None,
                     progress=None, is_cancelled=None, mmap: bool = False,
                     **params) -> tuple[DepthMap, Path, bool]:
    """The depth map of ``camera`` on a surface file, from ``cache_dir`` when already built.

    The cache entry is ``cache_dir/depthmaps/<camera hash>_<surface file hash>/``; a change of
    pose, intrinsics, parameters or of the file's bytes gives a new entry. Returns
    ``(depth_map, folder, hit)``; ``mmap=True`` returns the cached map memory-mapped (see
    :func:`read_depth_map`), also right after building it.
    """
    key = f"{camera_hash(camera, crs=crs, **params)}_{file_hash(surface_path)}"
    folder = Path(cache_dir) / "depthmaps" / key
    if (folder / "depthmap.json").is_file():
        return read_depth_map(folder, mmap=mmap), folder, True
    surface = open_surface(surface_path, crs=crs)
    dm = build_depth_map(camera, surface, progress=progress, is_cancelled=is_cancelled, **params)
    dm.metadata["cache_key"] = key
    write_depth_map(dm, folder)
    if mmap:
        dm = read_depth_map(folder, mmap=True)
    return dm, folder, False
