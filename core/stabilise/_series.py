"""The motion of a camera over time: a table (CSV/JSON) and a plot (angles and px per photo)."""

from __future__ import annotations

import csv
import datetime as dt
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from ._drift import motion_components

__all__ = ["MotionRecord", "SeriesResult", "photo_time_utc", "plot_motion_series",
           "stabilise_series", "stabilised_match_files", "write_motion_table"]


@dataclass
class MotionRecord:
    """One later photo of the series: its name, time (aware, UTC; None if unknown), and
    its motion (``CameraMotion.to_dict()``) or the error that kept it from being stabilised."""

    photo: str
    time: dt.datetime | None
    motion: dict | None
    error: str | None = None
    extra: dict = field(default_factory=dict)

    def row(self) -> dict:
        """Flat row of the motion table."""
        m = self.motion or {}
        out = {"photo": self.photo,
               "time_utc": self.time.astimezone(dt.timezone.utc).isoformat()
               if self.time else "",
               "model": m.get("model", ""), "n_used": m.get("n_used", ""),
               "n_rejected": m.get("n_rejected", ""),
               "residual_rms_px": m.get("residual_rms_px", ""),
               "shift_px": m.get("shift_px", ""), "du_centre_px": m.get("du_centre_px", ""),
               "dv_centre_px": m.get("dv_centre_px", "")}
        for k, v in (m.get("params") or {}).items():
            if k != "H":
                out[k] = v
        for k, v in (m.get("param_sigma") or {}).items():
            out[f"sigma_{k}"] = v
        if m.get("H") is not None:
            out["H"] = json.dumps(m["H"])
        out["recalibrate"] = m.get("recalibrate", "")
        out["warnings"] = " | ".join(m.get("warnings") or [])
        out["error"] = self.error or ""
        return out


def photo_time_utc(path, timezone: str = "UTC") -> dt.datetime | None:
    """EXIF ``DateTimeOriginal`` (local camera time in ``timezone``) → aware UTC, or None."""
    from zoneinfo import ZoneInfo

    try:
        from PIL import Image

        with Image.open(path) as im:
            exif = im.getexif()
            sub = exif.get_ifd(0x8769) if hasattr(exif, "get_ifd") else {}
            raw = sub.get(0x9003) or exif.get(0x0132)
    except Exception:  # noqa: BLE001 - a photo without EXIF is a normal case
        return None
    if not raw:
        return None
    try:
        local = dt.datetime.strptime(str(raw).strip("\x00 "), "%Y:%m:%d %H:%M:%S")
    except ValueError:
        return None
    return local.replace(tzinfo=ZoneInfo(timezone)).astimezone(dt.timezone.utc)


def write_motion_table(path, records, extra: dict | None = None) -> Path:
    """Write the series as ``.csv`` (one row per photo) or ``.json`` (rows + ``extra``)."""
    p = Path(path)
    if p.suffix.lower() not in (".csv", ".json"):
        raise InputError(f"{p}: the motion table must be a .csv or .json file")
    rows = [r.row() for r in records]
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.stem}.tmp{os.getpid()}{p.suffix}")
    if p.suffix.lower() == ".json":
        doc = {"photos": [{"photo": r.photo,
                           "time_utc": r.time.isoformat() if r.time else None,
                           "motion": r.motion, "error": r.error} for r in records]}
        doc.update(extra or {})
        tmp.write_text(json.dumps(doc, indent=1, default=str))
    else:
        keys: list = []
        for r in rows:
            keys += [k for k in r if k not in keys]
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            for r in rows:
                w.writerow(r)
    tmp.replace(p)
    return p


def plot_motion_series(path, records, title: str | None = None) -> Path:
    """PNG of the motion over time: the model's angles (°) or the image-centre motion (px),
    the largest image motion and the anchors' residual RMS (px), one point per photo."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    recs = [r for r in records if r.motion]
    if not recs:
        raise InputError("no stabilised photo to plot")
    use_time = all(r.time is not None for r in recs)
    xs = [r.time for r in recs] if use_time else list(range(1, len(recs) + 1))
    fig = Figure(figsize=(10, 7), dpi=110)
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    comps = [motion_components(r.motion) for r in recs]
    names = {"rx_deg": "tilt rx (°)", "ry_deg": "pan ry (°)", "rz_deg": "roll rz (°)",
             "du_centre_px": "centre du (px)", "dv_centre_px": "centre dv (px)"}
    for key in comps[0]:
        ax1.plot(xs, [c[key] for c in comps], ".-", lw=0.8, ms=4, label=names[key])
    ax1.axhline(0.0, color="grey", lw=0.5)
    ax1.set_ylabel("degrees" if recs[0].motion.get("model") == "rotation" else "px")
    ax1.legend(loc="best", fontsize=8)
    ax1.set_title(title or f"camera motion of {len(recs)} photos relative to the reference")
    ax2.plot(xs, [r.motion["shift_px"] for r in recs], ".-", lw=0.8, ms=4,
             label="largest image motion (px)")
    rms = [r.motion["residual_rms_px"] for r in recs]
    ax2.plot(xs, [v if v is not None and math.isfinite(v) else float("nan") for v in rms], ".-",
             lw=0.8, ms=4, label="anchor residual RMS (px)")
    flagged = [(x, r.motion["shift_px"]) for x, r in zip(xs, recs) if r.motion["recalibrate"]]
    if flagged:
        ax2.plot(*zip(*flagged), "x", color="red", ms=8, label="recalibrate")
    ax2.set_yscale("symlog", linthresh=0.05)
    ax2.set_ylabel("px")
    ax2.set_xlabel("time (UTC)" if use_time else "photo")
    ax2.legend(loc="best", fontsize=8)
    if use_time:
        fig.autofmt_xdate()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.stem}.tmp{os.getpid()}{p.suffix}")
    fig.savefig(tmp)
    tmp.replace(p)
    return p


@dataclass
class SeriesResult:
    """Outcome of :func:`stabilise_series`: one record per later photo, the drift warnings."""

    records: list
    drift_warnings: list
    settings: dict

    @property
    def stabilised(self) -> list:
        return [r for r in self.records if r.motion]

    def summary(self) -> dict:
        import numpy as np

        ok = self.stabilised
        rms = [r.motion["residual_rms_px"] for r in ok]
        return {
            "photos": len(self.records), "stabilised": len(ok),
            "failed": {r.photo: r.error for r in self.records if r.error},
            "model": self.settings.get("model"),
            "recalibrate": [r.photo for r in ok if r.motion["recalibrate"]],
            "drift_warnings": list(self.drift_warnings),
            "median_residual_rms_px": float(np.median(rms)) if rms else None,
            "max_shift_px": max((r.motion["shift_px"] for r in ok), default=None),
            "motions": {r.photo: r.motion for r in ok},
        }


def stabilise_series(reference, photos, camera, stable_mask, params=None, dic_params=None,
                     limits=None, timezone: str = "UTC", stabilised_dir=None,
                     progress=None, is_cancelled=None) -> SeriesResult:
    """Camera motion of each later photo relative to ``reference`` (paths of undistorted photos).

    ``stable_mask`` is a mask image path (non-zero = stable) or a bool array; ``camera`` a
    :class:`Camera` (its ``K``), or None for models other than ``rotation``. A photo that cannot
    be stabilised (too few anchors: fog, snow) gets its error in its record and the series
    goes on. Times come from the photos' EXIF (``timezone`` local time); the drift check
    uses the photos that have one. With ``stabilised_dir``, each later photo remapped into the
    reference geometry is written there as ``<name>_stabilised.png``.
    """
    import cv2
    import numpy as np

    from ..errors import CancelledError, DiphormError
    from ..io.images import read_image
    from ._coarse import stabilised_image
    from ._drift import DriftLimits, drift_warnings
    from ._pair import StabiliseParams, stabilise_pair

    sp = params or StabiliseParams()
    ref = read_image(reference, grey=False)
    h, w = ref.shape[:2]
    if camera is not None and (camera.width, camera.height) != (w, h):
        raise InputError(f"the camera is for {camera.width}×{camera.height} px photos, "
                         f"{Path(reference).name} is {w}×{h} px")
    if isinstance(stable_mask, (str, Path)):
        stable_mask = _read_mask(stable_mask, (h, w), "stable mask")
    records = []
    for i, path in enumerate(map(Path, photos)):
        if is_cancelled is not None and is_cancelled():
            raise CancelledError("stabilisation cancelled")
        t = photo_time_utc(path, timezone)
        try:
            later = read_image(path, grey=False)
            if later.shape[:2] != (h, w):
                raise InputError(f"{path.name} is {later.shape[1]}×{later.shape[0]} px, the "
                                 f"reference {w}×{h} px")
            motion = stabilise_pair(ref, later, camera, stable_mask, sp, dic_params)
        except CancelledError:
            raise
        except DiphormError as exc:  # one bad photo does not stop the series
            records.append(MotionRecord(path.name, t, None, error=str(exc)))
        else:
            records.append(MotionRecord(path.name, t, motion.to_dict()))
            if stabilised_dir:
                d = Path(stabilised_dir)
                d.mkdir(parents=True, exist_ok=True)
                out = stabilised_image(later, motion)
                tmp = d / f".{path.stem}_stabilised.tmp.png"
                cv2.imwrite(str(tmp), np.ascontiguousarray(out))
                tmp.replace(d / f"{path.stem}_stabilised.png")
        if progress is not None:
            progress(100.0 * (i + 1) / max(len(photos), 1))
    lim = limits or DriftLimits()
    drift = drift_warnings([(r.time, r.motion) for r in records
                            if r.motion and r.time is not None], lim)
    return SeriesResult(records, drift, {**sp.to_dict(), **lim.to_dict(),
                                         "reference": str(reference)})


def _read_mask(path, shape, what: str):
    from ..io.images import read_image

    if path is None:
        return None
    m = read_image(path, grey=True)
    if m.shape != tuple(shape[:2]):
        raise InputError(f"{what} {path} is {m.shape[1]}×{m.shape[0]} px but the photos are "
                         f"{shape[1]}×{shape[0]} px; draw the mask on the reference")
    return m > 0


def stabilised_match_files(ref_path, later_path, dic_params, stable_mask_path, mask_path=None,
                           camera=None, params=None, progress=None, is_cancelled=None):
    """Correlate two photo files with the camera motion measured on the stable anchors removed.

    The file-level form of :func:`stabilise_pair` + :func:`correlate_stabilised` (what
    ``diphorm dic --stable-mask`` and ``diphorm:imagedisplacement`` run). Returns
    ``(DicResult, CameraMotion)``.

    Raises
    ------
    InputError
        Unreadable photos or masks, sizes that differ, a camera for another photo size, too
        few stable anchors.
    """
    from ..io.images import read_image
    from ._pair import StabiliseParams, correlate_stabilised, stabilise_pair

    sp = params or StabiliseParams()
    ref = read_image(ref_path, grey=False)
    later = read_image(later_path, grey=False)
    if ref.shape[:2] != later.shape[:2]:
        raise InputError(f"images differ in size: {ref_path} is {ref.shape[1]}×{ref.shape[0]} "
                         f"px, {later_path} is {later.shape[1]}×{later.shape[0]} px")
    if camera is not None and (camera.width, camera.height) != (ref.shape[1], ref.shape[0]):
        raise InputError(f"the camera is for {camera.width}×{camera.height} px photos, "
                         f"{Path(ref_path).name} is {ref.shape[1]}×{ref.shape[0]} px")
    stable = _read_mask(stable_mask_path, ref.shape, "stable mask")
    aoi = _read_mask(mask_path, ref.shape, "mask")
    def part(lo, hi):  # anchors 0–30 %, AOI 30–100 % of the progress
        return None if progress is None else (lambda pct: progress(lo + (hi - lo) * pct / 100))

    motion = stabilise_pair(ref, later, camera, stable, sp, dic_params, progress=part(0, 30),
                            is_cancelled=is_cancelled)
    result = correlate_stabilised(ref, later, motion, dic_params, aoi, warp=sp.warp,
                                  progress=part(30, 100), is_cancelled=is_cancelled)
    return result, motion
