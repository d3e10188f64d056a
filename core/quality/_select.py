"""Daily selection: the best photo(s) of each camera and local day (paper §2.2).

For every camera and local day (the site's time zone) the photos rated ≥ ``min_rating`` are
ranked by one of four rules (``quality.select``):

``rating`` (default)
    by rating (best first); among equal ratings the one taken at the time of day (local clock)
    closest to the previous selected photo's wins — the paper's rule: the same light from day
    to day — then the earlier one. The first selected day has no previous photo: the target
    time of day is used when known, else the earlier photo wins.
``rating_light``
    by rating (best first); among equal ratings the one whose lighting measures are closest
    to the previous selected photo's (as ``light``), then the one closest to the target time
    of day, then the earlier one.
``time``
    every usable photo counts the same: the one taken closest to a fixed target time of day
    wins, then the better rating, then the earlier one. The target is ``quality.time_of_day``
    ("HH:MM") or the camera's reference photo's time of day, else the first selected photo's.
``light``
    the one whose lighting measures (:data:`LIGHT_MEASURES`, stored with the rating) are
    closest to the previous selected photo's (the first day: the reference photo's) wins,
    then the one closest to the target time of day, then the better rating.

With ``per_day`` > 1 the next best follow; ranks count from 0 (the day's photo). A day with
photos but none usable is a *gap* with the count of its photos' reasons; the sequence
continues on the next usable day.
"""

from __future__ import annotations

import datetime as dt
import math
from collections import Counter
from dataclasses import dataclass, field

__all__ = ["SelectedImage", "Gap", "DailySelection", "select_photos", "select_daily",
           "SELECT_RULES", "LIGHT_MEASURES", "light_distance", "parse_time_of_day"]

#: the daily selection rules (``quality.select``); the first is the default
SELECT_RULES = ("rating", "rating_light", "time", "light")
#: the rating measures compared by the ``light`` rule: relative (log-ratio) for the grey-level
#: statistics, absolute for the shadow fraction
LIGHT_MEASURES = ("brightness", "contrast", "saturation", "shadow")


@dataclass
class SelectedImage:
    camera: str
    day: str
    rank: int
    image: str
    image_id: int
    rating: int
    time_utc: str
    path: str
    reason: str = "ok"

    def to_dict(self) -> dict:
        return dict(camera=self.camera, day=self.day, rank=self.rank, image=self.image,
                    image_id=self.image_id, rating=self.rating, time_utc=self.time_utc,
                    path=self.path, reason=self.reason)


@dataclass
class Gap:
    camera: str
    day: str
    reasons: dict

    def to_dict(self) -> dict:
        return dict(camera=self.camera, day=self.day, reasons=dict(self.reasons))


@dataclass
class DailySelection:
    """``selected`` (ranked photos per camera-day) and ``gaps`` (camera-days without one)."""

    selected: list = field(default_factory=list)
    gaps: list = field(default_factory=list)
    changed_days: int = 0

    def to_dict(self) -> dict:
        return dict(selected=[s.to_dict() for s in self.selected],
                    gaps=[g.to_dict() for g in self.gaps], changed_days=self.changed_days)


def _seconds_of_day(t_utc: str, tz) -> int:
    t = dt.datetime.strptime(t_utc, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=dt.timezone.utc)
    local = t.astimezone(tz)
    return local.hour * 3600 + local.minute * 60 + local.second


def parse_time_of_day(text: str) -> int:
    """``"HH:MM"`` (local clock) → seconds after midnight; ValueError naming the value."""
    try:
        t = dt.datetime.strptime(text, "%H:%M")
    except (TypeError, ValueError):
        raise ValueError(f'time of day {text!r}: expected "HH:MM" (local clock)') from None
    return t.hour * 3600 + t.minute * 60


def light_distance(a: dict | None, b: dict | None) -> float:
    """Lighting difference of two photos' rating measures (0 = the same light).

    Sum over :data:`LIGHT_MEASURES` present in both: ``|ln(a/b)|`` for brightness, contrast and
    saturation (a relative change), ``|a − b|`` for the shadow fraction. ``inf`` when the two
    share no measure (a photo rated without measures loses to one with them).
    """
    if not a or not b:
        return float("inf")
    total, n = 0.0, 0
    for k in LIGHT_MEASURES:
        x, y = a.get(k), b.get(k)
        if not isinstance(x, (int, float)) or not isinstance(y, (int, float)):
            continue
        if k == "shadow":
            total += abs(float(x) - float(y))
        else:
            total += abs(math.log(max(float(x), 1e-6) / max(float(y), 1e-6)))
        n += 1
    return total if n else float("inf")


def select_photos(photos: list[dict], tz, min_rating: int = 2, per_day: int = 1,
                  reference_tod: dict | None = None, quarantined: list[dict] | None = None,
                  rule: str = "rating", time_of_day: int | None = None,
                  reference_measures: dict | None = None) -> DailySelection:
    """Select per camera and local day from rated photos (pure function; no store).

    Parameters
    ----------
    photos : list of dict
        ``camera, name, image_id, time_utc ("YYYY-MM-DDTHH:MM:SSZ"), local_day, rating,
        reason, path`` of every rated photo; ``measures`` (dict) for the ``light`` rule.
    tz : tzinfo
        The site's time zone (time of day for the tie rule).
    min_rating, per_day : int
    reference_tod : dict, optional
        camera → seconds after local midnight of the camera's reference photo.
    quarantined : list of dict, optional
        ``camera, local_day`` of quarantined photos: counted as reason ``quarantined`` in a
        gap.
    rule : str
        ``rating``, ``rating_light``, ``time`` or ``light`` (:data:`SELECT_RULES`; module
        docstring).
    time_of_day : int, optional
        Target time of day (seconds after local midnight) of every camera; overrides
        ``reference_tod``.
    reference_measures : dict, optional
        camera → the reference photo's measures (the ``light`` rule's first day).
    """
    if rule not in SELECT_RULES:
        raise ValueError(f"selection rule {rule!r}: expected one of {', '.join(SELECT_RULES)}")
    reference_tod = reference_tod or {}
    reference_measures = reference_measures or {}
    by_cam: dict = {}
    for p in photos:
        by_cam.setdefault(p["camera"], {}).setdefault(p["local_day"], []).append(p)
    q_count = Counter((q["camera"], q["local_day"]) for q in (quarantined or [])
                      if q.get("local_day"))
    for cam, day in q_count:
        by_cam.setdefault(cam, {}).setdefault(day, [])
    out = DailySelection()
    for cam in sorted(by_cam):
        target = time_of_day if time_of_day is not None else reference_tod.get(cam)
        prev = target                                   # the rating rule's chain
        prev_measures = reference_measures.get(cam)     # the light rule's chain
        for day in sorted(by_cam[cam]):
            day_photos = by_cam[cam][day]
            usable = [p for p in day_photos if p["rating"] >= min_rating]
            if not usable:
                reasons = Counter(p["reason"] for p in day_photos)
                if q_count.get((cam, day)):
                    reasons["quarantined"] += q_count[(cam, day)]
                out.gaps.append(Gap(cam, day, dict(sorted(reasons.items()))))
                continue

            def key(p, prev=prev, target=target, prev_measures=prev_measures):
                tod = _seconds_of_day(p["time_utc"], tz)
                last = (p["time_utc"], p["name"])
                if rule == "rating":
                    return (-p["rating"], abs(tod - prev) if prev is not None else 0) + last
                off = abs(tod - target) if target is not None else 0
                if rule == "time":
                    return (off, -p["rating"]) + last
                light = (light_distance(p.get("measures"), prev_measures)
                         if prev_measures is not None else 0.0)
                if rule == "rating_light":
                    return (-p["rating"], light, off) + last
                return (light, off, -p["rating"]) + last

            ranked = sorted(usable, key=key)[:per_day]
            for rank, p in enumerate(ranked):
                out.selected.append(SelectedImage(
                    camera=cam, day=day, rank=rank, image=p["name"], image_id=p["image_id"],
                    rating=int(p["rating"]), time_utc=p["time_utc"], path=p["path"],
                    reason=p["reason"]))
            prev = _seconds_of_day(ranked[0]["time_utc"], tz)
            if target is None:
                target = prev
            if ranked[0].get("measures"):
                prev_measures = ranked[0]["measures"]
    return out


def select_daily(site, store) -> DailySelection:
    """Select the day's photo(s) of every camera from the stored ratings; store the result.

    Deterministic: the same ratings give the same rows. Only camera-days whose selection or
    gap changed are rewritten (``changed_days``).
    """
    from ..store._acquisition import catalogue, load_selection, rated_images, save_selection

    rows = rated_images(store)
    photos = [dict(camera=r["camera"], name=r["name"], image_id=r["id"],
                   time_utc=r["time_utc"], local_day=r["local_day"], rating=r["rating"],
                   reason=r["rating_reason"], path=r["path"], measures=r["measures"]) for r in rows]
    quarantined = catalogue(store, status="quarantined")
    ref_tod, ref_measures = {}, {}
    for r in rows:
        if r["camera"] not in ref_tod and r["measures"].get("reference") == r["name"]:
            ref_tod[r["camera"]] = _seconds_of_day(r["time_utc"], site.tz)
            ref_measures[r["camera"]] = r["measures"]
    tod = site.quality.get("time_of_day")
    sel = select_photos(photos, site.tz, min_rating=int(site.quality.get("min_rating", 2)),
                        per_day=int(site.quality.get("per_day", 1)), reference_tod=ref_tod,
                        quarantined=quarantined, rule=site.quality.get("select", "rating"),
                        time_of_day=parse_time_of_day(tod) if tod is not None else None,
                        reference_measures=ref_measures)
    old_sel, old_gaps = load_selection(store)
    old = {}
    for s in old_sel:
        old.setdefault((s["camera"], s["day"]), []).append(
            ("s", s["rank"], s["image_id"], s["rating"]))
    for g in old_gaps:
        old[(g["camera"], g["day"])] = [("g", tuple(sorted(g["reasons"].items())))]
    new = {}
    for s in sel.selected:
        new.setdefault((s.camera, s.day), []).append(("s", s.rank, s.image_id, s.rating))
    for g in sel.gaps:
        new[(g.camera, g.day)] = [("g", tuple(sorted(g.reasons.items())))]
    changed = {k for k in new if new[k] != old.get(k)}
    save_selection(store,
                   [dict(camera=s.camera, day=s.day, rank=s.rank, image_id=s.image_id,
                         rating=s.rating) for s in sel.selected if (s.camera, s.day) in changed],
                   [g.to_dict() for g in sel.gaps if (g.camera, g.day) in changed],
                   clear_days=[k for k in old if k not in new])
    sel.changed_days = len(changed) + len([k for k in old if k not in new])
    return sel
