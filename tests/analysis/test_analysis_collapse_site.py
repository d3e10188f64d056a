"""Collapse detection on photos of the synthetic site (its renderer, 320 px): a week of snow
that leaves patches melting over days, fog and haze, clear and overcast light with moving
shadows, and the generated collapse — found on its day and where it happened; the snow week
alone never alarms."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from diphorm.core.analysis import detect_collapses, usable_for_collapse

DAYS = 24
COLLAPSE_DAY = 16.4                    # days after the start 00:00 local (09:36 local)
SNOW = {8: 1.0, 9: 1.0, 10: 0.65, 11: 1.0, 12: 0.65, 13: 0.3}   # cover melts over days


@pytest.fixture(scope="module")
def photos():
    """One undistorted photo a day at 11:30 local, with the generator's truth rating, and the
    true scar (pixels where epoch 1 is more than 0.5 m from epoch 0)."""
    from diphorm.core.synthetic import site_params
    from diphorm.core.synthetic._model import site_model
    from diphorm.core.synthetic._render import Conditions
    from diphorm.core.synthetic._weather import rate

    p = site_params("tiny", days=DAYS, seed=0, collapse_day=COLLAPSE_DAY, width=320)
    scene = site_model(p).scene
    imgs, times, ratings, reasons = [], [], [], []
    for d in range(DAYS):
        day = dt.date.fromisoformat(p.start) + dt.timedelta(days=d)
        t = dt.datetime.combine(day, dt.time(11, 30), p.tz).astimezone(dt.timezone.utc)
        cover = SNOW.get(d, 0.0)
        cond = Conditions(weather="snow" if cover == 1.0 else ("overcast" if d % 3 == 0
                                                               else "clear"),
                          snow_cover=cover, veg_phase=0.5 * d,
                          fog_m={3: 300.0, 14: 1500.0}.get(d))
        img, info = scene.render(t, cond, distorted=False, seed=d, return_info=True)
        ref = scene.reference(scene.epoch_at(p.days_since_t0(t)), False)
        if "moving" not in ref:
            scene.moving_state(ref, 0.0)
        r, why, _ = rate(cond, info, ref["moving"])
        imgs.append(img)
        times.append(t)
        ratings.append(r)
        reasons.append(why)
    e0, e1 = scene.reference(0, False), scene.reference(1, False)
    shape = imgs[0].shape[:2]
    both = e0["hit"] & e1["hit"]
    gap = np.zeros(both.size)
    gap[both] = np.linalg.norm(e1["X"][both] - e0["X"][both], axis=-1)
    return dict(imgs=imgs, times=times, ratings=ratings, reasons=reasons,
                aoi=e0["hit"].reshape(shape), scar=(gap > 0.5).reshape(shape),
                t_collapse=p.collapse_time)


def test_the_generated_scene_is_what_the_test_says(photos):
    # the snow days are rated 1–2 for snow, the collapse exists and is a few % of the photo
    assert [photos["reasons"][d] for d in (8, 9, 11)] == ["snow"] * 3
    assert max(photos["ratings"][d] for d in SNOW) <= 2
    assert 0.005 < photos["scar"].mean() < 0.1


@pytest.mark.parametrize("with_ratings", [True, False])
def test_the_collapse_is_found_on_its_day_where_it_happened(photos, with_ratings):
    kw = dict(ratings=photos["ratings"], reasons=photos["reasons"]) if with_ratings else {}
    events = detect_collapses(photos["imgs"], photos["times"], valid=photos["aoi"], **kw)
    # one event: not the snow week, not the fog, not the light
    assert len(events) == 1, [e.to_dict() for e in events]
    e = events[0]
    tc = photos["t_collapse"]
    first_after = min(t for t in photos["times"] if t >= tc)
    assert e.time_after_utc == first_after           # the first photo after the collapse
    assert e.time_before_utc < tc
    scar = photos["scar"]
    iou = (e.mask & scar).sum() / (e.mask | scar).sum()
    # at the detector's working resolution (the photo's width here) the region follows the
    # scar's outline; 0.3 leaves room for its smoothing and for the scar's dark rim
    assert iou > 0.3, iou


def test_a_snow_week_alone_does_not_alarm_even_unrated(photos):
    # every photo up to the day before the collapse, snow and fog included, without ratings:
    # only the persistence, the settling and the rest of the scene stand between it and an
    # alarm (the melting patches change from day to day)
    n = int(COLLAPSE_DAY)
    assert detect_collapses(photos["imgs"][:n], photos["times"][:n], valid=photos["aoi"]) == []


def test_transient_photos_are_neither_reference_nor_event():
    ok = usable_for_collapse([5, 1, 3, 4, 5, None], ["ok", "snow", "shadow", "ok", "fog",
                                                     None])
    # rated 1; rated 3 for a shadow; a 5 keeps whatever its reason; unknown counts as usable
    assert ok.tolist() == [True, False, False, True, True, True]
    with pytest.raises(ValueError, match="differ in length"):
        usable_for_collapse([5, 5], ["ok"])


def test_bad_parameters_are_named(photos):
    imgs, times = photos["imgs"][:3], photos["times"][:3]
    with pytest.raises(ValueError, match="learn must be ≥ 3"):
        detect_collapses(imgs, times, learn=2)
    with pytest.raises(ValueError, match="max_area_fraction"):
        detect_collapses(imgs, times, min_area_fraction=0.3, max_area_fraction=0.2)
    with pytest.raises(ValueError, match="3 images but 2 times"):
        detect_collapses(imgs, times[:2])
    with pytest.raises(ValueError, match="differ in length"):
        detect_collapses(imgs, times, ratings=[5, 5])
