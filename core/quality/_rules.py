"""The default rating: explainable rules on the measures, every threshold a setting.

The rules follow the paper's scale (§2.2, §3.3, its Fig. 4 and 5). A photo is **unusable (1)**
when one of these holds, checked in this order (the first gives the reason):

==============  ===========================================================================
reason          rule (default thresholds; ``[quality.rules]`` in site.toml overrides them)
==============  ===========================================================================
darkness        ``brightness < dark_brightness_max`` (0.43): auto-exposure could not lift it
obstruction     ``obstruction ≥ obstruction_min`` (0.03): blocks that lost their texture and
                darkened against the reference
rain            ``streaks ≥ rain_streaks_min`` (0.10): thin near-vertical lines
fog             ``haze ≥ fog_haze_min`` (0.90) and ``saturation_ratio < fog_saturation_max``
                (0.30): grey airlight over everything
glare           ``haze ≥ glare_haze_min`` (0.71) and ``saturation_ratio ≥
                glare_saturation_min`` (0.66): a veil of light that keeps the colours
snow            ``saturation_ratio < snow_saturation_max`` (0.75) and ``haze_spread ≥
                snow_spread_min`` (0.40): colours gone but patchy (snow on the slopes)
(any)           ``ncc_share < ncc_share_min`` (0.30): too few patches correlate with the
                reference; the reason is the rule above whose measure came closest
==============  ===========================================================================

Otherwise the photo is **usable (2–5)**, graded down by (the lowest wins, ties by this order):

* shadow: ``shadow ≥ shadow_large_min`` (0.36) → 2; ``≥ shadow_slight_min`` (0.30) → 3;
* haze: ``haze ≥ haze_strong_min`` (0.80) → 3; ``≥ haze_light_min`` (0.72) → 4;
* blur (softness against the reference): ``sharpness_ratio < blur_strong_max`` (0.75) → 3;
  ``< blur_light_max`` (0.88) → 4;
* glare (weak): ``haze ≥ glare_weak_haze_min`` (0.68) and ``saturation_ratio ≥
  glare_saturation_min`` → 4;

and 5 (``ok``) when nothing applies. A measure that is NaN (no reference photo yet, a grey
camera without saturation) never triggers its rule.

The defaults were calibrated on a synthetic site (``diphorm sample --size small --seed 1``,
120 photos) by reading the measures per label, with the margins on both sides of each
threshold as wide as the data allowed; they were checked on another seed and on real
photographs degraded by fog, darkness, blur and glare models (tests/quality).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import ConfigError

__all__ = ["Rules", "rate_measures", "explain"]


@dataclass(frozen=True)
class Rules:
    """Thresholds of the rating rules (names as in ``[quality.rules]``)."""

    dark_brightness_max: float = 0.43
    obstruction_min: float = 0.03
    rain_streaks_min: float = 0.10
    fog_haze_min: float = 0.90
    fog_saturation_max: float = 0.30
    glare_haze_min: float = 0.71
    glare_saturation_min: float = 0.66
    snow_saturation_max: float = 0.75
    snow_spread_min: float = 0.40
    ncc_share_min: float = 0.30
    shadow_large_min: float = 0.36
    shadow_slight_min: float = 0.30
    haze_strong_min: float = 0.80
    haze_light_min: float = 0.72
    blur_strong_max: float = 0.75
    blur_light_max: float = 0.88
    glare_weak_haze_min: float = 0.68
    #: the first photo rated at least this without a reference becomes the reference
    clear_min_rating: int = 5

    @classmethod
    def from_site(cls, site) -> Rules:
        given = site.quality.get("rules") or {}
        names = {f.name for f in fields(cls)}
        for k in given:
            if k not in names:
                raise ConfigError(f"{site.file}: key 'quality.rules.{k}': unknown threshold "
                                  f"(known: {', '.join(sorted(names))})")
        return replace(cls(), **{k: (int(v) if k == "clear_min_rating" else float(v))
                                 for k, v in given.items()})


def _v(m: dict, key: str) -> float:
    v = m.get(key)
    return float("nan") if v is None else float(v)


def _ge(x: float, t: float) -> bool:
    return not math.isnan(x) and x >= t


def _lt(x: float, t: float) -> bool:
    return not math.isnan(x) and x < t


def _unusable_tests(m: dict, r: Rules):
    """(reason, triggered, closeness) of each unusable rule, in order."""
    b, ob, st = _v(m, "brightness"), _v(m, "obstruction"), _v(m, "streaks")
    hz, sr, sp = _v(m, "haze"), _v(m, "saturation_ratio"), _v(m, "haze_spread")

    def close(x, t, above=True):
        if math.isnan(x) or t == 0:
            return 0.0
        return x / t if above else t / max(x, 1e-6)

    return (
        ("darkness", _lt(b, r.dark_brightness_max), close(b, r.dark_brightness_max, False)),
        ("obstruction", _ge(ob, r.obstruction_min), close(ob, r.obstruction_min)),
        ("rain", _ge(st, r.rain_streaks_min), close(st, r.rain_streaks_min)),
        ("fog", _ge(hz, r.fog_haze_min) and _lt(sr, r.fog_saturation_max),
         min(close(hz, r.fog_haze_min), close(sr, r.fog_saturation_max, False))),
        ("glare", _ge(hz, r.glare_haze_min) and _ge(sr, r.glare_saturation_min),
         min(close(hz, r.glare_haze_min), close(sr, r.glare_saturation_min))),
        ("snow", _lt(sr, r.snow_saturation_max) and _ge(sp, r.snow_spread_min),
         min(close(sr, r.snow_saturation_max, False), close(sp, r.snow_spread_min))),
    )


def explain(m: dict, rules: Rules | None = None) -> tuple[int, str, str]:
    """``(rating, reason, why)``: the rating, its reason and the rule that set it."""
    r = rules or Rules()
    tests = _unusable_tests(m, r)
    for reason, hit, _ in tests:
        if hit:
            return 1, reason, f"{reason} rule"
    ncc = _v(m, "ncc_share")
    if _lt(ncc, r.ncc_share_min):
        reason = max(tests, key=lambda t: t[2])[0]
        return 1, reason, f"ncc_share {ncc:.2f} < {r.ncc_share_min}; closest rule: {reason}"
    grades = []
    sh, hz, sh_r = _v(m, "shadow"), _v(m, "haze"), _v(m, "sharpness_ratio")
    sr = _v(m, "saturation_ratio")
    if _ge(sh, r.shadow_large_min):
        grades.append((2, "shadow", f"shadow {sh:.2f} ≥ {r.shadow_large_min}"))
    elif _ge(sh, r.shadow_slight_min):
        grades.append((3, "shadow", f"shadow {sh:.2f} ≥ {r.shadow_slight_min}"))
    if _ge(hz, r.haze_strong_min):
        grades.append((3, "haze", f"haze {hz:.2f} ≥ {r.haze_strong_min}"))
    elif _ge(hz, r.haze_light_min):
        grades.append((4, "haze", f"haze {hz:.2f} ≥ {r.haze_light_min}"))
    if _lt(sh_r, r.blur_strong_max):
        grades.append((3, "blur", f"sharpness_ratio {sh_r:.2f} < {r.blur_strong_max}"))
    elif _lt(sh_r, r.blur_light_max):
        grades.append((4, "blur", f"sharpness_ratio {sh_r:.2f} < {r.blur_light_max}"))
    if _ge(hz, r.glare_weak_haze_min) and _ge(sr, r.glare_saturation_min):
        grades.append((4, "glare", f"haze {hz:.2f} with saturation kept"))
    if not grades:
        return 5, "ok", "no rule applies"
    rating, reason, why = min(grades, key=lambda g: g[0])
    return rating, reason, why


def rate_measures(m: dict, rules: Rules | None = None) -> tuple[int, str]:
    """``(rating 1–5, reason)`` of a photo from its measures (see the module docstring)."""
    rating, reason, _ = explain(m, rules)
    return rating, reason
