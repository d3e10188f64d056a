"""Explainable image-quality measures of one photo, at reduced resolution (paper §2.2).

Every measure is computed on a working copy ``work_px`` wide (default 800 px; a JPEG is
decoded at 1/2, 1/4 or 1/8 scale by libjpeg where that is still wider, then resized), on the
camera's AOI and stable masks together (the whole frame where the site has none). Grey
levels are in [0, 1].

===================  ========================================================================
measure              meaning
===================  ========================================================================
brightness           mean grey level
contrast             standard deviation of the grey level
sharpness            mean absolute Laplacian / (contrast + 0.02): edge energy per unit contrast
clipped_high         fraction of pixels with a channel ≥ 250/255 (blown out)
clipped_low          fraction of pixels with grey ≤ 5/255 (crushed)
glare_clip           fraction of the whole frame (sky included) with a channel ≥ 250/255: the
                     sun or its flare in the view
haze                 mean dark channel (min over RGB, then a 7-px minimum filter) / brightness:
                     airlight fills the darkest channel of every patch (He et al.'s prior)
haze_spread          (90th − 10th percentile) of the dark channel over 32-px blocks /
                     brightness: haze is even, snow patches and a glare veil are not
saturation           mean HSV saturation (max − min) / max
whiteness            fraction of neutral pixels (saturation < 0.06): snow, fog, a grey veil
colour_cast          largest |channel mean − grey mean| / grey mean
streaks              energy of thin near-vertical lines (rain) per unit contrast
ncc_share            share of textured patches (AOI and stable) whose NCC with the reference
                     is ≥ 0.70 after a coarse global shift (the direct test for correlation)
ncc_stable, ncc_aoi  the same on the stable (anchor) patches only, on the AOI patches only
contrast_ratio       contrast / the reference's contrast
sharpness_ratio      sharpness / the reference's sharpness
saturation_ratio     saturation / the reference's (NaN when the reference is grey)
shadow               lighting change against the reference: (95th − 5th percentile) of the
                     log ratio of the two photos smoothed over 1 % of the width; shadows that
                     moved since the reference raise it (the same shadows do not: they do
                     not hurt the correlation)
obstruction          fraction of 32-px blocks that lost their texture (< 0.4 × the median
                     loss) and darkened against the reference: an object in front of the lens
shift_px             the coarse global shift found (px of the working copy)
===================  ========================================================================

Full resolution is not needed by any of them: softness finer than one working pixel
(< 6 px at 5184 px width) is not seen by ``sharpness``; that is the price of a 0.5 s budget.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["WorkImage", "load_work_image", "photo_measures", "reference_measures",
           "NCC_MIN", "PATCH_PX"]

#: NCC threshold of a usable patch (the paper's DIC threshold, §3.3).
NCC_MIN = 0.70
#: Side of the NCC patches on the working copy, px.
PATCH_PX = 24
#: Search radius around the global shift, px of the working copy.
SEARCH_PX = 2


@dataclass
class WorkImage:
    """A photo at working resolution: BGR float32 [0, 1], grey, and the region masks."""

    bgr: np.ndarray
    grey: np.ndarray
    region: np.ndarray      # bool: AOI ∪ stable (or all)
    aoi: np.ndarray | None
    stable: np.ndarray | None
    full_size: tuple        # (width, height) of the photo


def _decode_reduced(data: np.ndarray, full_w: int, work_px: int):
    import cv2

    flag = cv2.IMREAD_COLOR
    for k, f in ((8, cv2.IMREAD_REDUCED_COLOR_8), (4, cv2.IMREAD_REDUCED_COLOR_4),
                 (2, cv2.IMREAD_REDUCED_COLOR_2)):
        if full_w // k >= work_px:
            flag = f
            break
    return cv2.imdecode(data, flag)


def _mask_at(path, shape) -> np.ndarray | None:
    if path is None:
        return None
    import cv2

    m = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if m is None:
        raise InputError(f"cannot read mask {path}")
    m = cv2.resize(m, (shape[1], shape[0]), interpolation=cv2.INTER_NEAREST)
    return m > 127


def load_work_image(source, masks: dict | None = None, work_px: int = 800) -> WorkImage:
    """Decode a photo (path, bytes or a BGR/grey uint8 array) into a :class:`WorkImage`.

    ``masks``: ``{"aoi": path, "stable": path}`` (either may be missing).
    """
    import cv2

    if isinstance(source, np.ndarray):
        img = source
        full = (img.shape[1], img.shape[0])
    else:
        data = source if isinstance(source, (bytes, bytearray)) else Path(source).read_bytes()
        buf = np.frombuffer(data, np.uint8)
        from ..acquisition._photo import jpeg_size

        full = jpeg_size(bytes(data[:65536])) if bytes(data[:2]) == b"\xff\xd8" else None
        if full is None:
            img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
            full = None if img is None else (img.shape[1], img.shape[0])
        else:
            img = _decode_reduced(buf, full[0], work_px)
        if img is None:
            where = source if isinstance(source, (str, Path)) else "(bytes)"
            raise InputError(f"cannot decode photo {where} (corrupt JPEG?)")
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    h, w = img.shape[:2]
    if w != work_px:
        size = (work_px, max(1, int(round(h * work_px / w))))
        img = cv2.resize(img, size, interpolation=cv2.INTER_AREA if w > work_px
                         else cv2.INTER_LINEAR)
    scale = 1.0 / (65535.0 if img.dtype == np.uint16 else 255.0)
    bgr = img.astype(np.float32) * scale
    grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
    masks = masks or {}
    aoi = _mask_at(masks.get("aoi"), grey.shape)
    stable = _mask_at(masks.get("stable"), grey.shape)
    if aoi is None and stable is None:
        region = np.ones(grey.shape, bool)
    else:
        region = np.zeros(grey.shape, bool)
        for m in (aoi, stable):
            if m is not None:
                region |= m
        if region.mean() < 0.01:
            region[:] = True
    return WorkImage(bgr=bgr, grey=grey, region=region, aoi=aoi, stable=stable,
                     full_size=tuple(full))


def _blocks(a: np.ndarray, b: int) -> np.ndarray:
    h, w = (a.shape[0] // b) * b, (a.shape[1] // b) * b
    return a[:h, :w].reshape(h // b, b, w // b, b)


def photo_measures(im: WorkImage) -> dict:
    """The measures that need no reference photo (a dict of floats)."""
    import cv2

    g, bgr, R = im.grey, im.bgr, im.region
    vals = g[R]
    brightness = float(vals.mean())
    contrast = float(vals.std())
    lap = cv2.Laplacian(cv2.GaussianBlur(g, (0, 0), 0.7), cv2.CV_32F, ksize=3)
    sharpness = float(np.abs(lap[R]).mean() / (contrast + 0.02))
    b_, g_, r_ = cv2.split(bgr)
    mx = cv2.max(cv2.max(b_, g_), r_)
    mn = cv2.min(cv2.min(b_, g_), r_)
    clipped = mx >= 250 / 255
    dark = cv2.erode(mn, np.ones((7, 7), np.uint8))
    inside = _blocks(R.astype(np.float32), 32).mean(axis=(1, 3)) > 0.5
    db = _blocks(dark, 32).mean(axis=(1, 3))[inside]
    spread = float(np.percentile(db, 90) - np.percentile(db, 10)) if db.size >= 4 else 0.0
    sat = (mx - mn) / np.maximum(mx, 1e-3)
    means = np.array([c[R].mean() for c in (b_, g_, r_)])
    # rain streaks: thin near-vertical lines = what a horizontal smoothing removes and a
    # vertical one keeps
    hp = g - cv2.blur(g, (5, 1))
    streaks = float(np.abs(cv2.blur(hp, (1, 9))[R]).mean() / (contrast + 0.02))
    b = max(brightness, 1e-3)
    return dict(brightness=brightness, contrast=contrast, sharpness=sharpness,
                clipped_high=float(clipped[R].mean()), clipped_low=float((vals <= 5 / 255).mean()),
                glare_clip=float(clipped.mean()), haze=float(dark[R].mean() / b),
                haze_spread=spread / b, saturation=float(sat[R].mean()),
                whiteness=float((sat[R] < 0.06).mean()),
                colour_cast=float(np.abs(means - brightness).max() / b), streaks=streaks)


def _global_shift(g: np.ndarray, ref: np.ndarray) -> tuple[float, float]:
    import cv2

    win = cv2.createHanningWindow((g.shape[1], g.shape[0]), cv2.CV_32F)
    (dx, dy), _ = cv2.phaseCorrelate(ref.astype(np.float32), g.astype(np.float32), win)
    return float(dx), float(dy)


def _patch_ncc(g, ref, mask, shift) -> tuple[int, int]:
    """(patches with NCC ≥ NCC_MIN, textured patches) of ``mask`` (None → whole frame)."""
    import cv2

    H, W = g.shape
    P, S = PATCH_PX, SEARCH_PX
    dx, dy = int(round(shift[0])), int(round(shift[1]))
    good = total = 0
    for r0 in range(S + max(0, -dy), H - P - S - max(0, dy), P):
        for c0 in range(S + max(0, -dx), W - P - S - max(0, dx), P):
            if mask is not None and mask[r0:r0 + P, c0:c0 + P].mean() < 0.5:
                continue
            tpl = ref[r0:r0 + P, c0:c0 + P]
            if tpl.std() < 0.01:          # no texture in the reference: not a test
                continue
            total += 1
            r1, c1 = r0 + dy - S, c0 + dx - S
            win = g[r1:r1 + P + 2 * S, c1:c1 + P + 2 * S]
            if win.std() < 1e-4:
                continue
            res = cv2.matchTemplate(win, tpl, cv2.TM_CCOEFF_NORMED)
            if float(res.max()) >= NCC_MIN:
                good += 1
    return good, total


def _aligned(g: np.ndarray, shift) -> np.ndarray:
    import cv2

    M = np.float32([[1, 0, -shift[0]], [0, 1, -shift[1]]])
    return cv2.warpAffine(g, M, (g.shape[1], g.shape[0]), flags=cv2.INTER_LINEAR,
                          borderMode=cv2.BORDER_REPLICATE)


def reference_measures(im: WorkImage, ref: WorkImage | None, own: dict,
                       ref_own: dict | None) -> dict:
    """The measures that compare the photo with the camera's reference photo.

    Without a reference (the first clear photo is not known yet) they are NaN, and the rules
    decide on the other measures alone.
    """
    import cv2

    nan = float("nan")
    keys = ("ncc_share", "ncc_stable", "ncc_aoi", "contrast_ratio", "sharpness_ratio",
            "saturation_ratio", "shadow", "obstruction", "shift_px")
    if ref is None or ref.grey.shape != im.grey.shape:
        return dict.fromkeys(keys, nan)
    g, rg, R = im.grey, ref.grey, im.region
    shift = _global_shift(g, rg)
    parts = {}
    for key, mask in (("stable", im.stable), ("aoi", im.aoi)):
        if mask is not None:
            parts[key] = _patch_ncc(g, rg, mask, shift)
    if not parts:
        parts["all"] = _patch_ncc(g, rg, None, shift)
    good = sum(p[0] for p in parts.values())
    total = sum(p[1] for p in parts.values())
    out = dict(ncc_share=good / total if total else nan)
    for key in ("stable", "aoi"):
        p = parts.get(key)
        out[f"ncc_{key}"] = (p[0] / p[1]) if p and p[1] else nan
    out["contrast_ratio"] = own["contrast"] / max(ref_own["contrast"], 1e-4)
    out["sharpness_ratio"] = own["sharpness"] / max(ref_own["sharpness"], 1e-4)
    out["saturation_ratio"] = (own["saturation"] / ref_own["saturation"]
                               if ref_own["saturation"] >= 0.02 else nan)
    ga = _aligned(g, shift)
    sigma = max(1.0, g.shape[1] / 100)
    lr = np.log(np.maximum(cv2.GaussianBlur(ga, (0, 0), sigma), 1e-3)
                / np.maximum(cv2.GaussianBlur(rg, (0, 0), sigma), 1e-3))[R]
    out["shadow"] = float(np.percentile(lr, 95) - np.percentile(lr, 5))
    lap = _blocks(np.abs(cv2.Laplacian(ga, cv2.CV_32F)), 32).mean(axis=(1, 3))
    lap_ref = _blocks(np.abs(cv2.Laplacian(rg, cv2.CV_32F)), 32).mean(axis=(1, 3))
    mean = _blocks(ga, 32).mean(axis=(1, 3))
    mean_ref = _blocks(rg, 32).mean(axis=(1, 3))
    inside = _blocks(R.astype(np.float32), 32).mean(axis=(1, 3)) > 0.5
    if inside.sum() >= 4:
        sr = lap / np.maximum(lap_ref, 1e-4)
        mr = mean / np.maximum(mean_ref, 1e-4)
        lost = (sr < 0.4 * np.median(sr[inside])) & (mr < 0.85 * np.median(mr[inside]))
        out["obstruction"] = float(lost[inside].mean())
    else:
        out["obstruction"] = nan
    out["shift_px"] = float(np.hypot(*shift))
    return out
