"""Daily selection, table-driven: ties, gaps, equal ratings, the DST change, two cameras."""

from __future__ import annotations

import datetime as dt
from zoneinfo import ZoneInfo

import pytest

from diphorm.core.quality import select_photos

ROME = ZoneInfo("Europe/Rome")


def photo(cam, local, rating, reason="ok", name=None):
    """A rated photo at local time ``local`` ('2023-10-28 10:30') of camera ``cam``."""
    t = dt.datetime.strptime(local, "%Y-%m-%d %H:%M").replace(tzinfo=ROME)
    utc = t.astimezone(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    name = name or f"{cam}_{t:%Y%m%d_%H%M}.jpg"
    return dict(camera=cam, name=name, image_id=abs(hash(name)) % 10**9, time_utc=utc,
                local_day=t.date().isoformat(), rating=rating, reason=reason, path=name)


CASES = {
    "best rating wins": dict(
        photos=[photo("c", "2023-10-10 07:30", 3), photo("c", "2023-10-10 10:30", 5),
                photo("c", "2023-10-10 13:30", 4)],
        selected=[("c", "2023-10-10", "c_20231010_1030.jpg")], gaps=[]),
    "tie goes to the time of day of the previous selection": dict(
        photos=[photo("c", "2023-10-10 13:30", 5),
                photo("c", "2023-10-11 10:30", 4), photo("c", "2023-10-11 13:00", 4),
                photo("c", "2023-10-11 16:30", 4)],
        selected=[("c", "2023-10-10", "c_20231010_1330.jpg"),
                  ("c", "2023-10-11", "c_20231011_1300.jpg")], gaps=[]),
    "equal ratings and no previous photo: the earlier one": dict(
        photos=[photo("c", "2023-10-10 16:30", 4), photo("c", "2023-10-10 10:30", 4)],
        selected=[("c", "2023-10-10", "c_20231010_1030.jpg")], gaps=[]),
    "a fog week is a run of gaps and the sequence goes on": dict(
        photos=[photo("c", "2023-10-10 10:30", 5)]
        + [photo("c", f"2023-10-{d} {h}", 1, "fog") for d in range(11, 18)
           for h in ("10:30", "13:30")]
        + [photo("c", "2023-10-17 16:30", 1, "darkness"),
           photo("c", "2023-10-18 16:30", 3), photo("c", "2023-10-18 10:30", 3)],
        selected=[("c", "2023-10-10", "c_20231010_1030.jpg"),
                  ("c", "2023-10-18", "c_20231018_1030.jpg")],
        gaps=[("c", f"2023-10-{d}", {"fog": 2}) for d in range(11, 17)]
        + [("c", "2023-10-17", {"darkness": 1, "fog": 2})]),
    "below min_rating is a gap": dict(
        photos=[photo("c", "2023-10-10 10:30", 2, "shadow")], min_rating=3,
        selected=[], gaps=[("c", "2023-10-10", {"shadow": 1})]),
    # 29 Oct 2023: CEST → CET. The same 10:30 on the local clock is 08:30 UTC then 09:30 UTC;
    # the tie rule compares local clock times, so 10:30 stays the choice.
    "the DST change keeps the local time of day": dict(
        photos=[photo("c", "2023-10-28 10:30", 5),
                photo("c", "2023-10-29 09:30", 5), photo("c", "2023-10-29 10:30", 5),
                photo("c", "2023-10-29 11:30", 5)],
        selected=[("c", "2023-10-28", "c_20231028_1030.jpg"),
                  ("c", "2023-10-29", "c_20231029_1030.jpg")], gaps=[]),
    "local day, not UTC day: 00:30 local is the previous UTC day": dict(
        photos=[photo("c", "2023-10-10 00:30", 4), photo("c", "2023-10-09 23:30", 4)],
        selected=[("c", "2023-10-09", "c_20231009_2330.jpg"),
                  ("c", "2023-10-10", "c_20231010_0030.jpg")], gaps=[]),
    "two cameras are independent": dict(
        photos=[photo("a", "2023-10-10 10:30", 5), photo("b", "2023-10-10 10:30", 1, "glare"),
                photo("b", "2023-10-10 16:30", 1, "glare"), photo("a", "2023-10-11 10:30", 1,
                                                                   "rain"),
                photo("b", "2023-10-11 13:30", 4)],
        selected=[("a", "2023-10-10", "a_20231010_1030.jpg"),
                  ("b", "2023-10-11", "b_20231011_1330.jpg")],
        gaps=[("a", "2023-10-11", {"rain": 1}), ("b", "2023-10-10", {"glare": 2})]),
    "per_day 2 keeps the two best, ranked": dict(
        photos=[photo("c", "2023-10-10 07:30", 3), photo("c", "2023-10-10 10:30", 5),
                photo("c", "2023-10-10 13:30", 4), photo("c", "2023-10-10 16:30", 4)],
        per_day=2,
        selected=[("c", "2023-10-10", "c_20231010_1030.jpg"),
                  ("c", "2023-10-10", "c_20231010_1330.jpg")], gaps=[]),
}


@pytest.mark.parametrize("case", list(CASES), ids=list(CASES))
def test_selection(case):
    c = CASES[case]
    sel = select_photos(c["photos"], ROME, min_rating=c.get("min_rating", 2),
                        per_day=c.get("per_day", 1))
    assert [(s.camera, s.day, s.image) for s in sel.selected] == c["selected"]
    assert [(g.camera, g.day, g.reasons) for g in sel.gaps] == c["gaps"]
    assert [s.rank for s in sel.selected] == (
        [1, 2] if c.get("per_day") == 2 else [1] * len(c["selected"]))
    # deterministic: the same input in another order gives the same rows
    again = select_photos(list(reversed(c["photos"])), ROME,
                          min_rating=c.get("min_rating", 2), per_day=c.get("per_day", 1))
    assert again.to_dict() == sel.to_dict()


def test_quarantined_photos_count_in_a_gap():
    sel = select_photos([photo("c", "2023-10-10 10:30", 1, "fog")], ROME,
                        quarantined=[dict(camera="c", local_day="2023-10-10"),
                                     dict(camera="c", local_day="2023-10-11")])
    assert [(g.day, g.reasons) for g in sel.gaps] == [
        ("2023-10-10", {"fog": 1, "quarantined": 1}), ("2023-10-11", {"quarantined": 1})]
