"""The unit of work of the monitoring run: one pair of one camera (DESIGN §8).

:func:`run_pair` takes only paths and plain settings (a :class:`PairTask`), so that it runs in
any worker process — the local pool or a cluster — and returns plain arrays (a
:class:`PairOutcome`); it writes nothing but the caches it may fill (undistortion maps). The
client alone writes the store.

Steps (paper §2.2): undistort both photos (the camera's ``K`` and size are kept), soften their
vegetation and remove their shading (:func:`soften_vegetation`, :func:`remove_shading`) →
correlate the grid on the area of interest → correlate the stable anchors and remove the
camera motion → project the pixel displacements on the depth map of the pair's surface epoch
(θ filter).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["PairTask", "PairOutcome", "run_pair", "warm_up"]


@dataclass(frozen=True)
class PairTask:
    """Everything a worker needs to compute one pair (paths must be readable by the worker)."""

    camera_id: str
    ref_image: str                  # file name as delivered (store key)
    later_image: str
    ref_path: str                   # originals
    later_path: str
    camera_file: str
    depth_dir: str                  # the surface epoch's depth map (cache folder)
    epoch: str
    aoi_mask: str | None
    stable_mask: str | None
    mask_space: str                 # "undistorted" | "original"
    dic: dict = field(default_factory=dict)       # DicParams fields
    theta_max_deg: float = 70.0
    stabilise: dict = field(default_factory=dict)   # the site's [stabilise] table
    cache_dir: str | None = None
    vegetation_mask: str | None = None   # same space as the other masks
    vegetation_sigma_px: float = 0.0     # > 0: vegetation pixels replaced before correlation
    vegetation: str = "fill"             # how: "fill" (from the ground around) | "lowpass"
    shading_sigma_px: float = 0.0        # > 0: each photo's shading (low-pass) removed first
    photo_cache: str | None = None       # folder of the prepared photos kept between runs
    photo_cache_keep: int = 0            # newest prepared photos kept there (0: no limit)


@dataclass
class PairOutcome:
    """What a worker returns: per-node arrays in grid order, the camera motion, a status."""

    task: PairTask
    status: str                     # done | failed | rejected
    reason: str = ""
    u: np.ndarray | None = None
    v: np.ndarray | None = None
    ncc: np.ndarray | None = None
    sigma: np.ndarray | None = None
    node_status: np.ndarray | None = None
    d_mm: np.ndarray | None = None          # (N, 3) east, north, up
    sigma_mm: np.ndarray | None = None
    motion: dict | None = None
    seconds: float = 0.0
    #: CPU seconds of the worker process per step: photos (decode, undistort, vegetation),
    #: stabilise, correlate, project (the run's log shows them)
    cpu: dict = field(default_factory=dict)

    def summary(self) -> dict:
        if self.node_status is None:
            return {"nodes": 0, "ok": 0, "median_ncc": None}
        ok = self.node_status == "ok"
        return {"nodes": int(self.node_status.size), "ok": int(ok.sum()),
                "median_ncc": float(np.median(self.ncc[ok])) if ok.any() else None}


@lru_cache(maxsize=2)
def _depth_map(folder: str):
    """A worker keeps the depth maps it read (a process computes many pairs of one epoch)."""
    from ..io.depthmap_io import read_depth_map

    return read_depth_map(folder, mmap=True)


def _mask(path, space, camera, cache_dir):
    if path is None:
        return None
    from ..camera import undistort_image
    from ..io.images import read_image, to_grey

    m = read_image(path, grey=False)
    if space == "original":
        m = undistort_image(to_grey(m), camera, cache_dir=cache_dir, interpolation="linear")
        return m > 0
    # a pixel is in the mask where its grey level is > 0, i.e. where any of its colours is
    # (the grey weights are all positive; an alpha channel does not count): thresholded as
    # decoded, without the float32 grey image (~0.1 s of the ~0.2 s of an 18 MP mask)
    if m.ndim == 3:
        return np.any(m[:, :, :3] > 0, axis=2)
    return m > 0


def _file_key(path) -> tuple:
    """A file's identity for the worker caches: path, size and modification time."""
    st = Path(path).stat()
    return (str(path), st.st_size, st.st_mtime_ns)


@lru_cache(maxsize=6)
def _cached_mask(key, space, camera_key, cache_dir):
    """A pair's mask, read once per worker (the masks are the same for every pair of an
    epoch); with a cache folder, also kept there as bits (``masks/arrays/``, what
    :func:`kept_mask_name` names): decoding an 18 MP PNG costs ~0.1 s, every worker, every
    run (undistorting one in the original space more), unpacking its bits ~0.04 s."""
    from ..camera import Camera

    if cache_dir is None:
        m = _mask(key[0], space, Camera.load(camera_key[0]), cache_dir)
    else:
        m = _kept_mask(Path(cache_dir) / "masks" / "arrays", key, space, camera_key, cache_dir)
    m.flags.writeable = False
    return m


#: Mask arrays and fill plans kept in ``cache/masks/arrays`` (the newest; a few per camera and
#: epoch: 2–3 masks and one fill plan).
KEPT_MASKS = 32


def kept_mask_name(key, space, camera_key) -> str:
    """The file name of a kept mask: a hash of the mask file's identity (name, size, time),
    its space and, in the original space, the camera's (its undistortion)."""
    import hashlib

    what = ((Path(key[0]).name, key[1], key[2]), space,
            (Path(camera_key[0]).name, camera_key[1], camera_key[2])
            if space == "original" else None)
    return hashlib.sha256(repr(what).encode()).hexdigest()[:20] + ".npz"


def _kept_mask(folder: Path, key, space, camera_key, cache_dir):
    import contextlib
    import zipfile

    from ..camera import Camera
    from ..io.kept import keep_arrays

    path = folder / kept_mask_name(key, space, camera_key)
    # not there (yet), removed meanwhile, or unreadable: made again
    with contextlib.suppress(OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        with np.load(path, allow_pickle=False) as z:
            bits, width = z["bits"], int(z["width"])
        return np.unpackbits(bits, axis=1, count=width).view(bool)
    m = _mask(key[0], space, Camera.load(camera_key[0]), cache_dir)
    if keep_arrays(path, bits=np.packbits(m, axis=1), width=np.int64(m.shape[1])):
        with contextlib.suppress(OSError):
            _prune(folder, "*.npz", KEPT_MASKS)
    return m


@lru_cache(maxsize=2)
def _cached_fill_plan(key, space, camera_key, cache_dir, sigma_px):
    """The vegetation fill's :func:`fill_plan` of a mask and σ, made once per worker; with a
    cache folder also kept there (``masks/arrays/fill_….npz``): making it costs ~0.25 CPU-s at
    18 MP, about what it saves on the photo, and a daily run prepares one new photo per
    worker."""
    import contextlib
    import hashlib
    import zipfile

    from ..io.kept import keep_arrays

    mask = _cached_mask(key, space, camera_key, cache_dir)
    if cache_dir is None:
        return fill_plan(mask, sigma_px)
    folder = Path(cache_dir) / "masks" / "arrays"
    name = hashlib.sha256(repr((kept_mask_name(key, space, camera_key), float(sigma_px),
                                "fill plan 1")).encode()).hexdigest()[:20]
    path = folder / f"fill_{name}.npz"
    with contextlib.suppress(OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        with np.load(path, allow_pickle=False) as z:
            head = z["head"]
            levels = [(z[f"idx{i}"], z[f"den{i}"]) for i in range(int(head[3]))]
            plan = {"shape": (int(head[0]), int(head[1])), "halvings": int(head[2]),
                    "sigma_px": float(z["sigmas"][0]), "sigma": float(z["sigmas"][1]),
                    "levels": levels, "rest": z["rest"]}
        if plan["shape"] == mask.shape and plan["sigma_px"] == float(sigma_px):
            return plan
    plan = fill_plan(mask, sigma_px)
    small = np.int32 if mask.size < 2 ** 31 else np.int64
    arrays = {f"idx{i}": idx.astype(small) for i, (idx, _) in enumerate(plan["levels"])}
    arrays.update({f"den{i}": den for i, (_, den) in enumerate(plan["levels"])})
    if keep_arrays(path, head=np.array([*plan["shape"], plan["halvings"],
                                        len(plan["levels"])], np.int64),
                   sigmas=np.array([plan["sigma_px"], plan["sigma"]]),
                   rest=plan["rest"].astype(small), **arrays):
        with contextlib.suppress(OSError):
            _prune(folder, "*.npz", KEPT_MASKS)
    return plan


@lru_cache(maxsize=3)
def _cached_photo(key, camera_key, cache_dir, vegetation=None, keep=None, shading_px=0.0):
    """A photo decoded to grey and undistorted (cubic), its vegetation replaced when
    ``vegetation = (mask key, mask space, σ px, how)`` (:func:`replace_vegetation`), then its
    shading removed when ``shading_px`` > 0 (:func:`remove_shading`); once per worker: the pairs
    of a day share their photos (a network pairs the new photo with the k previous ones).

    ``keep = (folder, n)``: the prepared photo is also kept in ``folder`` (``.npy``, the same
    float32 pixels), read from there when another worker or an earlier run prepared it, and
    the folder holds at most its ``n`` newest (0: no limit): the next day's pairs use the
    k previous photos again (~1 CPU-s each at 18 MP to prepare).
    """
    if keep is None:
        img = _prepare_photo(key, camera_key, cache_dir, vegetation, shading_px)
    else:
        folder, n = keep
        img = _kept_photo(Path(folder), int(n), key, camera_key, cache_dir, vegetation,
                          shading_px)
    img.flags.writeable = False
    return img


def _prepare_photo(key, camera_key, cache_dir, vegetation, shading_px=0.0):
    from ..camera import Camera, undistort_image
    from ..io.images import read_image

    # cubic resampling: 0.002–0.013 px less error than linear (benchmarks/error_budget.py)
    img = undistort_image(read_image(key[0], grey=True), Camera.load(camera_key[0]),
                          cache_dir=cache_dir, interpolation="cubic")
    if vegetation is not None:
        veg_key, space, sigma, how = vegetation
        plan = _cached_fill_plan(veg_key, space, camera_key, cache_dir, sigma) \
            if how == "fill" else None
        img = replace_vegetation(img, _cached_mask(veg_key, space, camera_key, cache_dir),
                                 sigma, how, plan=plan)
    if shading_px > 0:
        img = remove_shading(img, shading_px)
    return img


def prepared_photo_name(key, camera_key, vegetation, shading_px=0.0) -> str:
    """The file name of a prepared photo: a hash of what makes its pixels — the photo's and
    the camera's files (name, size, time), the vegetation mask's, σ and way, the shading
    removal's σ, the resampling."""
    import hashlib

    def ident(k):
        return None if k is None else (Path(k[0]).name, k[1], k[2])

    what = (ident(key), ident(camera_key), "cubic",
            None if vegetation is None else (ident(vegetation[0]), *vegetation[1:]),
            float(shading_px))
    return hashlib.sha256(repr(what).encode()).hexdigest()[:20] + ".npy"


def _load_kept(path: Path):
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError):      # not there (yet), removed meanwhile, or unreadable
        return None


def _kept_photo(folder: Path, n: int, key, camera_key, cache_dir, vegetation, shading_px=0.0):
    import contextlib
    import os

    path = folder / prepared_photo_name(key, camera_key, vegetation, shading_px)
    img = _load_kept(path)
    if img is not None:
        return img
    folder.mkdir(parents=True, exist_ok=True)
    lock = folder / f".{path.stem}.tmp.lock"
    with open(lock, "a") as fh:
        # one worker prepares it, another that needs it waits and reads it (where the
        # platform or the file system has no lock, both prepare it: the same pixels)
        with contextlib.suppress(ImportError, OSError):
            import fcntl

            fcntl.flock(fh, fcntl.LOCK_EX)
        img = _load_kept(path)
        if img is None:
            img = _prepare_photo(key, camera_key, cache_dir, vegetation, shading_px)
            tmp = folder / f".{path.stem}.tmp{os.getpid()}.npy"
            np.save(tmp, img, allow_pickle=False)
            tmp.replace(path)          # complete or absent: a killed run leaves no half file
            prune_kept_photos(folder, n)
    with contextlib.suppress(OSError):
        lock.unlink()
    return img


def kept_photo_files(folder) -> list:
    """The prepared photos of a folder (not the temporary files being written there)."""
    return [p for p in Path(folder).glob("*.npy") if not p.name.startswith(".")]


def prune_kept_photos(folder, n: int) -> None:
    """Keep the ``n`` newest prepared photos of a folder (0: all)."""
    _prune(folder, "*.npy", n)


def _prune(folder, pattern: str, n: int) -> None:
    """Keep the ``n`` newest files of ``folder`` matching ``pattern`` (0: all), not the
    temporary ones being written there."""
    import contextlib

    if n <= 0:
        return
    files = []
    for p in Path(folder).glob(pattern):
        if p.name.startswith("."):
            continue
        with contextlib.suppress(OSError):
            files.append((p.stat().st_mtime_ns, p.name, p))
    for *_, p in sorted(files, reverse=True)[n:]:
        with contextlib.suppress(OSError):
            p.unlink()


def clear_caches() -> None:
    """Forget the photos, masks and depth maps a process kept (the in-process executor calls
    this after a camera's pairs, so that QGIS does not hold them)."""
    for f in (_cached_photo, _cached_mask, _cached_fill_plan, _depth_map):
        f.cache_clear()


#: How the vegetation pixels are replaced before correlation (``run.vegetation``).
VEGETATION_MODES = ("fill", "lowpass")


def replace_vegetation(image: np.ndarray, vegetation: np.ndarray, sigma_px: float,
                       how: str = "fill", plan=None) -> np.ndarray:
    """The photo with its vegetation pixels replaced: :func:`fill_vegetation` (``"fill"``,
    with its ``plan`` when given) or :func:`soften_vegetation` (``"lowpass"``); σ in px."""
    if how == "fill":
        return fill_vegetation(image, vegetation, sigma_px, plan=plan)
    if how == "lowpass":
        return soften_vegetation(image, vegetation, sigma_px)
    raise ValueError(f"vegetation must be one of {', '.join(VEGETATION_MODES)}, got {how!r}")


def fill_vegetation(image: np.ndarray, vegetation: np.ndarray, sigma_px: float,
                    plan=None) -> np.ndarray:
    """The photo with its vegetation pixels filled from the ground around them.

    Normalised convolution: ``blur(img·g) / blur(g)`` with ``g`` the pixels that are not
    vegetation and a Gaussian of σ px — each vegetation pixel becomes the Gaussian-weighted mean
    of the ground nearest to it. Unlike a low-pass of the vegetation itself
    (:func:`soften_vegetation`), the filled pixels keep neither the vegetation's texture nor its
    own brightness, which differs from the ground's and changes from photo to photo: the
    vegetation's outline, fixed in the image, no longer makes an edge that holds a patch
    reaching into it to zero displacement. The fill moves with the ground it comes from. A pixel
    deeper than ~3σ in the vegetation (which no patch of a node outside it sees) is filled from
    the same sums at half that resolution (2σ), a quarter (4σ)…; a photo without any ground is
    returned as it is. Pixels outside the mask are untouched.

    ``plan``: :func:`fill_plan` of the same mask and σ (what does not depend on the photo:
    ``blur(g)`` and the pixels each level fills), to fill many photos of one camera; the
    pixels are the same as without it.
    """
    img = np.asarray(image, dtype=np.float32)
    veg = np.asarray(vegetation, dtype=bool)
    if veg.shape != img.shape:
        raise ValueError(f"the vegetation mask is {veg.shape[1]}×{veg.shape[0]} px, the photo "
                         f"{img.shape[1]}×{img.shape[0]} px")
    if plan is None:
        plan = fill_plan(veg, sigma_px)
    elif tuple(plan["shape"]) != img.shape or float(plan["sigma_px"]) != float(sigma_px):
        raise ValueError("fill_vegetation: the plan is of another mask size or σ")
    out = img.copy()
    levels = plan["levels"]
    if not levels:
        return out
    num = img * (~veg).astype(np.float32)
    for _ in range(int(plan["halvings"])):
        num = _halve(num)
    flat = out.reshape(-1)
    for n_level, (idx, den) in enumerate(levels):
        if n_level:
            num = _halve(num)
        n = _blur_back(num, plan["sigma"], img.shape)
        flat[idx] = n.reshape(-1)[idx] / den
    if plan["rest"].size:
        flat[plan["rest"]] = float(img[~veg].mean())     # not reached in practice
    return out


def fill_plan(vegetation: np.ndarray, sigma_px: float) -> dict:
    """What :func:`fill_vegetation` computes from the mask alone: the halvings before the
    first level and its σ, and per level the flat indices of the pixels it fills (those that
    no finer level reached and where ``blur(g)`` > 1e-3) with ``blur(g)`` there; ``rest``:
    pixels no level reached (filled with the ground's mean)."""
    veg = np.asarray(vegetation, dtype=bool)
    plan = {"shape": veg.shape, "sigma_px": float(sigma_px), "levels": [], "halvings": 0,
            "sigma": float(sigma_px), "rest": np.zeros(0, np.int64)}
    if not veg.any() or veg.all():
        return plan
    # the fill is smooth at σ: the sums are blurred at the coarsest power-of-two scale that
    # leaves σ ≥ 4 px (σ 8 px: half the resolution) and brought back bilinearly — on a photo
    # of the bundled site the fill moves by 0.1 grey level (median; p99 0.8, max 2.1 of 235)
    # and costs ~40 % less at 18 MP (a quarter of the resolution: p99 2.9, max 9.6)
    den = (~veg).astype(np.float32)
    sigma = float(sigma_px)
    while sigma >= 8.0 and min(den.shape) >= 8:
        den = _halve(den)
        sigma /= 2.0
        plan["halvings"] += 1
    plan["sigma"] = sigma
    todo = veg.reshape(-1)
    while True:
        d = _blur_back(den, sigma, veg.shape).reshape(-1)
        # 1e-3: the ground's weight at ~3σ from it; below, the float32 rounding of n would show
        reach = todo & (d > 1e-3)
        idx = np.flatnonzero(reach)
        plan["levels"].append((idx, d[idx]))
        todo = todo & ~reach
        if not todo.any():
            return plan
        if min(den.shape) < 4:
            plan["rest"] = np.flatnonzero(todo)
            return plan
        den = _halve(den)


def _blur_back(a: np.ndarray, sigma: float, shape) -> np.ndarray:
    """``a`` blurred (Gaussian σ px, reflected border) and brought back to ``shape``
    (bilinear) when it is coarser."""
    import cv2

    b = cv2.GaussianBlur(a, (0, 0), sigmaX=sigma, borderType=cv2.BORDER_REFLECT)
    if b.shape != tuple(shape):
        b = cv2.resize(b, (shape[1], shape[0]), interpolation=cv2.INTER_LINEAR)
    return b


def _halve(a: np.ndarray) -> np.ndarray:
    """Half the resolution, each pixel the mean of its 2 × 2 (area)."""
    import cv2

    return cv2.resize(a, ((a.shape[1] + 1) // 2, (a.shape[0] + 1) // 2),
                      interpolation=cv2.INTER_AREA)


def soften_vegetation(image: np.ndarray, vegetation: np.ndarray, sigma_px: float) -> np.ndarray:
    """The photo with its vegetation pixels replaced by their Gaussian low-pass (σ in px).

    Vegetation changes its texture from photo to photo; a patch that holds some of it matches
    that texture too (on the bundled site a node whose 40 px patch is 10–25 % vegetation has
    3.6× the error of a clean one). Low-passed, the vegetation keeps its mean brightness — the
    patch's statistics barely change — but loses the fine pattern that misleads the match; the
    rest of the patch decides.
    """
    import cv2

    img = np.asarray(image, dtype=np.float32)
    blur = cv2.GaussianBlur(img, (0, 0), sigmaX=float(sigma_px), borderType=cv2.BORDER_REFLECT)
    return np.where(vegetation, blur, img)


def remove_shading(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """The photo less its Gaussian low-pass (σ in px), plus its mean grey level (float32).

    The light of a photo — the sun's height and direction, an overcast sky — shades the relief
    of the ground at scales larger than its texture; the correlation of a 40 px patch takes a
    change of that shading between two photos for a shift (each is normalised by its mean and
    contrast, not by a gradient across it). On the bundled site a pair of photos in different
    light is 0.01–0.3 px off at a node, against 0.01 px for photos in the same light. Removing
    the low-pass keeps the texture (which moves with the ground) and drops most of the shading
    (a linear gradient exactly, away from the border).
    """
    import cv2

    img = np.asarray(image, dtype=np.float32)
    blur = cv2.GaussianBlur(img, (0, 0), sigmaX=float(sigma_px), borderType=cv2.BORDER_REFLECT)
    return img - blur + np.float32(img.mean())


def _motion_record(motion) -> dict:
    """The camera motion as the store keeps it (``camera_motion`` table)."""
    d = motion.to_dict()
    return {"model": d["model"], "params": d.get("params"), "n_used": d.get("n_used"),
            "n_rejected": d.get("n_rejected"), "residual_rms_px": d.get("residual_rms_px"),
            "shift_px": d.get("shift_px"), "recalibrate": bool(d.get("recalibrate")),
            "warnings": list(d.get("warnings") or [])}


def warm_up() -> None:
    """Import what :func:`run_pair` needs (a new worker process's first second and more)."""
    import cv2  # noqa: F401

    from .. import dic, projection, stabilise  # noqa: F401
    from ..camera import Camera  # noqa: F401
    from ..io import depthmap_io, images  # noqa: F401


def _threads(params):
    """``params`` with the correlation's threads: one per unit where units run side by side
    (``workers`` = 1), plus the pool's workers that are idle now — the last units of a run,
    which would leave their cores idle (a correlation's nodes are the same on any number
    of threads)."""
    from dataclasses import replace

    from ._executor import idle_workers

    spare = idle_workers() if params.workers == 1 else 0
    return replace(params, workers=1 + spare) if spare else params


def run_pair(task: PairTask) -> PairOutcome:
    """Compute one pair; every expected failure becomes a ``failed``/``rejected`` outcome.

    A :class:`~diphorm.core.errors.DiphormError` (unreadable photo, too few anchors, missing
    depth map…) is returned as ``failed`` with its message; a camera motion beyond
    ``max_shift_px`` as ``rejected`` ("recalibrate"). Anything else is a bug and propagates.
    """
    from ..camera import Camera
    from ..dic import DicParams, match_grid
    from ..errors import DiphormError
    from ..projection import project_nodes

    t0 = time.perf_counter()
    cpu = {}
    c0 = time.process_time()

    def lap(name):
        nonlocal c0
        c1 = time.process_time()
        cpu[name] = round(cpu.get(name, 0.0) + c1 - c0, 3)
        c0 = c1

    try:
        camera = Camera.load(task.camera_file)
        cache = task.cache_dir
        cam_key = _file_key(task.camera_file)

        def mask(path):
            return None if path is None else _cached_mask(_file_key(path), task.mask_space,
                                                          cam_key, cache)

        veg = None
        if task.vegetation_mask is not None and task.vegetation_sigma_px > 0:
            veg = (_file_key(task.vegetation_mask), task.mask_space, task.vegetation_sigma_px,
                   task.vegetation)
        shade = float(task.shading_sigma_px)
        keep = None if task.photo_cache is None else (task.photo_cache, task.photo_cache_keep)
        ref = _cached_photo(_file_key(task.ref_path), cam_key, cache, veg, keep, shade)
        later = _cached_photo(_file_key(task.later_path), cam_key, cache, veg, keep, shade)
        params = DicParams(**task.dic)
        aoi = mask(task.aoi_mask)
        lap("photos")
        motion = None
        if task.stable_mask is not None:
            from ..stabilise import StabiliseParams, correlate_stabilised, stabilise_pair

            # camera motion on the anchors (coarse estimate first, so a large shake needs no
            # large search), then every node searched around its predicted position and the
            # motion removed position by position (paper §2.2; issue 9's models)
            sp = StabiliseParams.from_site(task.stabilise)
            stable = mask(task.stable_mask)
            cm = stabilise_pair(ref, later, camera, stable, sp, dic_params=_threads(params))
            lap("stabilise")
            result = correlate_stabilised(ref, later, cm, _threads(params), mask=aoi)
            motion = _motion_record(cm)
        else:
            result = match_grid(ref, later, _threads(params), mask=aoi)
        lap("correlate")
        depth = _depth_map(task.depth_dir)
        nodes = project_nodes(result, depth, theta_max_deg=task.theta_max_deg)
        lap("project")
    except DiphormError as exc:
        return PairOutcome(task=task, status="failed", reason=str(exc).splitlines()[0],
                           seconds=time.perf_counter() - t0, cpu=cpu)
    out = PairOutcome(
        task=task, status="done", u=nodes.u, v=nodes.v, ncc=nodes.ncc, sigma=nodes.sigma,
        node_status=np.asarray(nodes.status).astype(str),
        d_mm=np.column_stack([nodes.de_mm, nodes.dn_mm, nodes.dz_mm]),
        sigma_mm=nodes.sigma_mm, motion=motion, seconds=time.perf_counter() - t0, cpu=cpu)
    limit = float(task.stabilise.get("max_shift_px", 10.0))
    if motion is not None and (motion["shift_px"] or 0.0) > limit:
        # beyond the limit the pose of the calibration no longer holds: the pair is not used
        out.status = "rejected"
        out.reason = (f"{Path(task.ref_path).name} → {Path(task.later_path).name}: the camera "
                      f"moved {motion['shift_px']:.1f} px, more than stabilise.max_shift_px = "
                      f"{limit:g}: recalibrate the camera")
    elif motion is not None and motion["warnings"]:
        # the anchors' residual says something moved: the pair is kept, the warning shown
        out.reason = "; ".join(motion["warnings"])
    return out
