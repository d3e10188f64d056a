"""The default rating: explainable rules on the measures, every threshold a setting.

The rules follow the paper's scale (§2.2, §3.3, its Fig. 4 and 5). They compare the photo
with the camera's reference photo wherever they can (ratios and excesses), so that they judge
a change of the scene's look rather than the look of one scene. A photo is **unusable (1)**
when one of these holds, checked in this order (the first gives the reason):

==============  ===========================================================================
reason          rule (default thresholds; ``[quality.rules]`` in site.toml overrides them)
==============  ===========================================================================
darkness        ``brightness < dark_brightness_max`` (0.43) and, once the reference is known,
                ``brightness < dark_ratio_max`` (0.95) × its brightness: auto-exposure
                could not lift it
obstruction     ``obstruction ≥ obstruction_min`` (0.03): blocks that lost their texture and
                darkened against the reference
rain            ``streaks_ratio ≥ rain_streaks_min`` (1.4): thin near-vertical lines
fog             ``haze_excess ≥ fog_excess_min`` (0.76) and ``saturation_ratio <
                fog_saturation_max`` (0.30) or ``contrast_ratio < fog_contrast_max`` (0.35):
                grey airlight over everything
glare           ``haze_excess ≥ glare_excess_min`` (0.15), the colours kept
                (``saturation_ratio ≥ glare_saturation_min``, 0.66; a grey camera:
                ``spread_ratio ≥ glare_spread_min``, 0.8, the veil is uneven) and ``glare_clip
                ≥ glare_clip_min`` (0.003): a veil of light with the sun blown out
snow            ``saturation_ratio < snow_saturation_max`` (0.75) and ``spread_ratio ≥
                snow_spread_min`` (0.78): colours gone but patchy (snow on the slopes)
rain            ``sharpness_ratio < rain_sharpness_max`` (0.68), ``haze_excess ≥
                rain_excess_min`` (0.35), ``spread_ratio < rain_spread_max`` (0.68) and
                ``streaks_ratio ≥ rain_faint_streaks_min`` (0.7): softened behind an even
                veil, with streaks too faint for the first rain rule (a defocus wipes the
                fine lines out and is only graded down as ``blur``)
(any)           ``ncc_share < ncc_share_min`` (0.30): too few patches correlate with the
                reference; the reason is the rule above whose measure came closest
==============  ===========================================================================

Otherwise the photo is **usable (2–5)**, graded down by (the lowest wins; at an equal rating
the first of this list names the reason):

* shadow: ``shadow ≥ shadow_large_min`` (0.36) → 2; ``≥ shadow_slight_min`` (0.30) → 3;
* blur (softness against the reference): ``sharpness_ratio < blur_severe_max`` (0.45) → 2;
  ``< blur_strong_max`` (0.75) → 3; ``< blur_light_max`` (0.88) → 4 (named before haze: a
  defocus also lifts the dark channel of a fine texture);
* haze: ``haze_excess ≥ haze_strong_min`` (0.55) → 3; ``≥ haze_light_min`` (0.25) → 4;
* glare (weak): ``haze_excess ≥ glare_weak_min`` (0.08) with the colours kept → 4;

and 5 (``ok``) when nothing applies. A measure that is NaN (no reference photo yet, a grey
camera without saturation) never triggers its rule. Before the camera has a reference, a
photo is *clear* (and becomes the reference) when no rule applies and ``haze <
clear_haze_max`` (0.72, the one absolute haze threshold).

The defaults were calibrated on two synthetic sites (``diphorm sample --size small --seed 1``
and ``--seed 2``, 120 photos each) by reading the measures per label, with the margins on both
sides of each threshold as wide as the data allowed; they were checked on a third seed (4) and
on real photographs degraded by fog, darkness, blur and glare models (tests/quality).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import ConfigError

__all__ = ["Rules", "rate_measures", "explain", "is_clear"]


@dataclass(frozen=True)
class Rules:
    """Thresholds of the rating rules (names as in ``[quality.rules]``)."""

    dark_brightness_max: float = 0.43
    dark_ratio_max: float = 0.95
    obstruction_min: float = 0.03
    rain_streaks_min: float = 1.4
    fog_excess_min: float = 0.76
    fog_saturation_max: float = 0.30
    fog_contrast_max: float = 0.35
    glare_excess_min: float = 0.15
    glare_saturation_min: float = 0.66
    glare_spread_min: float = 0.8
    glare_clip_min: float = 0.003
    snow_saturation_max: float = 0.75
    snow_spread_min: float = 0.78
    rain_sharpness_max: float = 0.68
    rain_excess_min: float = 0.35
    rain_spread_max: float = 0.68
    rain_faint_streaks_min: float = 0.7
    ncc_share_min: float = 0.30
    shadow_large_min: float = 0.36
    shadow_slight_min: float = 0.30
    haze_strong_min: float = 0.55
    haze_light_min: float = 0.25
    blur_severe_max: float = 0.45
    blur_strong_max: float = 0.75
    blur_light_max: float = 0.88
    glare_weak_min: float = 0.08
    clear_haze_max: float = 0.72

    @classmethod
    def from_site(cls, site) -> Rules:
        given = site.quality.get("rules") or {}
        names = {f.name for f in fields(cls)}
        for k in given:
            if k not in names:
                raise ConfigError(f"{site.file}: key 'quality.rules.{k}': unknown threshold "
                                  f"(known: {', '.join(sorted(names))})")
        return replace(cls(), **{k: float(v) for k, v in given.items()})


def _v(m: dict, key: str) -> float:
    v = m.get(key)
    return float("nan") if v is None else float(v)


def _ge(x: float, t: float) -> bool:
    return not math.isnan(x) and x >= t


def _lt(x: float, t: float) -> bool:
    return not math.isnan(x) and x < t


def _unusable_tests(m: dict, r: Rules):
    """(reason, triggered, closeness) of each unusable rule, in order."""
    b, ob, st = _v(m, "brightness"), _v(m, "obstruction"), _v(m, "streaks_ratio")
    hx, sr, sp = _v(m, "haze_excess"), _v(m, "saturation_ratio"), _v(m, "spread_ratio")
    gc, shr = _v(m, "glare_clip"), _v(m, "sharpness_ratio")
    cr, ref_b = _v(m, "contrast_ratio"), _v(m, "reference_brightness")
    dark = _lt(b, r.dark_brightness_max) and (math.isnan(ref_b)
                                                or _lt(b, r.dark_ratio_max * ref_b))
    kept = _colours_kept(m, r)

    def close(x, t, above=True):
        if math.isnan(x) or t == 0:
            return 0.0
        return x / t if above else t / max(x, 1e-6)

    return (
        ("darkness", dark, close(b, r.dark_brightness_max, False)),
        ("obstruction", _ge(ob, r.obstruction_min), close(ob, r.obstruction_min)),
        ("rain", _ge(st, r.rain_streaks_min), close(st, r.rain_streaks_min)),
        ("fog", _ge(hx, r.fog_excess_min) and (_lt(sr, r.fog_saturation_max)
                                               or _lt(cr, r.fog_contrast_max)),
         min(close(hx, r.fog_excess_min), max(close(sr, r.fog_saturation_max, False),
                                              close(cr, r.fog_contrast_max, False)))),
        ("glare", _ge(hx, r.glare_excess_min) and kept and _ge(gc, r.glare_clip_min),
         min(close(hx, r.glare_excess_min), close(gc, r.glare_clip_min))),
        ("snow", _lt(sr, r.snow_saturation_max) and _ge(sp, r.snow_spread_min),
         min(close(sr, r.snow_saturation_max, False), close(sp, r.snow_spread_min))),
        ("rain", _lt(shr, r.rain_sharpness_max) and _ge(hx, r.rain_excess_min)
         and _lt(sp, r.rain_spread_max) and _ge(st, r.rain_faint_streaks_min),
         min(close(shr, r.rain_sharpness_max, False), close(hx, r.rain_excess_min),
             close(sp, r.rain_spread_max, False))),
    )


def _colours_kept(m: dict, r: Rules) -> bool:
    sr = _v(m, "saturation_ratio")
    if math.isnan(sr):      # a grey camera: an uneven veil instead
        return _ge(_v(m, "spread_ratio"), r.glare_spread_min)
    return sr >= r.glare_saturation_min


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
    sh, hz, sh_r = _v(m, "shadow"), _v(m, "haze_excess"), _v(m, "sharpness_ratio")
    if _ge(sh, r.shadow_large_min):
        grades.append((2, "shadow", f"shadow {sh:.2f} ≥ {r.shadow_large_min}"))
    elif _ge(sh, r.shadow_slight_min):
        grades.append((3, "shadow", f"shadow {sh:.2f} ≥ {r.shadow_slight_min}"))
    if _lt(sh_r, r.blur_severe_max):
        grades.append((2, "blur", f"sharpness_ratio {sh_r:.2f} < {r.blur_severe_max}"))
    elif _lt(sh_r, r.blur_strong_max):
        grades.append((3, "blur", f"sharpness_ratio {sh_r:.2f} < {r.blur_strong_max}"))
    elif _lt(sh_r, r.blur_light_max):
        grades.append((4, "blur", f"sharpness_ratio {sh_r:.2f} < {r.blur_light_max}"))
    if _ge(hz, r.haze_strong_min):
        grades.append((3, "haze", f"haze_excess {hz:.2f} ≥ {r.haze_strong_min}"))
    elif _ge(hz, r.haze_light_min):
        grades.append((4, "haze", f"haze_excess {hz:.2f} ≥ {r.haze_light_min}"))
    if _ge(hz, r.glare_weak_min) and _colours_kept(m, r):
        grades.append((4, "glare", f"haze_excess {hz:.2f} with the colours kept"))
    if not grades:
        return 5, "ok", "no rule applies"
    rating, reason, why = min(grades, key=lambda g: g[0])
    return rating, reason, why


def is_clear(m: dict, rules: Rules | None = None) -> bool:
    """Whether a photo rated without a reference can serve as the camera's reference."""
    r = rules or Rules()
    return explain(m, r)[0] == 5 and _lt(_v(m, "haze"), r.clear_haze_max)


def rate_measures(m: dict, rules: Rules | None = None) -> tuple[int, str]:
    """``(rating 1–5, reason)`` of a photo from its measures (see the module docstring)."""
    rating, reason, _ = explain(m, rules)
    return rating, reason
