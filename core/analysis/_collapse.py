"""Collapse detection from the photo sequence itself: a sudden, local, lasting change of the
scene (as the companion study of the same landslide, Remote Sensing 2024, 16, 3233, did with a
structural-similarity drop).

Each photo is compared with the per-pixel median of the ``history`` photos before it, after
three steps that make the comparison blind to light and weather: a reduction to about
``work_width`` px (camera shake and the slow motion of the slope become sub-pixel), a local
contrast normalisation (``(I − local mean) / local std``, so exposure and haze cancel), and a
global translation measured by phase correlation. The structural similarity (SSIM) of the two
normalised images is computed per pixel; its *drop* is the photo's median SSIM minus the local
SSIM, smoothed, so that rain or fog lowering the whole image does not count. The first
``learn`` photos only teach each pixel its usual drop (moving shadows, vegetation, the motion
itself): afterwards a pixel is changed when its drop exceeds both ``drop_min`` and the 90th
percentile of its own past drops plus ``margin``. The largest changed region of at least
``min_area_fraction`` of the image that is still changed in the next ``confirm`` photos
(against the same reference: a passing person or a drop on the lens is not a collapse) is the
event; its time bracket is (last photo before, first photo showing it). After an event the
reference and the learning restart from the new scene. Flat areas (sky, water) are not
watched. Pixel coordinates: ``(x, y) = (col, row)`` of the images given (undistorted images of
the camera for :func:`locate_collapse`), pixel centre (0, 0).

Measured on the small synthetic site (benchmarks/collapse_sample_site.py, photos rated ≥ 3,
the AOI watched): the collapse is found in the first usable photo after it, at its place
(IoU 0.37 with the true scar), with three false events in 50 photos (one where the weather
turned from clear to overcast). An experimental detector: treat an event as a prompt to look
at the photos.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

__all__ = ["CollapseEvent", "change_map", "detect_collapses", "locate_collapse",
           "nodes_in_collapse", "ssim_map"]


def ssim_map(a: np.ndarray, b: np.ndarray, sigma: float = 1.5, data_range: float = 8.0
             ) -> np.ndarray:
    """Per-pixel structural similarity of two float images (Gaussian window of ``sigma``).

    ``data_range`` sets the stabilising constants ``C1 = (0.01 L)², C2 = (0.03 L)²``; the
    normalised images used here span about ±4.
    """
    from scipy.ndimage import gaussian_filter

    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    c1, c2 = (0.01 * data_range) ** 2, (0.03 * data_range) ** 2

    def g(x):   # the 11-tap window of Wang et al. (2004) for σ = 1.5: truncated at 3.5σ
        return gaussian_filter(x, sigma, truncate=3.5)

    ma, mb = g(a), g(b)
    va = g(a * a) - ma * ma
    vb = g(b * b) - mb * mb
    cov = g(a * b) - ma * mb
    return ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2))


def _grey(img: np.ndarray) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim == 3:
        a = a[..., :3].astype(np.float64) @ np.array([0.114, 0.587, 0.299])  # BGR → luma
    return a.astype(np.float64)


def _normalise(img: np.ndarray, factor: int, sigma: float) -> tuple[np.ndarray, np.ndarray]:
    """Reduced, contrast-normalised image and its relative local contrast (std / median)."""
    import cv2
    from scipy.ndimage import gaussian_filter

    g = _grey(img)
    if factor > 1:
        h, w = g.shape
        g = cv2.resize(g, (w // factor, h // factor), interpolation=cv2.INTER_AREA)
    m = gaussian_filter(g, sigma)
    s = np.sqrt(np.maximum(gaussian_filter(g * g, sigma) - m * m, 0.0))
    med = max(float(np.median(s)), 1e-6)
    return (g - m) / (s + 0.05 * med + 1e-6), s / med


def _align(ref: np.ndarray, img: np.ndarray) -> np.ndarray:
    """Shift ``img`` onto ``ref`` by their phase-correlation translation."""
    import cv2

    (dx, dy), _ = cv2.phaseCorrelate(ref.astype(np.float32), img.astype(np.float32))
    if not (abs(dx) < ref.shape[1] / 4 and abs(dy) < ref.shape[0] / 4):
        return img
    M = np.float32([[1, 0, -dx], [0, 1, -dy]])
    return cv2.warpAffine(img.astype(np.float32), M, (img.shape[1], img.shape[0]),
                          flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT).astype(
        np.float64)


def change_map(current: np.ndarray, reference: np.ndarray, smooth: float = 2.0,
               valid: np.ndarray | None = None) -> np.ndarray:
    """SSIM drop of two normalised, reduced images: ``median(SSIM) − SSIM``, smoothed."""
    from scipy.ndimage import gaussian_filter

    s = ssim_map(_align(reference, current), reference)
    med = float(np.median(s if valid is None else s[valid]))
    d = gaussian_filter(med - s, smooth)
    if valid is not None:
        d = np.where(valid, d, 0.0)
    return d


@dataclass
class CollapseEvent:
    """A detected collapse.

    Attributes
    ----------
    index : int
        Index of the first photo showing it.
    time_before_utc, time_after_utc :
        Time bracket: the last photo without it, the first photo with it (as given).
    area_px : int
        Area of the changed region in pixels of the given images.
    area_fraction : float
        ... as a fraction of the image.
    bbox : (x0, y0, x1, y1)
        Bounding box, px (inclusive).
    centroid : (x, y)
        Region centroid, px.
    drop : float
        Mean SSIM drop in the region.
    confirmed_by : int
        Later photos that still show the change.
    mask : ndarray bool
        The region at the images' resolution.
    world : dict
        Filled by :func:`locate_collapse`.
    """

    index: int
    time_before_utc: object
    time_after_utc: object
    area_px: int
    area_fraction: float
    bbox: tuple
    centroid: tuple
    drop: float
    confirmed_by: int
    mask: np.ndarray = field(repr=False)
    world: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        def iso(t):
            return t.strftime("%Y-%m-%dT%H:%M:%SZ") if hasattr(t, "strftime") else str(t)

        return {"index": self.index, "time_before_utc": iso(self.time_before_utc),
                "time_after_utc": iso(self.time_after_utc), "area_px": self.area_px,
                "area_fraction": round(self.area_fraction, 5),
                "bbox_px": [int(v) for v in self.bbox],
                "centroid_px": [round(float(v), 1) for v in self.centroid],
                "drop": round(self.drop, 4), "confirmed_by": self.confirmed_by,
                "world": self.world,
                "message": "the surface changed: a new reference scan (surface epoch) is "
                           "needed from this date"}


#: The reference photos are chosen among the last LOOKBACK × history photos.
LOOKBACK = 8


def _seconds_of_day(t) -> float:
    if hasattr(t, "hour"):
        return t.hour * 3600.0 + t.minute * 60.0 + t.second
    return 0.0


def _reference(i, start, secs, history, norm, texture_min, valid, before=None,
               same_time_of_day=False):
    """Median of the previous photos of the scene taken nearest in time of day (the same
    light and shadows), and the textured pixels to watch; (None, None) if < 2 photos."""
    end = i if before is None else before
    cand = np.arange(max(start, end - LOOKBACK * history), end)
    if cand.size < 2:
        return None, None
    dt_day = np.abs(secs[cand] - secs[i])
    dt_day = np.minimum(dt_day, 86400.0 - dt_day)
    if same_time_of_day:
        # nearest time of day first, then the most recent
        order = np.lexsort((-cand, np.round(dt_day / 1800.0)))
        pick = sorted(cand[order[:history]])
    else:
        pick = list(cand[-history:])
    refs = [norm(k) for k in pick]
    ref = np.median(np.stack([r[0] for r in refs]), axis=0)
    # only textured parts of the scene: in a flat sky the normalisation amplifies noise
    watch = np.median(np.stack([r[1] for r in refs]), axis=0) > texture_min
    if valid is not None:
        watch &= valid
    return ref, watch


def _regions(drop: np.ndarray, drop_min: float, min_px: int):
    import cv2

    m = (drop > drop_min).astype(np.uint8)
    m = cv2.morphologyEx(m, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
    out = []
    for k in range(1, n):
        if stats[k, cv2.CC_STAT_AREA] >= min_px:
            out.append(lab == k)
    out.sort(key=lambda r: -int(r.sum()))
    return out


def detect_collapses(images: Sequence, times: Sequence, history: int = 3,
                     drop_min: float = 0.25, min_area_fraction: float = 0.002,
                     confirm: int = 2, work_width: int = 100, valid: np.ndarray | None = None,
                     texture_min: float = 0.3, margin: float = 0.2, learn: int = 6,
                     progress: Callable[[float], None] | None = None) -> list[CollapseEvent]:
    """Find sudden local lasting changes in a photo sequence (see the module docstring).

    Parameters
    ----------
    images : sequence of ndarray or of callables returning one
        Photos of one camera, in time order, same size (grey or BGR); undistorted and
        stabilised ones are best (those of the monitoring run). Callables are loaded lazily.
    times : sequence
        Their times (aware datetimes, UTC).
    history : int
        Most recent photos in the reference median (at least 2).
    learn : int
        Photos compared only to learn each pixel's usual change before events are reported.
    drop_min : float
        SSIM drop of a changed pixel.
    min_area_fraction : float
        Smallest event, as a fraction of the image.
    confirm : int
        Later photos that must still show the region (its overlap with their change mask
        ≥ 50 %); an event in the last ``confirm`` photos is not reported.
    work_width : int
        Width the comparison works at (px).
    valid : ndarray bool, optional
        Area to watch (e.g. the AOI mask), at the images' resolution.
    margin : float
        Once three photos have been compared, a pixel counts as changed only when its drop
        exceeds the 90th percentile of its own past drops by ``margin`` (and ``drop_min``).
    texture_min : float
        Local contrast (relative to the image's median) below which a pixel is not watched
        (sky, water, snow fields: no structure to compare).

    Returns
    -------
    list of CollapseEvent
    """
    import cv2

    n = len(images)
    if len(times) != n:
        raise ValueError(f"{n} images but {len(times)} times")
    if history < 2:
        raise ValueError(f"history must be ≥ 2, got {history}")
    progress = progress or (lambda p: None)
    cache: dict = {}
    shape = None
    factor = 1

    def norm(i):
        nonlocal shape, factor
        if i not in cache:
            img = images[i]() if callable(images[i]) else images[i]
            if shape is None:
                shape = np.asarray(img).shape[:2]
                factor = max(1, int(round(shape[1] / work_width)))
            elif np.asarray(img).shape[:2] != shape:
                raise ValueError(f"image {i} is {np.asarray(img).shape[:2]}, not {shape}")
            a, b = _normalise(img, factor, sigma=4.0)
            cache[i] = (a.astype(np.float32), b.astype(np.float32))
            for k in [k for k in cache if k < i - LOOKBACK * history - 1]:
                del cache[k]
        return cache[i]

    norm(0)
    small_valid = None
    if valid is not None:
        v = np.asarray(valid, bool)
        if v.shape != shape:
            raise ValueError(f"valid mask is {v.shape}, images {shape}")
        small_valid = cv2.resize(v.astype(np.uint8), (cache[0][0].shape[1],
                                                      cache[0][0].shape[0]),
                                 interpolation=cv2.INTER_NEAREST).astype(bool)
    events = []
    secs = np.array([_seconds_of_day(t) for t in times])
    start = 0                                    # first photo of the current scene
    past_drops: list = []                        # drop maps of photos without an event
    i = start + 2
    while i < n:
        progress(100.0 * i / n)
        ref, watch = _reference(i, start, secs, history, norm, texture_min, small_valid)
        if ref is None:
            i += 1
            continue
        d = change_map(norm(i)[0], ref, valid=watch)
        # a pixel's own variability (moving shadows, vegetation) raises its threshold
        thr = drop_min
        if len(past_drops) < learn:
            # learning each pixel's usual change (light, vegetation, the slow motion itself)
            past_drops.append(d)
            i += 1
            continue
        if len(past_drops) >= 3:
            thr = np.maximum(drop_min, np.percentile(np.stack(past_drops[-3 * history:]), 90,
                                                     axis=0) + margin)
        excess = d - thr + drop_min
        min_px = max(4, int(min_area_fraction * d.size))
        regions = _regions(excess, drop_min, min_px)
        found = None
        for reg in regions[:3]:
            later = range(i + 1, min(n, i + 1 + confirm))
            if len(later) < confirm:
                break
            ok = 0
            for j in later:
                rj, wj = _reference(j, start, secs, history, norm, texture_min, small_valid,
                                    before=i)
                dj = change_map(norm(j)[0], rj, valid=wj)
                tj = thr if np.isscalar(thr) else thr[reg]
                if (dj[reg] > tj).mean() >= 0.5:
                    ok += 1
            if ok == confirm:
                found = (reg, ok, float(d[reg].mean()))
                break
        if found is not None:
            reg, ok, mean_drop = found
            full = cv2.resize(reg.astype(np.uint8), (shape[1], shape[0]),
                              interpolation=cv2.INTER_NEAREST).astype(bool)
            ys, xs = np.nonzero(full)
            events.append(CollapseEvent(
                index=i, time_before_utc=times[i - 1], time_after_utc=times[i],
                area_px=int(full.sum()), area_fraction=float(full.mean()),
                bbox=(int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())),
                centroid=(float(xs.mean()), float(ys.mean())), drop=mean_drop,
                confirmed_by=ok, mask=full))
            start = i                            # the new scene is the new reference
            past_drops = []
            i = start + 2
            continue
        past_drops.append(d)
        i += 1
    progress(100.0)
    return events


def locate_collapse(event: CollapseEvent, xyz: np.ndarray) -> dict:
    """Place an event on the map with a depth map of the same pixel grid.

    Parameters
    ----------
    xyz : (H, W, 3) or (3, H, W) float
        World coordinates of every pixel (site CRS, m; NaN where no surface).

    Returns
    -------
    dict
        ``centroid_xyz`` (median of the region's points), ``bbox_xy`` (xmin, ymin, xmax,
        ymax), ``area_m2`` (surface area of the region: the sum of the pixel footprints
        ``|∂X/∂col × ∂X/∂row|``), ``pixels_with_depth``; also stored in ``event.world``.
    """
    P = np.asarray(xyz, np.float64)
    if P.ndim == 3 and P.shape[0] == 3 and P.shape[-1] != 3:
        P = np.moveaxis(P, 0, -1)
    if P.shape[:2] != event.mask.shape:
        raise ValueError(f"depth map {P.shape[:2]} and event mask {event.mask.shape} differ")
    m = event.mask & np.isfinite(P).all(axis=-1)
    if not m.any():
        event.world = {"pixels_with_depth": 0}
        return event.world
    pts = P[m]
    dc = np.gradient(P, axis=1)
    dr = np.gradient(P, axis=0)
    foot = np.linalg.norm(np.cross(dc, dr), axis=-1)
    area = float(np.nansum(np.where(m, foot, 0.0)))
    c = np.median(pts, axis=0)
    event.world = {"centroid_xyz": [float(v) for v in c],
                   "bbox_xy": [float(pts[:, 0].min()), float(pts[:, 1].min()),
                               float(pts[:, 0].max()), float(pts[:, 1].max())],
                   "area_m2": round(area, 2) if math.isfinite(area) else None,
                   "pixels_with_depth": int(m.sum())}
    return event.world


def nodes_in_collapse(event: CollapseEvent, nodes) -> np.ndarray:
    """Ids of the nodes whose pixel ``(col, row)`` lies in the event's region: the nodes to
    flag in the series from ``event.time_after_utc`` (their surface epoch must change)."""
    from ._series import as_nodes_frame

    nd = as_nodes_frame(nodes)
    if "col" not in nd.columns or "row" not in nd.columns:
        raise ValueError("nodes need col, row to be matched with an image region")
    c = np.rint(nd["col"].to_numpy()).astype(np.int64)
    r = np.rint(nd["row"].to_numpy()).astype(np.int64)
    h, w = event.mask.shape
    inside = (c >= 0) & (r >= 0) & (c < w) & (r < h)
    hit = np.zeros(len(nd), bool)
    hit[inside] = event.mask[r[inside], c[inside]]
    return nd["node_id"].to_numpy()[hit]
