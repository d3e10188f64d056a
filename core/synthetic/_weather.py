"""The weather and disturbance schedule of a time-lapse, and the truth label of each photo.

Ratings follow the paper's 1–5 scale (§2.2, §3.3; its Fig. 4 and Fig. 5): 1 = unusable
(rain, snow cover, fog, strong glare, darkness, an object in front of the lens), 2–5 = usable,
graded down by cast shadows (large shadows on the landslide 2, slight shadows 3), by haze
(light fog 3, thin haze 4), by a weak glare or a dim twilight (4: the auto-exposure lifts
it, only the noise grows) and by patchy melting snow (2). 5 is good (overcast light without
other trouble is good: no shadows). The reason is the disturbance that sets the rating
(``ok`` when none).
"""

from __future__ import annotations

import numpy as np

__all__ = ["schedule", "rate"]

#: Order used to break ties between disturbances of equal rating.
REASONS = ("obstruction", "darkness", "fog", "snow", "rain", "glare", "shadow", "haze", "ok")


def schedule(params) -> list[dict]:
    """One dict per photo: ``time`` (UTC), ``name`` and the :class:`Conditions` keywords.

    Weather is a per-day Markov chain (clear, overcast, rain, snow) with morning fog; snow
    cover melts over days; obstructions are rare; every photo has a small camera shake and
    about one in eight a larger one (0.5–3 px). The first photo of the first day taken at
    10:00 or later is clear and steady: it is the photo of the GCPs (``gcp_photo``).
    """
    rng = np.random.default_rng([params.seed, 4])
    times = params.photo_times()
    states = ("clear", "overcast", "rain", "snow")
    trans = {"clear": (0.70, 0.18, 0.09, 0.03), "overcast": (0.40, 0.35, 0.17, 0.08),
             "rain": (0.35, 0.35, 0.25, 0.05), "snow": (0.45, 0.35, 0.05, 0.15)}
    day_weather = ["clear"]
    for _ in range(1, params.days):
        day_weather.append(str(rng.choice(states, p=trans[day_weather[-1]])))
    snow = []
    cover = 0.0
    for w in day_weather:
        cover = 1.0 if w == "snow" else max(0.0, cover - 0.35)
        snow.append(cover)
    fog_days = rng.random(params.days) < 0.3
    f_px = params.focal_px
    out = []
    veg_phase = 0.0
    tz = params.tz
    day0 = [i for i, t in enumerate(times[:len(params.times)]) if t.astimezone(tz).hour >= 10]
    gcp_index = day0[0] if day0 else 0
    for i, t in enumerate(times):
        local = t.astimezone(tz)
        day = (local.date() - times[0].astimezone(tz).date()).days
        w = day_weather[day]
        fog = None
        if fog_days[day] and local.hour < 12 and w in ("clear", "overcast"):
            fog = float(rng.choice([150.0, 300.0, 600.0, 1800.0]))
        elif w == "rain" and rng.random() < 0.5:
            fog = 2500.0
        veg_phase += rng.normal(0.0, 0.6)
        big = rng.random() < 0.125
        amp_px = rng.uniform(0.5, 3.0) if big else abs(rng.normal(0.0, 0.12))
        ang = rng.uniform(0, 2 * np.pi)
        roll = rng.normal(0.0, 0.3 * amp_px / (0.5 * params.width))
        # a pan/tilt of amp_px pixels at the image centre = a rotation of amp_px / f radians
        shake = (float(-np.sin(ang) * amp_px / f_px), float(np.cos(ang) * amp_px / f_px),
                 float(roll))
        obstruction = int(rng.integers(1, 1 << 30)) if rng.random() < 0.025 else None
        cond = dict(weather="overcast" if w == "snow" and snow[day] < 1 else w, fog_m=fog,
                    rain=float(rng.uniform(0.4, 1.0)) if w == "rain" else 0.0,
                    snow_cover=snow[day], obstruction=obstruction, shake=shake,
                    veg_phase=float(veg_phase))
        if i == gcp_index:
            cond.update(weather="clear", fog_m=None, rain=0.0, snow_cover=0.0, obstruction=None,
                        shake=(0.0, 0.0, 0.0))
            amp_px = 0.0
        name = f"{params.camera_label.upper()}_{local:%Y%m%d_%H%M%S}.jpg"
        out.append(dict(time=t, name=name, cond=cond, shake_px=float(amp_px),
                        gcp_photo=i == gcp_index))
    return out


def rate(cond: dict, info: dict, moving: np.ndarray) -> tuple[int, str, dict]:
    """Truth rating (1–5) and reason of a rendered photo.

    Parameters
    ----------
    cond : dict
        The photo's conditions.
    info : dict
        What the renderer measured (sun elevation, daylight factor, glare, cast-shadow
        fraction per pixel).
    moving : ndarray of bool
        Hit pixels on the landslide (where the shadow fraction is measured).
    """
    scores = {}
    day = info["day"]
    if day < 0.05:
        scores["darkness"] = 1
    elif day < 0.35:
        # twilight: the auto-exposure lifts it, only the noise grows
        scores["darkness"] = 4
    if cond.get("obstruction") is not None:
        scores["obstruction"] = 1
    fog = cond.get("fog_m")
    if fog:
        # visibility against the ~350 m camera-to-slope range: < 400 m hides the slope
        if fog < 400:
            scores["fog"] = 1
        else:
            scores["haze"] = 3 if fog < 1000 else 4
    if cond.get("rain", 0) > 0:
        scores["rain"] = 1
    snow = cond.get("snow_cover", 0.0)
    if snow >= 0.6:
        scores["snow"] = 1
    elif snow > 0.0:
        scores["snow"] = 2
    if info.get("glare", 0.0) > 0.25:
        scores["glare"] = 1
    elif info.get("glare", 0.0) > 0.08:
        scores["glare"] = 4
    frac = 0.0
    if cond.get("weather") == "clear" and info["sun_el"] > 0 and moving.any():
        shaded = (info["shadow"] > 0.5) | (info["ndots"] < 0.03)
        frac = float(np.mean(shaded[moving]))
        if 0.3 <= frac <= 0.7:
            scores["shadow"] = 2
        elif 0.1 < frac < 0.9:
            scores["shadow"] = 3
    extra = {"shadow_fraction": round(frac, 3)}
    if not scores:
        return 5, "ok", extra
    worst = min(scores.values())
    reason = next(r for r in REASONS if scores.get(r) == worst)
    return worst, reason, extra
