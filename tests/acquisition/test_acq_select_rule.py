"""The daily selection rules (quality.select = rating / time / light) on known photo times,
ratings and lighting measures; the site keys that choose them."""

from __future__ import annotations

import datetime as dt
import math
from zoneinfo import ZoneInfo

import pytest
from acq_helpers import write_site

from diphorm.core.errors import ConfigError
from diphorm.core.quality import select_photos
from diphorm.core.quality._select import light_distance, parse_time_of_day
from diphorm.core.site import load_site

ROME = ZoneInfo("Europe/Rome")
OVERCAST = dict(brightness=0.46, contrast=0.137, saturation=0.100, shadow=0.23)
CLEAR_LOW_SUN = dict(brightness=0.487, contrast=0.153, saturation=0.100, shadow=0.27)
CLEAR_NOON = dict(brightness=0.461, contrast=0.164, saturation=0.101, shadow=0.35)


def photo(local, rating, measures=None, cam="c"):
    """A rated photo taken at local time ``local`` ('2023-10-28 10:30')."""
    t = dt.datetime.strptime(local, "%Y-%m-%d %H:%M").replace(tzinfo=ROME)
    name = f"{cam}_{t:%Y%m%d_%H%M}.jpg"
    return dict(camera=cam, name=name, image_id=int(f"{t:%m%d%H%M}"),
                time_utc=t.astimezone(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
                local_day=t.date().isoformat(), rating=rating, reason="ok", path=name,
                measures=measures)


def chosen(photos, **kw):
    sel = select_photos(photos, ROME, min_rating=3, **kw)
    again = select_photos(list(reversed(photos)), ROME, min_rating=3, **kw)
    assert again.to_dict() == sel.to_dict()        # deterministic in any input order
    return [s.image.split("_", 1)[1] for s in sel.selected]


# Day 1: only 11:30 is usable. Day 2: 08:00 is rated 5, 11:30 only 3. Day 3: both rated 3.
# The rating rule takes 08:00 on day 2 (better rating) and then, on the tie of day 3, the time
# closest to the previous selection (08:00 again): the selected time drifts away from 11:30.
DRIFT = [photo("2023-11-05 08:00", 2), photo("2023-11-05 11:30", 5),
         photo("2023-11-06 08:00", 5), photo("2023-11-06 11:30", 3),
         photo("2023-11-07 08:00", 3), photo("2023-11-07 11:30", 3),
         photo("2023-11-07 15:00", 1)]


def test_rating_rule_is_the_old_rule_and_the_default():
    old = ["20231105_1130.jpg", "20231106_0800.jpg", "20231107_0800.jpg"]
    assert chosen(DRIFT) == old
    assert chosen(DRIFT, rule="rating") == old


def test_time_rule_keeps_the_first_selected_time_of_day():
    # no reference and no setting: day 1's photo (11:30) fixes the target; a usable photo at
    # the target beats a better-rated one 3.5 h away
    assert chosen(DRIFT, rule="time") == [
        "20231105_1130.jpg", "20231106_1130.jpg", "20231107_1130.jpg"]


def test_time_rule_target_from_the_setting_overrides_the_reference():
    assert chosen(DRIFT, rule="time", reference_tod={"c": 11 * 3600 + 1800},
                  time_of_day=parse_time_of_day("08:10")) == [
        "20231105_1130.jpg", "20231106_0800.jpg", "20231107_0800.jpg"]
    # the reference photo's time of day (15:00) is the target when nothing is set: day 3's
    # 15:00 is unusable (rating 1), 11:30 is then the closest
    assert chosen(DRIFT, rule="time", reference_tod={"c": 15 * 3600}) == [
        "20231105_1130.jpg", "20231106_1130.jpg", "20231107_1130.jpg"]


def test_time_rule_breaks_an_equal_distance_by_rating_then_the_earlier():
    photos = [photo("2023-11-05 09:00", 4), photo("2023-11-05 11:00", 5),
              photo("2023-11-06 09:00", 4), photo("2023-11-06 11:00", 4)]
    assert chosen(photos, rule="time", time_of_day=parse_time_of_day("10:00")) == [
        "20231105_1100.jpg", "20231106_0900.jpg"]


def test_time_rule_follows_the_local_clock_over_the_dst_change():
    # 29 Oct 2023 CEST → CET: 11:30 local is 09:30 UTC, then 10:30 UTC
    photos = [photo("2023-10-28 11:30", 5), photo("2023-10-29 10:30", 5),
              photo("2023-10-29 11:30", 3), photo("2023-10-29 12:30", 5)]
    assert chosen(photos, rule="time") == ["20231028_1130.jpg", "20231029_1130.jpg"]


def test_light_rule_follows_the_previous_photos_light():
    # overcast day, then a clear day: the low-sun 08:00 photo is closer in light to the
    # overcast one than the clear 11:30 (contrast 0.153 vs 0.164, shadow 0.27 vs 0.35), so it
    # wins although 11:30 is the target time; the next overcast day compares with it
    photos = [photo("2023-11-05 08:00", 5, OVERCAST), photo("2023-11-05 11:30", 5, OVERCAST),
              photo("2023-11-06 08:00", 3, CLEAR_LOW_SUN),
              photo("2023-11-06 11:30", 5, CLEAR_NOON),
              photo("2023-11-07 08:00", 5, CLEAR_NOON),
              photo("2023-11-07 11:30", 5, CLEAR_LOW_SUN)]
    assert chosen(photos, rule="light", time_of_day=parse_time_of_day("11:30")) == [
        "20231105_1130.jpg", "20231106_0800.jpg", "20231107_1130.jpg"]


def test_rating_light_rule_keeps_the_rating_first_and_breaks_ties_by_light():
    # day 2: the better rating wins whatever the light; day 3: a tie of ratings goes to the
    # photo lit like day 2's (11:30 here), not to the time of day of day 2's photo (08:00)
    photos = [photo("2023-11-05 08:00", 5, CLEAR_NOON), photo("2023-11-05 11:30", 5, OVERCAST),
              photo("2023-11-06 08:00", 5, CLEAR_NOON),
              photo("2023-11-06 11:30", 4, OVERCAST),
              photo("2023-11-07 08:00", 4, OVERCAST), photo("2023-11-07 11:30", 4, CLEAR_NOON)]
    assert chosen(photos, rule="rating_light", reference_measures={"c": OVERCAST}) == [
        "20231105_1130.jpg", "20231106_0800.jpg", "20231107_1130.jpg"]
    assert chosen(photos, reference_measures={"c": OVERCAST}) == [       # the rating rule
        "20231105_0800.jpg", "20231106_0800.jpg", "20231107_0800.jpg"]


def test_light_rule_first_day_compares_with_the_reference_photo():
    photos = [photo("2023-11-05 08:00", 5, CLEAR_LOW_SUN), photo("2023-11-05 11:30", 5,
                                                                  CLEAR_NOON)]
    assert chosen(photos, rule="light", reference_measures={"c": CLEAR_NOON}) == [
        "20231105_1130.jpg"]
    assert chosen(photos, rule="light", reference_measures={"c": CLEAR_LOW_SUN}) == [
        "20231105_0800.jpg"]
    # without measures anywhere the target time, then the earlier photo decides
    bare = [dict(p, measures=None) for p in photos]
    assert chosen(bare, rule="light") == ["20231105_0800.jpg"]
    assert chosen(bare, rule="light", time_of_day=parse_time_of_day("12:00")) == [
        "20231105_1130.jpg"]


def test_min_rating_still_filters_and_gaps_stay_gaps():
    photos = [photo("2023-11-05 11:30", 5), photo("2023-11-06 11:30", 2),
              photo("2023-11-06 15:00", 1)]
    for rule in ("rating", "rating_light", "time", "light"):
        sel = select_photos(photos, ROME, min_rating=3, rule=rule)
        assert [s.day for s in sel.selected] == ["2023-11-05"]
        assert [(g.day, g.reasons) for g in sel.gaps] == [("2023-11-06", {"ok": 2})]


def test_per_day_two_ranks_by_the_rule():
    photos = [photo("2023-11-05 08:00", 5), photo("2023-11-05 11:30", 3),
              photo("2023-11-05 15:00", 4)]
    sel = select_photos(photos, ROME, min_rating=3, per_day=2, rule="time",
                        time_of_day=parse_time_of_day("12:00"))
    assert [(s.rank, s.image) for s in sel.selected] == [
        (0, "c_20231105_1130.jpg"), (1, "c_20231105_1500.jpg")]


def test_light_distance():
    assert light_distance(OVERCAST, OVERCAST) == 0.0
    # |ln(0.2/0.1)| for contrast alone + |0.5 - 0.2| for the shadow fraction
    assert light_distance(dict(contrast=0.2, shadow=0.5), dict(contrast=0.1, shadow=0.2)) == (
        pytest.approx(math.log(2) + 0.3, abs=1e-12))
    assert light_distance(None, OVERCAST) == math.inf
    assert light_distance(dict(sharpness=1.0), OVERCAST) == math.inf


def test_bad_rule_and_time_of_day_are_named():
    with pytest.raises(ValueError, match="selection rule 'noon'"):
        select_photos(DRIFT, ROME, rule="noon")
    for bad in ("25:00", "11h30", None):
        with pytest.raises(ValueError, match="time of day"):
            parse_time_of_day(bad)


@pytest.mark.parametrize("extra, key", [
    ('select = "noon"\n', "quality.select"),
    ('time_of_day = "11:30:00"\n', "quality.time_of_day"),
    ("time_of_day = 11.5\n", "quality.time_of_day"),
])
def test_bad_selection_keys(tmp_path, extra, key):
    root = write_site(tmp_path / "s", [], extra="[quality]\n" + extra)
    with pytest.raises(ConfigError, match=key):
        load_site(root)


def test_selection_keys_load(tmp_path):
    root = write_site(tmp_path / "s", [], extra='[quality]\nselect = "time"\n'
                                                'time_of_day = "11:30"\n')
    q = load_site(root).quality
    assert (q["select"], parse_time_of_day(q["time_of_day"])) == ("time", 41400)


def test_select_daily_reads_the_rule_from_the_site(small_site, tmp_path, capsys):
    """ingest → rate → select on the tiny site; then quality.select = "time" with each photo
    time of day as the target: each day takes the usable photo at that time when there is one,
    and only the days whose photo changed are rewritten."""
    import json
    import shutil

    from diphorm.core.cli import main

    site = tmp_path / "site"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns(
        "displacement", "depth", "diphorm.gpkg", "images", "quarantine", "products"))

    def run(*argv):
        assert main([*argv, str(site), "--json", "--quiet"]) == 0
        return json.loads(capsys.readouterr().out)

    run("ingest")
    rated = run("rate")["images"]
    toml = (site / "site.toml").read_text()
    assert "min_rating = 3" in toml
    usable = {}
    for r in rated:
        if r["rating"] >= 1:          # min_rating 1 below: every photo is usable
            local = dt.datetime.strptime(r["time"], "%Y-%m-%dT%H:%M:%SZ").replace(
                tzinfo=dt.timezone.utc).astimezone(ROME)
            usable.setdefault(local.date().isoformat(), {})[f"{local:%H:%M}"] = r["image"]
    times = sorted({t for day in usable.values() for t in day})
    assert len(times) == 2          # the tiny site: two photos a day
    assert any(len(p) == 2 for p in usable.values())   # a day where the target decides
    toml = toml.replace("min_rating = 3", "min_rating = 1")
    (site / "site.toml").write_text(toml)
    before = {x["day"]: x["image"] for x in run("select")["selected"]}
    assert set(before) == set(usable)
    for target in times:
        (site / "site.toml").write_text(toml.replace(
            "min_rating = 1", f'min_rating = 1\nselect = "time"\ntime_of_day = "{target}"'))
        sel = run("select")
        got = {x["day"]: x["image"] for x in sel["selected"]}
        want = {day: photos.get(target, next(iter(photos.values())))
                for day, photos in usable.items()}
        assert got == want
        assert sel["changed_days"] == sum(got[d] != before[d] for d in got)
        before = got
