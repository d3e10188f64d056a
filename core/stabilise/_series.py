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

__all__ = ["MotionRecord", "photo_time_utc", "plot_motion_series", "write_motion_table"]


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
