"""The camera motion of a site's record, from the store (``diphorm stabilise SITE``).

The run measures the camera motion of every pair on the stable anchors (issue 9's models) and
keeps it in the store (``camera_motion``). Here it becomes one series per camera: each selected
photo's motion relative to the record's first photo — the pair's own motion where the run
computed that pair (pairing ``reference``), else the photo-to-photo motions added up (small
rotations add; the image-centre motion of the other models too). Drift warnings as in the run.
"""

from __future__ import annotations

import datetime as dt

from ..errors import InputError

__all__ = ["site_motion_series"]

_ANGLES = ("rx_deg", "ry_deg", "rz_deg")


def _parse(t: str) -> dt.datetime:
    return dt.datetime.fromisoformat(t.replace("Z", "+00:00"))


def site_motion_series(site, store, camera: str):
    """``(records, drift_warnings)`` of one camera: :class:`MotionRecord` per later photo."""
    from ..stabilise import DriftLimits, drift_warnings
    from ..stabilise._series import MotionRecord
    from ..store import _monitoring as ms

    rows = ms.pair_motions(store, camera)
    if not rows:
        raise InputError(f"the store of {site.root} holds no camera motion of {camera}: run "
                         "`diphorm run` first (it measures the motion of every pair)")
    step = {(r["ref_image"], r["later_image"]): r for r in rows}
    order = []
    seen = set()
    for r in sorted(rows, key=lambda r: r["later_time_utc"]):
        for name in (r["ref_image"], r["later_image"]):
            if name not in seen:
                seen.add(name)
                order.append(name)
    times = {r["later_image"]: _parse(r["later_time_utc"]) for r in rows}
    first = order[0]
    records, total, prev = [], None, first
    for name in order[1:]:
        direct = step.get((first, name))
        chain = step.get((prev, name))
        m = direct or chain
        if m is None:
            records.append(MotionRecord(photo=name, time=times.get(name), motion=None,
                                        error="no pair with the previous photo in the store"))
            total = None
            prev = name
            continue
        p = dict(m["params"] or {})
        if m["model"] == "rotation":
            if direct is None:
                base = total if total is not None else dict.fromkeys(_ANGLES, 0.0)
                p = {k: base.get(k, 0.0) + float(p.get(k) or 0.0) for k in _ANGLES}
            total = {k: float(p.get(k) or 0.0) for k in _ANGLES}
        # the step's own fit quality (anchors, residual), whatever the reference
        motion = {"model": m["model"], "params": p, "shift_px": m.get("shift_px"),
                  "n_used": m.get("n_used"), "n_rejected": m.get("n_rejected"),
                  "residual_rms_px": m.get("residual_rms_px"),
                  "du_centre_px": p.get("tx_px"), "dv_centre_px": p.get("ty_px"),
                  "warnings": list(m.get("warnings") or []),
                  "recalibrate": bool(m.get("recalibrate"))}
        records.append(MotionRecord(photo=name, time=times.get(name), motion=motion,
                                    extra={"relative_to": first,
                                           "from_pair": "direct" if direct else "chained"}))
        prev = name
    series = [(r.time, r.motion) for r in records if r.motion and r.time
              and r.motion["model"] == "rotation"]
    warnings = drift_warnings(series, DriftLimits.from_site(site.stabilise)) \
        if len(series) >= 4 else []
    return records, warnings
