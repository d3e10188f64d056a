"""Daily selection: the best photo(s) of each camera and local day (paper §2.2).

For every camera and local day (the site's time zone) the photos rated ≥ ``min_rating`` are
ranked by rating (best first); among equal ratings the one taken at the time of day (local
clock) closest to the previous selected photo's wins — the paper's rule: the same light from
day to day — then the earlier one. The first selected day has no previous photo: the camera's
reference time of day (``reference_tod``) is used when given, else the earlier photo wins. With
``per_day`` > 1 the next best follow (ranks 2, 3…). A day with photos but none usable is a
*gap* with the count of its photos' reasons; the sequence continues on the next usable day.
"""

from __future__ import annotations

import datetime as dt
from collections import Counter
from dataclasses import dataclass, field

__all__ = ["SelectedImage", "Gap", "DailySelection", "select_photos", "select_daily"]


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


def select_photos(photos: list[dict], tz, min_rating: int = 2, per_day: int = 1,
                  reference_tod: dict | None = None, quarantined: list[dict] | None = None
                  ) -> DailySelection:
    """Select per camera and local day from rated photos (pure function; no store).

    Parameters
    ----------
    photos : list of dict
        ``camera, name, image_id, time_utc ("YYYY-MM-DDTHH:MM:SSZ"), local_day, rating,
        reason, path`` of every rated photo.
    tz : tzinfo
        The site's time zone (time of day for the tie rule).
    min_rating, per_day : int
    reference_tod : dict, optional
        camera → seconds after local midnight of the camera's reference photo.
    quarantined : list of dict, optional
        ``camera, local_day`` of quarantined photos: counted as reason ``quarantined`` in a
        gap.
    """
    reference_tod = reference_tod or {}
    by_cam: dict = {}
    for p in photos:
        by_cam.setdefault(p["camera"], {}).setdefault(p["local_day"], []).append(p)
    q_count = Counter((q["camera"], q["local_day"]) for q in (quarantined or [])
                      if q.get("local_day"))
    for cam, day in q_count:
        by_cam.setdefault(cam, {}).setdefault(day, [])
    out = DailySelection()
    for cam in sorted(by_cam):
        prev = reference_tod.get(cam)
        for day in sorted(by_cam[cam]):
            day_photos = by_cam[cam][day]
            usable = [p for p in day_photos if p["rating"] >= min_rating]
            if not usable:
                reasons = Counter(p["reason"] for p in day_photos)
                if q_count.get((cam, day)):
                    reasons["quarantined"] += q_count[(cam, day)]
                out.gaps.append(Gap(cam, day, dict(sorted(reasons.items()))))
                continue

            def key(p, prev=prev):
                tod = _seconds_of_day(p["time_utc"], tz)
                return (-p["rating"], abs(tod - prev) if prev is not None else 0,
                        p["time_utc"], p["name"])

            ranked = sorted(usable, key=key)[:per_day]
            for rank, p in enumerate(ranked, start=1):
                out.selected.append(SelectedImage(
                    camera=cam, day=day, rank=rank, image=p["name"], image_id=p["image_id"],
                    rating=int(p["rating"]), time_utc=p["time_utc"], path=p["path"],
                    reason=p["reason"]))
            prev = _seconds_of_day(ranked[0]["time_utc"], tz)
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
                   reason=r["rating_reason"], path=r["path"]) for r in rows]
    quarantined = catalogue(store, status="quarantined")
    ref_tod = {}
    for r in rows:
        if r["camera"] not in ref_tod and r["measures"].get("reference") == r["name"]:
            ref_tod[r["camera"]] = _seconds_of_day(r["time_utc"], site.tz)
    sel = select_photos(photos, site.tz, min_rating=int(site.quality.get("min_rating", 2)),
                        per_day=int(site.quality.get("per_day", 1)), reference_tod=ref_tod,
                        quarantined=quarantined)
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
