"""The daily monitoring run: photos in, cumulative 3D series out, incremental and kill-safe."""

from __future__ import annotations

import contextlib
import datetime as dt
import hashlib
import json
import logging
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import CancelledError, ConfigError, DiphormError

__all__ = ["RunOptions", "RunReport", "SelectedPhoto", "process_camera", "run_site",
           "run_settings"]

log = logging.getLogger("diphorm.run")


@dataclass(frozen=True)
class SelectedPhoto:
    """A photo of the daily selection (the quality stage's choice for one camera and day)."""

    camera: str
    day: str                  # local day, YYYY-MM-DD
    image: str                # file name as delivered
    path: Path                # the ingested original
    time_utc: dt.datetime     # aware


@dataclass
class RunOptions:
    """Settings of one ``diphorm run`` (the site's settings come from ``site.toml``).

    ``date_from``/``date_to`` (local days, inclusive) restrict the photos processed and the
    series written; ``pairing`` and ``k`` override the site's ``[run]`` table; ``workers`` is the
    number of worker processes (default: 2, or the cores if fewer); ``executor`` where the
    units run: ``"local"`` (a process pool), ``"dask"`` (the dask scheduler at ``scheduler``,
    or a ``LocalCluster`` of ``workers`` processes started for the run), or a ready
    ``concurrent.futures`` executor; default: the site's ``run.executor``, else local.
    """

    date_from: dt.date | None = None
    date_to: dt.date | None = None
    camera: str | None = None
    dry_run: bool = False
    pairing: str | None = None
    k: int | None = None
    workers: int | None = None
    executor: object = None
    scheduler: str | None = None
    command: str = "diphorm run"
    products: bool = True


@dataclass
class RunReport:
    """What a run did: the summary ``diphorm run --json`` prints."""

    days: int = 0
    pairs: int = 0
    pairs_planned: int = 0
    gaps: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    alerts: list = field(default_factory=list)
    ingest: dict = field(default_factory=dict)
    cameras: dict = field(default_factory=dict)
    seconds: float = 0.0
    dry_run: bool = False
    run_id: int | None = None

    def to_dict(self) -> dict:
        return {"days": self.days, "pairs": self.pairs, "pairs_planned": self.pairs_planned,
                "gaps": self.gaps, "warnings": self.warnings, "failed": self.failed,
                "alerts": self.alerts, "ingest": self.ingest,
                "cameras": self.cameras, "seconds": round(self.seconds, 2),
                "dry_run": self.dry_run, "run_id": self.run_id}


def _hash(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _file_hash(path) -> str | None:
    from ..io.depthmap_io import file_hash

    return file_hash(path) if path is not None and Path(path).is_file() else None


#: Default σ (px) of the vegetation's replacement before correlation (``run.vegetation_sigma_px``).
VEGETATION_SIGMA_PX = 8.0
#: Default way of replacing the vegetation pixels (``run.vegetation``: ``fill`` | ``lowpass``).
VEGETATION = "fill"
#: Default ``run.series_window``: the dates a series solves again each day (0 = all of them;
#: at least k + 1 of a network). 20: the windowed values equal the whole record's solve to
#: 1e-4 mm on a 70-date synthetic record (0.24 mm at 10), and the bundled 18-date site is
#: the whole solve; the day's series step costs the whole solve of about 26 dates, whatever
#: the record (benchmarks/README.md, bench_series_window.py).
SERIES_WINDOW = 20
#: Default σ (px) of the shading removed from each photo before correlation
#: (``run.shading_sigma_px``; 0 = off).
SHADING_SIGMA_PX = 2.0


def run_settings(site) -> dict:
    """The site's run settings, validated: ``pairing``, ``k``, ``restart_m``, ``weighting``,
    ``vegetation_sigma_px``, ``vegetation``, ``shading_sigma_px``, ``transient_ncc_drop`` (the
    series' test of transient changes, 0 = off)."""
    from ..timeseries import TRANSIENT_NCC_DROP

    r = getattr(site, "run", None) or {}
    return {"pairing": r.get("pairing", "network"), "k": int(r.get("k", 3)),
            "restart_m": float(r.get("restart_m", 0.25)), "workers": r.get("workers"),
            "weighting": r.get("weighting", "node"),
            "vegetation_sigma_px": float(r.get("vegetation_sigma_px", VEGETATION_SIGMA_PX)),
            "vegetation": r.get("vegetation", VEGETATION),
            "shading_sigma_px": float(r.get("shading_sigma_px", SHADING_SIGMA_PX)),
            "transient_ncc_drop": float(r.get("transient_ncc_drop", TRANSIENT_NCC_DROP)),
            "photo_cache": bool(r.get("photo_cache", True)),
            "keep_products": r.get("keep_products", "latest"),
            "series_window": r.get("series_window")}


def _dic_params(site, workers_per_unit):
    d = dict(site.dic)
    d.setdefault("patch", 40)
    d.setdefault("spacing", 40)
    d.setdefault("search", 16)
    d["workers"] = workers_per_unit
    return d


def _pair_settings(site, cam, camera, dic: dict, surface) -> str:
    """Hash of what decides a pair's numbers: camera, masks, surface, DIC, stabilisation."""
    dic = {k: v for k, v in dic.items() if k != "workers"}
    extra = {}
    rs = run_settings(site)
    if rs["vegetation_sigma_px"] > 0:
        # only when on (and the way only when not the former low-pass), so that the pairs of a
        # store made before the settings existed stay valid
        extra["vegetation_sigma_px"] = rs["vegetation_sigma_px"]
        if rs["vegetation"] != "lowpass":
            extra["vegetation"] = rs["vegetation"]
    if rs["shading_sigma_px"] > 0:
        extra["shading_sigma_px"] = rs["shading_sigma_px"]
    return _hash({
        "camera": {k: camera.to_dict()[k] for k in ("K", "dist", "R", "t", "width", "height")},
        "masks": {k: _file_hash(p) for k, p in sorted(cam.masks.items())},
        "undistort": "cubic",
        "mask_space": cam.mask_space,
        "surface": _file_hash(surface.file) if surface.file else _file_hash(surface.dem),
        "dic": dic, "projection": site.projection, "stabilise": site.stabilise,
        "control_roi": site.run.get("control_roi"), **extra,
    })


def _n_workers(site, options: RunOptions) -> int:
    import os

    return int(options.workers or run_settings(site)["workers"] or min(2, os.cpu_count() or 1))


def unit_executor(site, options: RunOptions):
    """The executor of the run's units (DESIGN §8), from the options, else ``site.toml``."""
    from ._executor import UnitExecutor, executor_choice

    given = options.executor
    if given is not None and not isinstance(given, str):
        return UnitExecutor("local", _n_workers(site, options), executor=given)
    kind, address = executor_choice(site, given, options.scheduler)
    return UnitExecutor(kind, _n_workers(site, options), scheduler=address,
                        site_root=site.root)


def _threads_per_unit(site, options: RunOptions):
    """Threads of one unit's correlation: one where units run side by side (processes or a
    cluster's workers), else the correlation's own default (every core)."""
    from ._executor import executor_choice

    given = options.executor
    if given is not None and not isinstance(given, str):
        return 1
    kind, _ = executor_choice(site, given, options.scheduler)
    return 1 if kind == "dask" or _n_workers(site, options) > 1 else None


def _depth_maps(site, camera, epochs, cache_dir, report, cam_id, progress_text):
    """``{epoch id: depth-map folder}`` (built once and cached); failures reported."""
    from ..io.depthmap_io import cached_depth_map

    out = {}
    for ep in epochs:
        src = ep.file or ep.dem
        try:
            if src is None or not Path(src).is_file():
                raise ConfigError(f"surface {ep.id}: file not found: {src} (site.toml "
                                  "[[surfaces]]); the photos of this epoch are not processed")
            progress_text(f"{cam_id}: depth map of surface {ep.id}")
            # the workers memory-map it from the cache: read it the same way here (this also
            # writes the arrays once), so that a run resumed after a kill writes the same node
            # rows to the last digit
            dm, folder, hit = cached_depth_map(camera, src, cache_dir, crs=site.crs, mmap=True)
            out[ep.id] = (dm, folder)
            log.info("depth map %s/%s: %s", cam_id, ep.id, "cached" if hit else "built")
        except DiphormError as exc:
            msg = str(exc).splitlines()[0]
            report.failed.append({"camera": cam_id, "epoch": ep.id, "reason": msg})
            log.error("depth map %s/%s failed: %s", cam_id, ep.id, msg)
    return out


def _control_pixels(site, dm, stable: np.ndarray) -> np.ndarray:
    """Stable-mask pixels whose ground (through the depth map) lies in a control ROI."""
    ids = site.run.get("control_roi")
    out = np.zeros(stable.shape, bool)
    if not ids or not site.rois:
        return out
    from matplotlib.path import Path as MplPath

    from ._export import read_rois

    ids = [ids] if isinstance(ids, str) else list(ids)
    rois, idf = read_rois(site)
    chosen = rois[rois[idf].astype(str).isin(ids)]
    if chosen.empty:
        raise ConfigError(f"{site.file}: run.control_roi names {', '.join(ids)}, which "
                          f"{site.rois['file']} does not hold (field {idf})")
    r, c = np.nonzero(stable)
    xy = dm.sample_xyz(c.astype(float), r.astype(float))[:, :2]
    good = np.isfinite(xy).all(axis=1)
    inside = np.zeros(r.size, bool)
    for geom in chosen.geometry:
        polys = getattr(geom, "geoms", [geom])
        for poly in polys:
            path = MplPath(np.asarray(poly.exterior.coords)[:, :2])
            inside[good] |= path.contains_points(xy[good])
    out[r[inside], c[inside]] = True
    return out


def _run_masks(site, cam, camera, depth_maps, cache_dir, need_images=None):
    """The masks a pair uses, per surface epoch, in the undistorted image.

    Without ``run.control_roi`` these are the site's own AOI and stable masks. With it, the
    stable ground inside the control ROI(s) is held out of the camera-motion fit and measured
    as nodes instead (the stable control zone of ``diphorm evaluate``): ``aoi ∪ control`` is
    correlated, ``stable − control`` stabilises. Written once into ``cache/masks/``.

    ``need_images``: the epochs whose mask arrays the caller uses (default: all); for the
    others, when the written files are there, only their paths are returned (the arrays
    ``None``): reading the masks costs ~0.6 s at 18 MP, every run.
    """
    import cv2

    from ._unit import _mask

    folder = Path(cache_dir) / "masks"
    hashes = {k: _file_hash(cam.masks.get(k)) for k in ("aoi", "stable", "vegetation")}

    def key_of(ep_id):
        return _hash({**hashes, "epoch": ep_id, "control": site.run.get("control_roi"),
                      # the folder's name (a hash of what built it), not its path: a site
                      # moved to another folder keeps its masks
                      "depth": Path(depth_maps[ep_id][1]).name})

    names = ["aoi", "stable"] + (["vegetation"] if cam.masks.get("vegetation") else [])
    out = {}
    for ep_id in depth_maps:
        paths = {n: folder / f"{cam.id}_{ep_id}_{n}_{key_of(ep_id)}.png" for n in names}
        if (need_images is not None and ep_id not in need_images and cam.masks.get("stable")
                and all(p.is_file() for p in paths.values())):
            out[ep_id] = {"aoi": paths["aoi"], "stable": paths["stable"],
                          "vegetation": paths.get("vegetation"), "space": "undistorted",
                          "aoi_img": None, "stable_img": None, "control_img": None}
    if len(out) == len(depth_maps):
        return out
    aoi = _mask(cam.masks.get("aoi"), cam.mask_space, camera, cache_dir)
    stable = _mask(cam.masks.get("stable"), cam.mask_space, camera, cache_dir)
    veg = _mask(cam.masks.get("vegetation"), cam.mask_space, camera, cache_dir)
    if aoi is not None and veg is not None:
        # vegetation changes from photo to photo: its patches are the error budget's tail
        # (benchmarks/error_budget.py); the run does not correlate them
        aoi = aoi & ~veg
    for ep_id, (dm, _) in depth_maps.items():
        if ep_id in out:
            continue
        key = key_of(ep_id)
        written = folder / f"{cam.id}_{ep_id}_stable_{key}.png"
        if stable is None:
            control = np.zeros((camera.height, camera.width), bool)
        elif written.is_file():
            # the control pixels are the stable ones this key's stabilising mask left out
            # (finding them through the depth map costs ~10 s at 18 MP, every run)
            control = stable & ~(cv2.imread(str(written), cv2.IMREAD_GRAYSCALE) > 0)
        else:
            control = _control_pixels(site, dm, stable)
        if not control.any() and veg is None:
            out[ep_id] = {"aoi": cam.masks.get("aoi"), "stable": cam.masks.get("stable"),
                          "vegetation": None, "space": cam.mask_space, "aoi_img": aoi,
                          "stable_img": stable, "control_img": control}
            continue
        folder.mkdir(parents=True, exist_ok=True)
        a = aoi | control if aoi is not None else control
        s = stable & ~control
        paths = {"vegetation": None}
        for name, img in (("aoi", a), ("stable", s), ("vegetation", veg)):
            if img is None:
                continue
            p = folder / f"{cam.id}_{ep_id}_{name}_{key}.png"
            if not p.is_file():
                tmp = p.with_name(p.stem + ".tmp.png")
                cv2.imwrite(str(tmp), img.astype(np.uint8) * 255)
                tmp.replace(p)
            paths[name] = p
        out[ep_id] = {"aoi": paths["aoi"], "stable": paths["stable"],
                      "vegetation": paths["vegetation"], "space": "undistorted",
                      "aoi_img": a, "stable_img": s, "control_img": control}
    return out


def _node_grid(cam, camera, dic, depth_maps, masks, store):
    """Node centres (x, y) of the grid, and the node rows of every epoch (written once)."""
    from ..dic import DicParams, grid_layout
    from ..store import _monitoring as ms

    params = DicParams(**dic)
    tops, lefts = grid_layout(camera.height, camera.width, params)
    half = (params.patch - 1) / 2.0
    y = np.repeat(tops, lefts.size) + half
    x = np.tile(lefts, tops.size) + half
    ix, iy = np.floor(x + 0.5).astype(int), np.floor(y + 0.5).astype(int)
    for ep_id, (dm, _) in depth_maps.items():
        if ms.has_nodes(store, cam.id, ep_id):
            continue
        m = masks[ep_id]
        in_aoi = m["aoi_img"][iy, ix] if m["aoi_img"] is not None else np.ones(x.size, bool)
        anchor = m["stable_img"][iy, ix] if m["stable_img"] is not None else \
            np.zeros(x.size, bool)
        control = m["control_img"][iy, ix]
        ms.write_nodes(store, cam.id, ep_id, x, y, dm.sample_xyz(x, y),
                       dm.sample("theta_deg", x, y), dm.sample("gsd_m", x, y), in_aoi, anchor,
                       control)
    return x, y


def process_camera(site, store, cam_id: str, photos: list, options: RunOptions, report: RunReport,
                   progress=None, is_cancelled=None, progress_text=None, units=None) -> None:
    """Pairs, correlation, projection and the time series of one camera's selected photos.

    ``photos``: this camera's :class:`SelectedPhoto` list (any order). Pairs already in the
    store with the same settings are not computed again; the series is rewritten only when
    its pairs changed. ``units``: the run's open :class:`UnitExecutor` (default: one for this
    camera, from ``options``).
    """
    from ..camera import Camera
    from ..store import _monitoring as ms
    from ..timeseries import pairs_for
    from ._unit import PairTask, run_pair

    progress_text = progress_text or (lambda s: None)
    cam = site.camera(cam_id)
    photos = sorted(photos, key=lambda p: p.time_utc)
    if options.date_from is not None:
        photos = [p for p in photos if dt.date.fromisoformat(p.day) >= options.date_from]
    if options.date_to is not None:
        photos = [p for p in photos if dt.date.fromisoformat(p.day) <= options.date_to]
    rs = run_settings(site)
    pairing = options.pairing or rs["pairing"]
    k = options.k or rs["k"]
    _series_window(rs, pairing, k)           # a window the pairing cannot use: before any pair
    creport = {"photos": len(photos), "pairing": pairing, "pairs_computed": 0,
               "pairs_failed": 0, "series_rows": 0}
    report.cameras[cam_id] = creport
    report.days += len({p.day for p in photos})
    if len(photos) < 2:
        report.warnings.append({"camera": cam_id, "warning": f"{len(photos)} selected photo(s): "
                                "a series needs at least two"})
        return
    try:
        epochs = [site.surface_at(p.time_utc) for p in photos]
    except ConfigError as exc:
        report.failed.append({"camera": cam_id, "reason": str(exc)})
        return
    camera = Camera.load(cam.file)
    cache_dir = site.root / "cache"
    dic = _dic_params(site, _threads_per_unit(site, options))
    uniq = {e.id: e for e in epochs}
    settings = {e: _pair_settings(site, cam, camera, dic, s) for e, s in uniq.items()}
    depth = {}
    if not options.dry_run:
        depth = _depth_maps(site, camera, list(uniq.values()), cache_dir, report, cam_id,
                            progress_text)
        # the photos of an epoch without a surface are left out of the record (the failure
        # is reported): no pair can be projected there, and no value is extrapolated into it
        keep = [i for i in range(len(photos)) if epochs[i].id in depth]
        photos = [photos[i] for i in keep]
        epochs = [epochs[i] for i in keep]
        creport["photos"] = len(photos)
        if len(photos) < 2:
            return
    epoch_starts = [i for i in range(1, len(photos)) if epochs[i].id != epochs[i - 1].id]
    pairs = pairs_for(len(photos), pairing, k=k, epoch_starts=epoch_starts)
    done = {e: ms.done_pairs(store, cam_id, s) for e, s in settings.items()} \
        if not options.dry_run else {e: {} for e in settings}
    # a pair in the store is never computed again, failed ones included (their reason is
    # recorded; a new photo or new settings make new pairs)
    todo = [(i, j) for i, j in pairs
            if (photos[i].image, photos[j].image) not in done[epochs[i].id]]
    report.pairs_planned += len(todo)
    creport["pairs_planned"] = len(todo)
    if options.dry_run:
        return

    masks = _run_masks(site, cam, camera, depth, cache_dir,
                       need_images={e for e in depth if not ms.has_nodes(store, cam_id, e)})
    _node_grid(cam, camera, dic, depth, masks, store)
    kept = cache_dir / "photos" / cam_id if rs["photo_cache"] else None
    # at most the photos the pairs in flight and the next ones use (a reprocessing of months
    # keeps a few, not all; 72 MB each at 18 MP)
    keep_n = (k if pairing == "network" else 1) + 1 + _n_workers(site, options)
    tasks = []
    for i, j in todo:
        ep = epochs[i].id
        if ep not in depth:
            continue
        tasks.append(PairTask(
            camera_id=cam_id, ref_image=photos[i].image, later_image=photos[j].image,
            ref_path=str(photos[i].path), later_path=str(photos[j].path),
            camera_file=str(cam.file), depth_dir=str(depth[ep][1]), epoch=ep,
            aoi_mask=None if masks[ep]["aoi"] is None else str(masks[ep]["aoi"]),
            stable_mask=None if masks[ep]["stable"] is None else str(masks[ep]["stable"]),
            vegetation_mask=None if masks[ep]["vegetation"] is None
            else str(masks[ep]["vegetation"]),
            mask_space=masks[ep]["space"], dic=dic,
            theta_max_deg=float(site.projection.get("theta_max_deg", 70.0)),
            vegetation_sigma_px=rs["vegetation_sigma_px"], vegetation=rs["vegetation"],
            shading_sigma_px=rs["shading_sigma_px"],
            stabilise=dict(site.stabilise), cache_dir=str(cache_dir),
            photo_cache=None if kept is None else str(kept), photo_cache_keep=keep_n))
    by_name = {p.image: p for p in photos}
    # the node arrays of the pairs written here, for the series (not read back from the store)
    known: dict = {}
    if tasks:
        from ._unit import clear_caches

        with contextlib.ExitStack() as stack:
            stack.callback(clear_caches)        # in-process executors kept them in this process
            if units is None:
                units = stack.enter_context(unit_executor(site, options))
            for n_done, res in enumerate(units.run(run_pair, tasks, is_cancelled), 1):
                pid = _record_pair(store, res, by_name, settings, cam_id, creport, report)
                arrays = None if pid is None else ms.pair_node_arrays(res.outcome)
                if arrays is not None:
                    known[pid] = arrays
                if progress is not None:
                    progress(100.0 * n_done / len(tasks))
        if kept is not None:
            _keep_next_photos(kept, tasks, photos, pairing, k, epoch_starts)
    progress_text(f"{cam_id}: time series")
    _write_series(site, store, cam_id, photos, epochs, pairs, settings, pairing, rs, creport,
                  report, known, k=k)
    _drift(site, store, cam_id, photos, report)
    # collapse detection and the ROI levels follow each new series; done once per series (a
    # run killed before them does them next time)
    series_key = store.meta(f"series:{cam_id}")
    if series_key and store.meta(f"warned:{cam_id}") != series_key:
        from ._warning import detect_camera_collapses, update_warnings

        say = progress_text or (lambda s: None)
        say(f"{cam_id}: collapse detection")
        detect_camera_collapses(site, store, cam_id, photos, report)
        say(f"{cam_id}: early warning")
        update_warnings(site, store, cam_id, report)
        store.set_meta(f"warned:{cam_id}", series_key)


def _keep_next_photos(folder, tasks, photos, pairing, k, epoch_starts) -> None:
    """Leave in the prepared-photo folder only the photos the next photo's pairs use: the
    last ``k`` (network), the last one (consecutive), the epoch's reference photo."""
    from ._unit import _file_key, kept_photo_files, prepared_photo_name

    if not Path(folder).is_dir() or not tasks:
        return
    if pairing == "network":
        nxt = photos[-k:]
    elif pairing == "reference":
        nxt = [photos[max([0, *epoch_starts])]]
    else:
        nxt = photos[-1:]
    t = tasks[-1]                # camera and vegetation settings are those of every task
    cam_key = _file_key(t.camera_file)
    veg = None
    if t.vegetation_mask is not None and t.vegetation_sigma_px > 0:
        veg = (_file_key(t.vegetation_mask), t.mask_space, t.vegetation_sigma_px, t.vegetation)
    wanted = set()
    for p in nxt:
        if Path(p.path).is_file():
            wanted.add(prepared_photo_name(_file_key(str(p.path)), cam_key, veg,
                                           t.shading_sigma_px))
    for f in kept_photo_files(folder):
        if f.name not in wanted:
            with contextlib.suppress(OSError):
                f.unlink()


def _record_pair(store, res, by_name, settings, cam_id, creport, report) -> int | None:
    """One unit's end in the store (its outcome, failed ones included) and in the summary;
    returns the pair's row id (None when nothing was written).

    A unit that failed twice (its worker died, or a bug) is not written: it is a failure of
    the run (``report.failed``, the store's ``run_events``), and the next run tries it again.
    """
    from ..store import _monitoring as ms
    from ..store import utc_text

    t = res.task
    if res.outcome is None:
        creport["pairs_failed"] += 1
        report.failed.append({"camera": cam_id, "pair": f"{t.ref_image} → {t.later_image}",
                              "reason": f"pair {t.ref_image} → {t.later_image} failed "
                                        f"{res.attempts} times: {res.reason} (tried again at "
                                        "the next run)"})
        return None
    out = res.outcome
    pid = ms.write_pair(store, out, utc_text(by_name[t.ref_image].time_utc),
                  utc_text(by_name[t.later_image].time_utc), settings[t.epoch], utc_text())
    report.pairs += 1
    creport["pairs_computed"] += 1
    if res.attempts > 1:
        report.warnings.append({"camera": cam_id, "warning": (
            f"{t.ref_image} → {t.later_image}: computed at attempt {res.attempts} (the first "
            "failed; see the log)")})
    if out.status != "done":
        creport["pairs_failed"] += 1
        report.gaps.append({"camera": cam_id, "day": by_name[t.later_image].day,
                            "reason": out.reason})
        log.warning("pair %s → %s %s: %s", t.ref_image, t.later_image, out.status, out.reason)
    else:
        if out.reason:
            report.warnings.append({"camera": cam_id, "warning": (
                f"{t.ref_image} → {t.later_image}: {out.reason}")})
        log.info("pair %s → %s: %d ok of %d nodes in %.1f s (CPU s: %s)", t.ref_image,
                 t.later_image, out.summary()["ok"], out.summary()["nodes"], out.seconds,
                 ", ".join(f"{k} {v:.2f}" for k, v in out.cpu.items()))
    return pid


def _drift(site, store, cam_id, photos, report) -> None:
    """The view direction's drift over the record (issue 9's warning), from the pairs' camera
    motion chained photo to photo (small rotations add)."""
    from ..stabilise import DriftLimits, drift_warnings
    from ..store import _monitoring as ms

    step = {(m["ref_image"], m["later_image"]): m for m in ms.pair_motions(store, cam_id)}
    keys = ("rx_deg", "ry_deg", "rz_deg")
    total = dict.fromkeys(keys, 0.0)
    series = []
    for a, b in zip(photos[:-1], photos[1:]):
        m = step.get((a.image, b.image))
        if m is None or m["model"] != "rotation":
            total = None
            break
        for k in keys:
            total[k] += float(m["params"].get(k) or 0.0)
        series.append((b.time_utc, {"model": "rotation", "params": dict(total)}))
    if not total or len(series) < 4:
        return
    try:
        limits = DriftLimits.from_site(site.stabilise)
    except DiphormError as exc:
        report.warnings.append({"camera": cam_id, "warning": str(exc)})
        return
    for w in drift_warnings(series, limits):
        report.warnings.append({"camera": cam_id, "warning": w})
        log.warning("%s: %s", cam_id, w)


def _series_window(rs, pairing: str, k: int) -> int:
    """The dates a windowed series solves again each day (``run.series_window``; 0 = the whole
    record; unset: :data:`SERIES_WINDOW`, or k + 1 for a larger network). The ``reference``
    pairing solves the whole record: a photo's value is its own pair, and a pair may reach
    back to the epoch's first photo."""
    if rs["series_window"] is None:
        return 0 if pairing == "reference" else max(SERIES_WINDOW, k + 1)
    window = int(rs["series_window"])
    if window == 0 or pairing == "reference":
        return 0
    if pairing == "network" and window <= k:
        raise ConfigError(f"run.series_window = {window} must be 0 (the whole record) or more "
                          f"than k = {k}: a photo is judged (transient test) and frozen once "
                          "its next k photos are paired with it")
    return window


def _restarts(store, cam_id, photos, epochs, restart_m: float, n_nodes: int) -> np.ndarray:
    """(N,) the date index where each node restarts (its ground moved with a new surface
    epoch by more than ``restart_m``; NaN on one side counts as moved), 0 = none."""
    from ..store import _monitoring as ms

    restart = np.zeros(n_nodes, dtype=np.int64)
    prev = ms.node_positions(store, cam_id, epochs[0].id)
    for i in range(1, len(photos)):
        if epochs[i].id != epochs[i - 1].id:
            cur = ms.node_positions(store, cam_id, epochs[i].id)
            if len(cur) == n_nodes:
                with np.errstate(invalid="ignore"):
                    moved = np.linalg.norm(cur - prev, axis=1)
                changed = ~(moved <= restart_m)   # NaN (no depth on one side) too
                restart[changed & (restart == 0)] = i
                prev = cur
    return restart


@dataclass
class _SeriesRecord:
    """What every date of a camera's series shares: its dates, epochs, restarts, vocabularies."""

    cam_id: str
    photos: list
    epochs: list
    pairing: str
    restart: np.ndarray          # (N,)
    t_days: np.ndarray           # (T,)
    times: list                  # UTC text of each date
    epoch_ids: list
    vocab: list                  # status names, sorted; flags[..., 1] are codes into it

    def rows(self, sol, vel, transient, never, dates, lo: int = 0):
        """``(vals (n, N, 6), flags (n, N, 4))`` of the record's dates ``dates`` from a
        solution over the dates ``lo…``: east, north, up, magnitude, σ, velocity; epoch code,
        status code, interpolated, restart (a record's start after the first date)."""
        code = {v: i for i, v in enumerate(self.vocab)}
        never_code = np.array([code[v] for v in never.tolist()], np.int8)
        restart = self.restart
        vals = np.empty((len(dates), restart.size, 6))
        flags = np.empty((len(dates), restart.size, 4), np.int8)
        for r, ti in enumerate(dates):
            li = ti - lo
            disp = sol.disp_mm[li]
            vals[r, :, :3] = disp
            vals[r, :, 3] = np.linalg.norm(disp, axis=1)
            vals[r, :, 4] = sol.sigma_mm[li]
            vals[r, :, 5] = vel[li]
            # a node restarted at q is on its new epoch from q on, on the first before
            on_new = (restart == 0) | (ti >= restart)
            flags[r, :, 0] = np.where(on_new, self.epoch_ids.index(self.epochs[ti].id),
                                      self.epoch_ids.index(self.epochs[0].id))
            flags[r, :, 1] = np.where(~sol.measured, never_code,
                                      np.where(transient[li], code["transient"],
                                               np.where(sol.interpolated[li],
                                                        code["interpolated"], code["ok"])))
            flags[r, :, 2] = sol.interpolated[li]
            flags[r, :, 3] = sol.start[li] & (ti > 0)
        return vals, flags

    def store_rows(self, dates, vals, flags) -> list:
        """The ``series`` rows (tuples in its column order) of the dates ``dates`` (record
        indices) and the nodes whose row is chosen in ``flags`` (−1 in the status: skipped)."""
        from ..store import _monitoring as ms

        out = []
        for r, ti in enumerate(dates):
            idx = np.flatnonzero(flags[r, :, 1] >= 0)
            if idx.size == 0:
                continue
            n = idx.size
            cols = [ms.floats_or_none(vals[r, idx, c]) for c in range(6)]
            f = flags[r, idx]
            out.extend(zip([self.cam_id] * n, idx.tolist(),
                           [self.epoch_ids[e] for e in f[:, 0].tolist()],
                           [self.times[ti]] * n, [self.photos[ti].day] * n, *cols,
                           f[:, 2].astype(int).tolist(), f[:, 3].astype(int).tolist(),
                           [self.vocab[c] for c in f[:, 1].tolist()], [self.pairing] * n))
        return out


def _changed_rows(before, times, dates, vals, flags, vocab, epoch_ids) -> np.ndarray:
    """``flags`` with the status of the rows equal to the cached ones (``before``) set to −1
    (not written); the dates the cache lacks are kept whole."""
    flags = flags.copy()
    old_t = {t: i for i, t in enumerate(before["times"].tolist())}
    for r, ti in enumerate(dates):
        oi = old_t.get(times[ti])
        if oi is None:
            continue
        v0, f0 = before["vals"][oi], before["flags"][oi].copy()
        # the codes of the cached status and epoch names in this solve's vocabularies
        f0[:, 1] = _recode(f0[:, 1], before["status_vocab"], vocab)
        f0[:, 0] = _recode(f0[:, 0], before["epoch_vocab"], epoch_ids)
        same = ((vals[r] == v0) | (np.isnan(vals[r]) & np.isnan(v0))).all(axis=1)
        same &= (flags[r] == f0).all(axis=1)
        flags[r, same, 1] = -1
    return flags


def _write_series(site, store, cam_id, photos, epochs, pairs, settings, pairing, rs, creport,
                  report, known=None, k: int | None = None):
    """Solve the camera's network and write its series when its pairs changed.

    The rows written are those of new dates and those the solve changed (a network's new day
    moves its last dates, not the masked nodes nor the record's start), against the series
    kept in ``cache/series/CAMERA.npz`` when that file is of the store's series; otherwise
    the whole series. ``known``: ``{pair id: node arrays}`` of the pairs this run wrote (not
    read back). With ``run.series_window`` = W and more than W dates, only the last W dates
    are solved again (:func:`_write_windowed`)."""
    from ..store import _monitoring as ms
    from ..timeseries import TRANSIENT_LONGEST

    k = rs["k"] if k is None else k
    done = {}
    for s in set(settings.values()):
        done.update(ms.done_pairs(store, cam_id, s))
    used = [(i, j) for i, j in pairs if done.get((photos[i].image, photos[j].image),
                                                 (None, ""))[1] == "done"]
    ids = [done[(photos[i].image, photos[j].image)][0] for i, j in used]
    window = _series_window(rs, pairing, k)
    T = len(photos)
    windowed = 0 < window < T
    # the pairs by what they are, not by row id: the ids follow the order in which the units
    # completed, which differs from one run (or executor) to the next
    what = {"photos": [p.image for p in photos], "pairing": pairing,
            "restart_m": rs["restart_m"], "weighting": rs["weighting"],
            **({"transient_ncc_drop": rs["transient_ncc_drop"],
                "transient_longest": TRANSIENT_LONGEST}
               if rs["transient_ncc_drop"] > 0 else {})}
    # a record no longer than the window is the whole record's solve, whatever the window
    key = _hash({"pairs": [(photos[i].image, photos[j].image, settings[epochs[i].id])
                           for i, j in used], **what,
                 **({"series_window": window} if windowed else {})})
    meta_key = f"series:{cam_id}"
    if store.meta(meta_key) == key:
        return
    n_nodes = len(ms.node_positions(store, cam_id, epochs[0].id))
    if n_nodes == 0:
        return
    restart = _restarts(store, cam_id, photos, epochs, rs["restart_m"], n_nodes)
    t0 = photos[0].time_utc
    rec = _SeriesRecord(
        cam_id=cam_id, photos=photos, epochs=epochs, pairing=pairing, restart=restart,
        t_days=np.array([(p.time_utc - t0).total_seconds() / 86400.0 for p in photos]),
        times=[p.time_utc.astimezone(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
               for p in photos],
        epoch_ids=list(dict.fromkeys(e.id for e in epochs)), vocab=[])
    cache = Path(site.root) / "cache" / "series" / f"{cam_id}.npz"
    pair_cache = Path(site.root) / "cache" / "pairs" / cam_id
    if windowed:
        # each date's fingerprint: what its value is made of up to it (a windowed series
        # resumes after the dates whose fingerprints the store kept)
        chain = _date_chain(rec, used, settings,
                            _hash({k: v for k, v in what.items() if k != "photos"}))
        _write_windowed(store, rec, used, ids, known, pair_cache, cache, rs, window, k,
                        (meta_key, key), chain, creport)
        return
    _write_whole(store, rec, used, ids, known, pair_cache, cache, rs, (meta_key, key), creport)


def _series_solve(rec, pairs, arrays, rows, rs, lo: int, hi: int, frozen=None):
    """One solve of the dates ``lo…hi−1`` of the record over ``pairs`` (record indices; the
    rows ``rows`` of ``arrays``, None = all): the transient test, the network solve (windowed
    when ``frozen`` = (F, N, 3) values and (F, N) σ of the dates ``lo…lo+F−1``), widened to
    all nodes. Returns ``(sol, vel, transient, never)`` over the dates ``lo…hi−1``."""
    from ..timeseries import solve_network, solve_window, transient_changes

    n_nodes = rec.restart.size
    cols = arrays.nodes
    local = [(i - lo, j - lo) for i, j in pairs]
    pick = (lambda a: a) if rows is None else (lambda a: a[rows])
    codes = pick(arrays.codes)
    valid = codes[:, cols] == arrays.code("ok")
    d, sig, ncc = pick(arrays.d_mm), pick(arrays.sigma_mm), pick(arrays.ncc)
    # a patch under snow (a fog patch…) on one photo alone: its pairs of that photo are left out
    transient = np.zeros((hi - lo, n_nodes), bool)
    transient[:, cols] = transient_changes(local, ncc, valid, hi - lo,
                                           drop=rs["transient_ncc_drop"])
    # a node whose ground moved with a new surface epoch restarts there (re-referenced)
    # (before the dates solved it cuts no pair; after them it is not there yet)
    r = rec.restart[cols]
    restart = np.where((r > lo) & (r < hi), r - lo, 0)
    t = rec.t_days[lo:hi]
    if frozen is None:
        sol = solve_network(t, local, d, sig, valid, restart=restart,
                            weighting=rs["weighting"], transient=transient[:, cols])
    else:
        sol = solve_window(t, local, d, sig, valid, frozen[0][:, cols], frozen[1][:, cols],
                           restart=restart, weighting=rs["weighting"],
                           transient=transient[:, cols])
    sol = _widen(sol, cols, n_nodes)
    return sol, sol.velocity_mm_d(t), transient, _never_status(arrays.vocab, codes)


def _write_whole(store, rec, used, ids, known, pair_cache, cache, rs, meta, creport):
    """The whole record's solve, and the rows that changed against the cached series."""
    from ..store import _monitoring as ms

    n_nodes = rec.restart.size
    # the statuses of every node as codes, the values of the nodes some pair measured only
    # (the others have no series value: a third of an 18 MP grid is measured)
    arrays = ms.coded_pair_arrays(store, ids, n_nodes, known=known, cache_dir=pair_cache,
                                  values_of=_any_ok)
    T = len(rec.photos)
    sol, vel, transient, never = _series_solve(rec, used, arrays, None, rs, 0, T)
    rec.vocab = sorted(set(never.tolist()) | {"ok", "interpolated", "transient"})
    vals, flags = rec.rows(sol, vel, transient, never, range(T))
    before = _cached_series(cache, store.meta(meta[0]), n_nodes, rec.pairing)
    drop = None
    is_new = np.ones(T, bool)
    if before is not None:
        # what the store holds is the series cached here (same key): only the dates that are
        # new and the rows the solve changed are written (a new day of the network changes
        # its last dates; masked nodes and the record's start never change)
        old_t = set(before["times"].tolist())
        drop = [t for t in before["times"].tolist() if t not in set(rec.times)]
        is_new = np.array([t not in old_t for t in rec.times])
        write = _changed_rows(before, rec.times, range(T), vals, flags, rec.vocab,
                              rec.epoch_ids)
    else:
        write = flags
    new = np.flatnonzero(is_new)
    old = np.flatnonzero(~is_new)
    inserts = rec.store_rows(new, vals[new], write[new])
    updates = rec.store_rows(old, vals[old], write[old])
    ms.write_series(store, rec.cam_id, rec.pairing, inserts, meta=meta, updates=updates,
                    drop_times=drop)
    _cache_series(cache, meta[1], rec.pairing, rec.times, vals, flags, rec.vocab, rec.epoch_ids)
    creport["series_rows"] = T * n_nodes
    creport["series_rows_written"] = len(inserts) + len(updates)
    creport["nodes_measured"] = int(sol.measured.sum())
    creport["nodes_restarted"] = int(((rec.restart > 0) & sol.measured).sum())
    creport["transient_cells"] = int((transient & sol.measured[None, :]).sum())


def _date_chain(rec, used, settings, seed: str) -> list:
    """Each date's fingerprint: the previous one's, the photo (name, time, epoch) and the pairs
    that end on it (what a windowed value of that date and the later ones is made of)."""
    ending: dict = {}
    for i, j in used:
        ending.setdefault(j, []).append((rec.photos[i].image, settings[rec.epochs[i].id]))
    out, h = [], seed
    for j, p in enumerate(rec.photos):
        h = _hash([h, p.image, rec.times[j], rec.epochs[j].id, sorted(ending.get(j, []))])
        out.append(h)
    return out


def _chain_entry(cam_id: str, window: int, chain: list) -> tuple:
    return f"series_dates:{cam_id}", json.dumps({"window": window, "dates": chain})


def _stored_chain(store, cam_id: str, window: int) -> list:
    """The date fingerprints of the store's series when it was made with this window."""
    raw = store.meta(_chain_entry(cam_id, window, [])[0])
    try:
        c = json.loads(raw) if raw else {}
    except ValueError:
        return []
    return list(c.get("dates", [])) if c.get("window") == window else []


def _window_reach(pairing: str, k: int) -> int:
    """Dates before a window that its solve reads: the pairs into the window reach back k
    (at least the two dates a gap's last velocity uses), and each of those dates' transient
    test needs its own k before."""
    kk = k if pairing == "network" else 1
    return max(kk, 2) + kk


def _write_windowed(store, rec, used, ids, known, pair_cache, cache, rs, window: int, k: int,
                    meta, chain, creport):
    """A windowed series (``run.series_window`` = W, more than W dates): each date's value is
    the one of the solve made when it was the first of the last W dates (the solve of the
    dates ``j…j+W−1`` over their pairs and those into them from the frozen dates before j);
    the last W dates are those of the last solve.

    The solves are those of the record itself, whatever the history of runs: the store's
    date fingerprints (``series_dates:CAMERA``) say up to which date the stored values are
    of this record; the solves after it are made one by one (a day's run makes one, a
    reprocessing all, each over the W dates), and only their dates' rows are written."""
    from ..store import _monitoring as ms

    T = len(rec.photos)
    n_nodes = rec.restart.size
    old = _stored_chain(store, rec.cam_id, window)
    same = 0
    while same < min(len(old), T) and old[same] == chain[same]:
        same += 1
    # the first solve to make: that of the first W dates, or the one that first sees a date
    # whose fingerprint changed; it rewrites the dates from its window's first on
    reach = _window_reach(rec.pairing, k)
    before = _cached_series(cache, store.meta(meta[0]), n_nodes, rec.pairing)
    while True:
        first_solve = min(T, max(window, same + 1))
        c0 = first_solve - window
        lo0 = max(0, c0 - reach)
        tail = _frozen_rows(store, rec, before, range(lo0, c0))
        if tail is not None:
            break
        same = 0                                  # the whole series again
    sel = [q for q, (i, j) in enumerate(used) if i >= lo0]
    frozen_vals, frozen_flags = tail
    has_tail = np.zeros(n_nodes, bool)
    if c0 > lo0:
        has_tail = np.isfinite(frozen_vals[:, :, 0]).any(axis=0)
    arrays = ms.coded_pair_arrays(store, [ids[q] for q in sel], n_nodes, known=known,
                                  cache_dir=pair_cache,
                                  values_of=lambda v, c: _any_ok(v, c) | has_tail)
    rec.vocab = sorted({*frozen_flags["vocab"], *arrays.vocab.tolist(), "ok", "interpolated",
                        "transient"})
    frozen_flags = _recode_flags(frozen_flags, rec.vocab, rec.epoch_ids)
    # the values (6) and flags (4) of every date made so far, by record index
    vals = {ti: frozen_vals[r] for r, ti in enumerate(range(lo0, c0))}
    flags = {ti: frozen_flags["flags"][r] for r, ti in enumerate(range(lo0, c0))}
    ij = np.array([used[q] for q in sel], np.int64).reshape(-1, 2)
    cells = transient_cells = restarted = 0
    for n_dates in range(first_solve, T + 1):
        s = n_dates - window            # the window's first date (0: the first W dates)
        lo = max(0, s - reach)
        rows = np.flatnonzero((ij[:, 0] >= lo) & (ij[:, 1] < n_dates))
        frozen = None
        if s > 0:
            fv = np.stack([vals[ti] for ti in range(lo, s)])
            frozen = (fv[:, :, :3], fv[:, :, 4])
        sol, vel, transient, never = _series_solve(
            rec, [tuple(p) for p in ij[rows].tolist()], arrays, rows, rs, lo, n_dates, frozen)
        out = [s] if n_dates < T else list(range(s, T))
        v, f = rec.rows(sol, vel, transient, never, out, lo)
        for r, ti in enumerate(out):
            vals[ti], flags[ti] = v[r], f[r]
        for ti in [ti for ti in vals if ti < min(c0, s + 1 - reach)]:
            del vals[ti], flags[ti]      # a frozen date no later solve reads
        cells = int(sol.measured.sum())
        restarted = int(((rec.restart > 0) & sol.measured).sum())
        transient_cells = int((transient[s - lo:] & sol.measured[None, :]).sum())
    dates = list(range(c0, T))
    v_out = np.stack([vals[ti] for ti in dates])
    f_out = np.stack([flags[ti] for ti in dates])
    # the cache holds the store's rows from the first date rewritten on (it holds the
    # record's last dates from its "first"): the rows that changed are written, the dates
    # that left the record dropped; otherwise every row from that date on is written again
    drop_times, drop_from, stored = None, None, set()
    if before is not None and int(before["first"]) <= c0:
        cached = before["times"].tolist()[c0 - int(before["first"]):]
        stored = set(cached)
        drop_times = [t for t in cached if t not in set(rec.times)]
        write = _changed_rows(before, rec.times, dates, v_out, f_out, rec.vocab, rec.epoch_ids)
    else:
        write = f_out
        if c0 > 0:
            drop_times, drop_from = [], rec.times[c0]
    is_new = np.array([rec.times[ti] not in stored for ti in dates])
    new, upd = np.flatnonzero(is_new), np.flatnonzero(~is_new)
    inserts = rec.store_rows([dates[r] for r in new], v_out[new], write[new])
    updates = rec.store_rows([dates[r] for r in upd], v_out[upd], write[upd])
    ms.write_series(store, rec.cam_id, rec.pairing, inserts,
                    meta=[meta, _chain_entry(rec.cam_id, window, chain)], updates=updates,
                    drop_times=drop_times, drop_from=drop_from)
    # the next day's solve reads the frozen dates before its window and compares its window
    keep = [ti for ti in sorted(vals) if ti >= T + 1 - window - reach]
    _cache_series(cache, meta[1], rec.pairing, [rec.times[ti] for ti in keep],
                  np.stack([vals[ti] for ti in keep]), np.stack([flags[ti] for ti in keep]),
                  rec.vocab, rec.epoch_ids, first=keep[0])
    creport["series_rows"] = T * n_nodes
    creport["series_rows_written"] = len(inserts) + len(updates)
    creport["series_solves"] = T + 1 - first_solve
    creport["series_window"] = window
    creport["nodes_measured"] = cells
    creport["nodes_restarted"] = restarted
    creport["transient_cells"] = transient_cells


def _frozen_rows(store, rec, before, dates):
    """``(vals (n, N, 6), {"flags": (n, N, 4), "vocab", "epoch_vocab"})`` of the stored
    (frozen) dates ``dates``: from the series cache when it holds them, else from the store.
    None when the store lacks one of them (the series is then solved from its start)."""
    from ..store import _monitoring as ms

    dates = list(dates)
    N = rec.restart.size
    if before is not None:
        at = {t: i for i, t in enumerate(before["times"].tolist())}
        if all(rec.times[ti] in at for ti in dates):
            idx = [at[rec.times[ti]] for ti in dates]
            return (before["vals"][idx].reshape(len(dates), N, 6),
                    {"flags": before["flags"][idx].reshape(len(dates), N, 4),
                     "vocab": [str(v) for v in before["status_vocab"].tolist()] or ["ok"],
                     "epoch_vocab": [str(v) for v in before["epoch_vocab"].tolist()]})
    vals = np.full((len(dates), N, 6), np.nan)
    flags = np.zeros((len(dates), N, 4), np.int8)
    vocab = {"ok", "interpolated", "transient"}
    rows = ms.series_rows_at(store, rec.cam_id, [rec.times[ti] for ti in dates])
    vocab |= {r[9] for r in rows}
    vocab = sorted(vocab)
    code = {v: i for i, v in enumerate(vocab)}
    at = {rec.times[ti]: r for r, ti in enumerate(dates)}
    seen = np.zeros(len(dates), bool)
    for r in rows:
        i, n = at[r[0]], int(r[1])
        seen[i] = True
        vals[i, n] = [np.nan if x is None else x for x in r[2:8]]
        e = r[8]
        flags[i, n] = (rec.epoch_ids.index(e) if e in rec.epoch_ids else -1, code[r[9]],
                       int(r[10]), int(r[11]))
    if not seen.all():
        log.warning("%s: the series rows of %d frozen dates are missing; the series is "
                    "solved again from its start", rec.cam_id, int((~seen).sum()))
        return None
    return vals, {"flags": flags, "vocab": vocab, "epoch_vocab": rec.epoch_ids}


def _recode_flags(frozen, vocab, epoch_ids) -> dict:
    """The frozen rows' flags with their status and epoch codes in ``vocab``/``epoch_ids``."""
    f = frozen["flags"].copy()
    if f.size:
        f[..., 1] = _recode(f[..., 1], frozen["vocab"], vocab)
        f[..., 0] = _recode(f[..., 0], frozen["epoch_vocab"], epoch_ids)
    return {**frozen, "flags": f}


def _recode(codes: np.ndarray, old_vocab, new_vocab) -> np.ndarray:
    """Codes into ``old_vocab`` as codes into ``new_vocab`` (−1 for a name it lacks)."""
    where = {v: i for i, v in enumerate(new_vocab)}
    table = np.array([where.get(str(v), -1) for v in old_vocab] or [-1], np.int8)
    return table[codes.astype(np.int64)]


def _cached_series(path: Path, stored_key, n_nodes: int | None = None,
                   pairing: str | None = None):
    """The series the store holds, as :func:`_cache_series` kept it, or None when the file
    is not of the store's series (another key: a run killed between the two writes, a store
    copied in, another pairing) or cannot be read. ``n_nodes`` / ``pairing`` None: those of
    the file (a reader that only needs it to be the store's series)."""
    if stored_key is None or not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            c = {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError):
        return None
    if str(c.get("key")) != stored_key or (pairing is not None
                                           and str(c.get("pairing")) != pairing):
        return None
    if n_nodes is None:
        flags = c.get("flags")
        if flags is None or flags.ndim != 3:
            return None
        n_nodes = flags.shape[1]
    if "cols" in c:
        # the values of the nodes that have one (NaN elsewhere), as _cache_series keeps them
        cols, kept = c["cols"], c["vals"]
        if (cols.ndim != 1 or kept.ndim != 3 or kept.shape[1:] != (cols.size, 6)
                or (cols.size and (cols.min() < 0 or cols.max() >= n_nodes))):
            return None
        c["vals"] = np.full((kept.shape[0], n_nodes, 6), np.nan)
        c["vals"][:, cols] = kept
    if c["vals"].shape[1:] != (n_nodes, 6) or c["flags"].shape != (*c["vals"].shape[:2], 4):
        return None
    c["first"] = int(c.get("first", 0))      # the record index of its first date
    return c


def _cache_series(path: Path, key, pairing, times, vals, flags, vocab, epoch_ids,
                  first: int = 0) -> None:
    """Keep the series just written (after the store's commit: a kill before this leaves the
    older file, whose key no longer matches, and the next run writes the whole series).
    ``first``: the record index of the first date kept (a windowed series keeps its last
    dates only)."""
    import os

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.npz")
    try:
        # the values of the nodes that have one only (two thirds of an 18 MP grid have none)
        cols = np.flatnonzero(~np.isnan(vals).all(axis=(0, 2)))
        np.savez(tmp, key=np.array(key), pairing=np.array(pairing), times=np.array(times),
                 cols=cols, vals=vals[:, cols], flags=flags, status_vocab=np.array(vocab),
                 epoch_vocab=np.array(epoch_ids), first=np.array(int(first)))
        tmp.replace(path)
    except OSError as exc:        # the store is right; the next run rewrites it all
        log.warning("series cache %s not written: %s", path, exc)
        with contextlib.suppress(OSError):
            path.unlink()
        with contextlib.suppress(OSError):
            tmp.unlink()


def _any_ok(vocab, codes) -> np.ndarray:
    """(N,) the nodes that some pair measured (status ``ok``)."""
    ok = np.flatnonzero(vocab == "ok")
    return (codes == ok[0]).any(axis=0) if ok.size else np.zeros(codes.shape[1], bool)


def _widen(sol, cols, n_nodes: int):
    """A :class:`NetworkSolution` of the nodes ``cols`` as one of all ``n_nodes``: the others
    without record (NaN, not measured) — what the solve gives a node no pair measured."""
    from ..timeseries import NetworkSolution

    T = sol.sigma_mm.shape[0]
    disp = np.full((T, n_nodes, 3), np.nan)
    sigma = np.full((T, n_nodes), np.nan)
    interp = np.zeros((T, n_nodes), bool)
    start = np.zeros((T, n_nodes), bool)
    measured = np.zeros(n_nodes, bool)
    disp[:, cols], sigma[:, cols], interp[:, cols] = sol.disp_mm, sol.sigma_mm, sol.interpolated
    start[:, cols], measured[cols] = sol.start, sol.measured
    return NetworkSolution(disp_mm=disp, sigma_mm=sigma, interpolated=interp, start=start,
                           measured=measured, n_patterns=sol.n_patterns)


def _never_status(vocab, codes) -> np.ndarray:
    """For nodes never valid: their most frequent status over the pairs (masked, theta…);
    a tie goes to the status first in alphabetical order. ``vocab`` (sorted) and ``codes``
    (P, N) as :func:`~diphorm.core.store._monitoring.coded_pair_arrays` gives them."""
    P, N = codes.shape
    out = np.full(N, "missing", dtype="U16")
    if P == 0:
        return out
    counts = np.zeros((len(vocab), N), np.int32)
    for v in range(len(vocab)):
        counts[v] = (codes == v).sum(axis=0)
    out[:] = np.asarray(vocab, dtype="U16")[np.argmax(counts, axis=0)]
    return out


def _selected_photos(site, selected) -> dict:
    """``{camera: [SelectedPhoto]}`` from the quality stage's daily selection: the first-ranked
    photo of each camera and day (``quality.per_day`` > 1 keeps others for the user)."""
    out: dict = {}
    rows = [s if isinstance(s, dict) else s.__dict__ for s in selected]
    first = {}
    for s in rows:
        key = (s["camera"], str(s["day"]))
        if key not in first or (s.get("rank") or 0) < (first[key].get("rank") or 0):
            first[key] = s
    for s in first.values():
        g = s.get
        t = g("time_utc")
        if isinstance(t, str):
            t = dt.datetime.fromisoformat(t.replace("Z", "+00:00"))
        path = Path(g("path"))
        path = path if path.is_absolute() else site.root / path
        out.setdefault(g("camera"), []).append(SelectedPhoto(
            camera=g("camera"), day=str(g("day")), image=g("image"), path=path, time_utc=t))
    return out


class _SiteLock:
    """One run of a site at a time: an exclusive lock on ``SITE/.diphorm-run.lock``.

    Held for the whole run (released by the system if the process is killed). Where the
    platform has no ``fcntl`` (Windows) the run goes on unlocked.
    """

    def __init__(self, site):
        self.path = Path(site.root) / ".diphorm-run.lock"
        self.fh = None

    def __enter__(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows
            return self
        self.fh = open(self.path, "a+")
        try:
            fcntl.flock(self.fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.fh.seek(0)
            who = self.fh.read().strip() or "another process"
            self.fh.close()
            self.fh = None
            raise ConfigError(f"another diphorm run of {self.path.parent} is running ({who}): "
                              "wait for it to finish") from None
        self.fh.seek(0)
        self.fh.truncate()
        import os

        self.fh.write(f"pid {os.getpid()}")
        self.fh.flush()
        return self

    def __exit__(self, *exc):
        if self.fh is not None:
            self.fh.close()


def _clean_partial_files(site) -> None:
    """Remove the temporary files a killed run left in ``SITE/cache`` and ``SITE/products``
    (``.<name>.tmp…``, with SQLite's ``-journal`` of a half-written GeoPackage); only while
    this run holds the site's lock."""
    for folder in (Path(site.root) / "cache", Path(site.root) / "products"):
        if folder.is_dir():
            for p in folder.rglob(".*.tmp*"):
                if p.is_file():
                    p.unlink()


def run_site(site, options: RunOptions | None = None, progress=None, is_cancelled=None,
             progress_text=None) -> RunReport:
    """The whole daily run of a site: ingest → rate → select → pairs → series.

    Incremental and idempotent: what the store already holds is not done again, so a second
    run does nothing and a run killed at any moment is completed by the next one. Bad input
    (a corrupt photo, a foggy week, a knocked camera, a missing surface file) is recorded with
    its reason and the run goes on with the other days and cameras.

    Parameters
    ----------
    site : Site
        The loaded ``site.toml``.
    options : RunOptions, optional
    progress : callable, optional
        Percentage 0–100 of the whole run.
    is_cancelled : callable, optional
        Polled between steps and pairs; the run stops with :class:`CancelledError`, keeping
        what is committed.
    progress_text : callable, optional
        Called with a line saying what the run is doing.
    """
    from .. import __version__
    from ..acquisition import ingest_site
    from ..quality import rate_site, select_daily
    from ..store import _monitoring as ms
    from ..store import open_site_store, utc_text

    options = options or RunOptions()
    t_start = time.perf_counter()
    say = progress_text or (lambda s: None)
    report = RunReport(dry_run=options.dry_run)
    cams = [c.id for c in site.cameras] if options.camera is None else [
        site.camera(options.camera).id]

    def stage(lo, hi):
        if progress is None:
            return None
        return lambda pct: progress(lo + (hi - lo) * float(pct) / 100.0)

    def check():
        if is_cancelled is not None and is_cancelled():
            raise CancelledError("the run was cancelled; what is done is kept")

    lock = _SiteLock(site)
    # the executor before the store: a wrong scheduler address stops the run before it writes.
    # The file lock guards the site folder; a PostGIS store also refuses a run of the same
    # site from another machine (an advisory lock on its schema).
    units = unit_executor(site, options)
    with lock, (contextlib.nullcontext() if options.dry_run else units), \
            open_site_store(site) as store, store.exclusive(f"a run of {site.name}"):
        if not options.dry_run:
            say(f"units of work: {units.description}")
        if not options.dry_run:
            _clean_partial_files(site)
        run_id = None
        if not options.dry_run:
            run_id = ms.start_run(store, __version__, _hash(run_settings(site)),
                                  options.command, utc_text())
            report.run_id = run_id
        outcome = "failed"
        try:
            if not options.dry_run:
                say("ingesting new photos")
                ing = ingest_site(site, store, progress=stage(0, 10), is_cancelled=is_cancelled)
                _record_ingest(ing, report)
                if ing.new:
                    # new photos mean new pairs: the worker processes start (and import) now,
                    # while this process rates and selects
                    from ._unit import warm_up

                    units.warm(warm_up)
                check()
                say("rating photo quality")
                rate_site(site, store, progress=stage(10, 20), is_cancelled=is_cancelled)
                check()
                say("selecting the best photo of each day")
                selection = select_daily(site, store)
                selected, gaps = selection.selected, selection.gaps
            else:
                selected, gaps = ms.stored_selection(store)
            for g in gaps:
                gd = g if isinstance(g, dict) else g.__dict__
                if gd["camera"] in cams:
                    report.gaps.append({"camera": gd["camera"], "day": str(gd["day"]),
                                        "reason": _reason_text(gd.get("reasons"))})
            photos = _selected_photos(site, selected)
            # the products have the bar's last tenth (15 s at 18 MP: more than a pause)
            with_products = options.products and not options.dry_run
            top = 90 if with_products else 100
            for n, cid in enumerate(cams):
                check()
                lo = 20 + (top - 20) * n / len(cams)
                hi = 20 + (top - 20) * (n + 1) / len(cams)
                say(f"{cid}: pairs")
                try:
                    process_camera(site, store, cid, photos.get(cid, []), options, report,
                                   progress=stage(lo, hi), is_cancelled=is_cancelled,
                                   progress_text=say, units=units)
                except CancelledError:
                    raise
                except DiphormError as exc:
                    # a camera whose file, masks or photos are unusable: the others go on
                    msg = str(exc).splitlines()[0]
                    report.failed.append({"camera": cid, "reason": msg})
                    log.error("camera %s failed: %s", cid, msg)
            if with_products:
                _products(site, store, cams, report, say, stage(90, 100),
                          processes=2 if _n_workers(site, options) > 1 else 1)
            outcome = "ok"
        except CancelledError:
            outcome = "interrupted"
            raise
        finally:
            report.seconds = time.perf_counter() - t_start
            log.info("run %s: %s in %.1f s", run_id, outcome, report.seconds)
            if run_id is not None:
                events = [(g["camera"], g.get("day"), "gap", g["reason"]) for g in report.gaps]
                events += [(f.get("camera"), None, "failed", f["reason"]) for f in report.failed]
                events += [(w.get("camera"), None, "warning", w["warning"])
                           for w in report.warnings]
                ms.end_run(store, run_id, outcome, report.to_dict(), utc_text(), events)
    if progress is not None:
        progress(100.0)
    return report


def _products(site, store, cams, report, say, progress=None, processes: int = 1) -> None:
    """The whole record's products of every camera whose series changed (``diphorm export``
    without ``series``: the node time series is the store's live layer ``node_series``, and
    its file would grow with the record, nodes × dates rows rewritten each day;
    ``processes``: 2 with the run's second core, :mod:`._parts`).

    A product that cannot be written is a warning naming it: the record in the store is
    complete, and the products are marked written only once all of them are. With
    ``run.keep_products = "latest"`` (default) the folder the previous run wrote for the whole
    record (``products/CAM/FIRST_LAST``, one more day each day: 50–60 MB at 18 MP) is removed
    once the new one is complete; folders written by ``diphorm export`` are never touched.
    """
    from ._export import EXPORTS, export_site

    daily = tuple(p for p in EXPORTS if p != "series")
    keep_all = run_settings(site)["keep_products"] == "all"
    for n, cid in enumerate(cams):
        key = store.meta(f"series:{cid}")
        if not key or store.meta(f"products:{cid}") == key:
            continue            # no series, or its products are written already
        say(f"{cid}: products")
        part = None if progress is None else (
            lambda pct, n=n: progress((n + pct / 100.0) * 100.0 / len(cams)))
        try:
            files = export_site(site, store, what=daily, camera=cid, progress=part,
                                processes=processes)
            report.cameras.setdefault(cid, {})["products"] = files.get(cid, {})
            new = files.get(cid, {}).get("folder")
            if new:
                old = store.meta(f"products_folder:{cid}")
                if old and not keep_all:
                    _remove_run_products(site, cid, old, new)
                # after the old folder is gone: a run killed before this removes it again
                store.set_meta(f"products_folder:{cid}", Path(new).name)
            store.set_meta(f"products:{cid}", key)
        except (DiphormError, ValueError, OSError) as exc:
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            if getattr(exc, "product", None):         # the part of the products that failed
                msg = f"{exc.product}: {msg}"
            report.warnings.append({"camera": cid, "warning": f"products not written: {msg}"})
            log.error("products of %s failed: %s", cid, msg)


def _remove_run_products(site, cam_id: str, old: str, new: str) -> None:
    """Remove ``products/CAM/OLD`` (a folder a previous run wrote) unless it is ``new``."""
    root = (Path(site.root) / "products" / cam_id).resolve()
    folder = (root / old).resolve()
    if folder == Path(new).resolve() or folder.parent != root or not folder.is_dir():
        return
    shutil.rmtree(folder, ignore_errors=True)
    log.info("products of %s: the previous run's %s removed (run.keep_products = latest)",
             cam_id, old)


def _reason_text(reasons) -> str:
    if not reasons:
        return "no usable photo"
    if isinstance(reasons, str):
        try:
            reasons = json.loads(reasons)
        except ValueError:
            return reasons
    if isinstance(reasons, dict):
        return "no usable photo: " + ", ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
    return str(reasons)


def _record_ingest(ing, report) -> None:
    """The ingestion in the summary: counts, and each photo kept aside or source that failed
    as a warning with its reason (the photos themselves are in the store's ``images``)."""
    report.ingest = {"new": len(ing.new), "skipped": ing.skipped,
                     "quarantined": len(ing.quarantined), "refused": len(ing.refused),
                     "errors": len(ing.errors)}
    for q in ing.quarantined:
        report.warnings.append({"camera": q.get("camera"), "warning": (
            f"{q.get('name')} quarantined: {q.get('reason')}")})
    for e in ing.errors:
        report.warnings.append({"camera": e.get("camera"), "warning": (
            f"ingestion from {e.get('source')} failed: {e.get('error')} (tried again next run)")})
