"""Drift of the view direction over days: the warning that asks for a recalibration (§2.2).

Random shakes (wind) come and go; a camera whose box warms, whose mast leans or whose ground
settles turns steadily in one direction. Each component of the motion series (the rotation's
angles in degrees, or the image motion at the image centre in px for the other models) gets a
Theil–Sen slope (robust to the occasional large shake) with its confidence interval; a slope
beyond the limit whose interval excludes zero, over at least ``min_days``, is a drift.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..errors import ConfigError

__all__ = ["DriftLimits", "drift_warnings", "motion_components"]

_ROT = (("rx_deg", "tilt (about x)"), ("ry_deg", "pan (about y)"), ("rz_deg", "roll"))
_PX = (("du_centre_px", "image-centre motion along x"), ("dv_centre_px",
                                                         "image-centre motion along y"))


@dataclass(frozen=True)
class DriftLimits:
    """Limits of the drift warning (``[stabilise]`` keys of ``site.toml``).

    Parameters
    ----------
    drift_deg_per_day : float
        Steady turn of the view direction (°/day) that raises the warning. Default 0.005
        (≈ 0.3 px/day at the image centre of an 18 MP camera with a 50 mm lens).
    drift_px_per_day : float
        Same for models without angles (image-centre motion, px/day). Default 0.1.
    drift_min_days : float
        Shortest span of the series on which a drift is judged, days. Default 3.
    drift_confidence : float
        Confidence of the slope's interval that must exclude zero. Default 0.99.
    """

    drift_deg_per_day: float = 0.005
    drift_px_per_day: float = 0.1
    drift_min_days: float = 3.0
    drift_confidence: float = 0.99

    def __post_init__(self):
        for name in ("drift_deg_per_day", "drift_px_per_day", "drift_min_days"):
            if not float(getattr(self, name)) > 0:
                raise ConfigError(f"stabilise.{name} = {getattr(self, name)!r}: must be > 0")
        if not 0.5 <= float(self.drift_confidence) < 1:
            raise ConfigError(f"stabilise.drift_confidence = {self.drift_confidence!r}: must be "
                              "in [0.5, 1)")

    @classmethod
    def from_site(cls, table: dict | None) -> DriftLimits:
        names = set(cls.__dataclass_fields__)
        return cls(**{k: v for k, v in (table or {}).items() if k in names})

    def to_dict(self) -> dict:
        return asdict(self)


def motion_components(motion) -> dict:
    """Components watched for drift: ``{name: value}`` (degrees for the rotation model, px
    otherwise). ``motion`` is a :class:`CameraMotion` or its ``to_dict()``."""
    d = motion if isinstance(motion, dict) else motion.to_dict()
    if d.get("model") == "rotation":
        return {k: float(d["params"][k]) for k, _ in _ROT}
    return {k: float(d[k]) for k, _ in _PX}


def drift_warnings(series, limits: DriftLimits | None = None) -> list[str]:
    """Warnings for a view direction that drifts steadily over the series.

    Parameters
    ----------
    series : sequence of (datetime, CameraMotion or dict)
        Motions of the later photos relative to the same reference, with their (aware)
        times, in any order.
    limits : DriftLimits

    Returns
    -------
    list of str
        One line per drifting component, with the slope, its interval and the total drift.
    """
    from scipy.stats import theilslopes

    lim = limits or DriftLimits()
    rows = [(t, motion_components(m)) for t, m in series]
    if len(rows) < 4:
        return []
    rows.sort(key=lambda r: r[0])
    t0 = rows[0][0]
    days = np.array([(t - t0).total_seconds() / 86400.0 for t, _ in rows])
    span = float(days[-1] - days[0])
    if span < lim.drift_min_days:
        return []
    out = []
    names = dict(_ROT + _PX)
    for key in rows[0][1]:
        vals = np.array([c[key] for _, c in rows], dtype=np.float64)
        good = np.isfinite(vals)
        if good.sum() < 4:
            continue
        slope, _, lo, hi = theilslopes(vals[good], days[good], alpha=lim.drift_confidence)
        unit = "°" if key.endswith("_deg") else " px"
        limit = lim.drift_deg_per_day if key.endswith("_deg") else lim.drift_px_per_day
        if abs(slope) > limit and (lo > 0 or hi < 0):
            out.append(
                f"the camera's {names[key]} drifts by {slope:+.4f}{unit}/day "
                f"({100 * lim.drift_confidence:.0f} % interval {lo:+.4f} … {hi:+.4f}) over "
                f"{span:.1f} days, {slope * span:+.3f}{unit} in all (limit "
                f"{limit:g}{unit}/day): recalibrate the camera's pose")
    return out
