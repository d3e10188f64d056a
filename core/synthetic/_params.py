"""Generator settings of a synthetic site (:class:`SiteParams`) and the size presets."""

from __future__ import annotations

import dataclasses
import datetime as dt
import functools
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from zoneinfo import ZoneInfo

from ..errors import ConfigError

__all__ = ["SiteParams", "SIZES", "site_params", "load_generator_settings"]

#: Full-resolution sensor: an APS-C 18 MP body (22.3 × 14.9 mm, 5184 × 3456 px).
SENSOR_WIDTH_MM = 22.3
FULL_WIDTH_PX = 5184
FULL_HEIGHT_PX = 3456

#: Size presets: image width (px), photo times (local, HH:MM) and the default number of days.
SIZES = {
    "tiny": {"width": 480, "times": ("10:30", "13:30"), "days": 3},
    "small": {"width": 800, "times": ("07:30", "10:30", "13:30", "16:30"), "days": 30},
    "medium": {
        "width": 1600,
        "times": ("07:30", "09:00", "10:30", "12:00", "13:30", "15:00", "16:30"),
        "days": 30,
    },
    "large": {
        "width": FULL_WIDTH_PX,
        "times": tuple(f"{h:02d}:{m:02d}" for h in range(7, 18) for m in (0, 30))[1:-1],
        "days": 10,
    },
}


@dataclass(frozen=True)
class SiteParams:
    """Everything that determines a synthetic site; the same params give the same files.

    Lengths in metres, angles in degrees, the image size in pixels, times local
    (``timezone``) unless stated.

    Attributes
    ----------
    seed : int
        Seed of every random draw (texture, terrain noise, weather, noise, targets).
    size : str
        Name of the preset the other defaults came from (``tiny``, ``small``, ``medium``,
        ``large``); informative only.
    width : int
        Image width in pixels; the height keeps the sensor's 3:2 aspect ratio.
    days : int
        Number of days of photos.
    start : str
        First day, ISO date (``YYYY-MM-DD``), local.
    times : tuple of str
        Local times of the photos of each day (``HH:MM``).
    focal_mm : float
        Focal length of the 18–55 mm zoom, mm (at the full-frame APS-C sensor).
    dist : tuple of float
        OpenCV distortion ``(k1, k2, p1, p2)`` (of normalised coordinates, so independent of the
        image size).
    collapse_day : float or None
        Days after ``start`` 00:00 local when the collapse happens (None: no collapse); the
        default is 60 % of the series at 02:00 local.
    crs : str
        Site CRS (projected, metres).
    origin : tuple of float
        World (E, N, H) of the local terrain frame origin (the toe of the slope, metres).
    upslope_azimuth_deg : float
        Azimuth (clockwise from grid north) of the local +y axis (up the slope).
    timezone : str
        IANA time zone of the camera clock and the EXIF times.
    camera_label : str
        Camera id.
    tls_points : int
        Approximate number of points of each reference scan.
    """

    seed: int = 0
    size: str = "small"
    width: int = 800
    days: int = 30
    start: str = "2023-10-10"
    times: tuple = SIZES["small"]["times"]
    focal_mm: float = 24.0
    dist: tuple = (-0.085, 0.06, 4.0e-4, -2.5e-4)
    collapse_day: float | None = None
    crs: str = "EPSG:32633"
    origin: tuple = (296180.0, 5140760.0, 545.0)
    upslope_azimuth_deg: float = 250.0
    timezone: str = "Europe/Rome"
    camera_label: str = "cam1"
    tls_points: int = 250_000
    extra: dict = field(default_factory=dict, compare=False, hash=False)

    def __post_init__(self) -> None:
        if self.width < 160 or self.width > 2 * FULL_WIDTH_PX:
            raise ConfigError(f"generator setting 'width' must be 160–10368 px, got {self.width}")
        if self.days < 1:
            raise ConfigError(f"generator setting 'days' must be ≥ 1, got {self.days}")
        try:
            dt.date.fromisoformat(self.start)
        except (TypeError, ValueError):
            raise ConfigError(
                f"generator setting 'start' must be an ISO date YYYY-MM-DD, got {self.start!r}"
            ) from None
        for t in self.times:
            try:
                dt.time.fromisoformat(t)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"generator setting 'times' must be HH:MM strings, got {t!r}"
                ) from None
        if len(self.dist) != 4:
            raise ConfigError("generator setting 'dist' must be (k1, k2, p1, p2)")
        object.__setattr__(self, "times", tuple(self.times))
        object.__setattr__(self, "dist", tuple(float(d) for d in self.dist))
        object.__setattr__(self, "origin", tuple(float(o) for o in self.origin))

    # ------------------------------------------------------------------ derived
    @property
    def height(self) -> int:
        """Image height, px (3:2 like the sensor, even)."""
        return int(round(self.width * FULL_HEIGHT_PX / FULL_WIDTH_PX / 2.0)) * 2

    @property
    def focal_px(self) -> float:
        """Focal length in pixels of this image width."""
        return self.focal_mm / SENSOR_WIDTH_MM * self.width

    @property
    def tz(self) -> ZoneInfo:
        return ZoneInfo(self.timezone)

    @functools.cached_property
    def t0(self) -> dt.datetime:
        """Reference time of the displacement field (first photo), UTC-aware."""
        return self.photo_times()[0]

    @property
    def collapse_time(self) -> dt.datetime | None:
        """Time of the collapse, UTC-aware (None if there is none)."""
        day = self.collapse_day
        if day is None:
            if self.extra.get("no_collapse"):
                return None
            day = max(1, round(0.6 * self.days)) + 2.0 / 24.0
        d0 = dt.datetime.combine(dt.date.fromisoformat(self.start), dt.time(0, 0), self.tz)
        return (d0 + dt.timedelta(days=float(day))).astimezone(dt.timezone.utc)

    def photo_times(self) -> list[dt.datetime]:
        """UTC-aware times of every photo, in order (local schedule ``times`` each day)."""
        d0 = dt.date.fromisoformat(self.start)
        out = []
        for k in range(self.days):
            day = d0 + dt.timedelta(days=k)
            for t in self.times:
                local = dt.datetime.combine(day, dt.time.fromisoformat(t), self.tz)
                out.append(local.astimezone(dt.timezone.utc))
        return out

    def days_since_t0(self, t) -> float:
        """Time ``t`` (aware datetime) → days since :attr:`t0` (float)."""
        if t.tzinfo is None:
            raise ValueError("time must be timezone-aware (DESIGN §3)")
        return (t - self.t0).total_seconds() / 86400.0

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["times"] = list(self.times)
        d["dist"] = list(self.dist)
        d["origin"] = list(self.origin)
        return d

    def digest(self) -> str:
        """Short hash of the settings (cache key)."""
        blob = json.dumps(self.to_dict(), sort_keys=True, default=str).encode()
        return hashlib.sha1(blob).hexdigest()[:16]


def site_params(size: str = "small", days: int | None = None, seed: int = 0,
                **overrides) -> SiteParams:
    """Settings of a size preset, with optional overrides.

    Parameters
    ----------
    size : {"tiny", "small", "medium", "large"}
        ``small``: 800 px, 4 photos/day, 30 days; ``medium``: 1600 px, 7/day (the demo);
        ``large``: 5184 × 3456, every 30 min of daylight (benchmarks); ``tiny``: 480 px,
        2 photos/day, 3 days (tests).
    days : int, optional
        Number of days (default: the preset's).
    seed : int
        Random seed.
    **overrides
        Any other :class:`SiteParams` field.
    """
    if size not in SIZES:
        raise ConfigError(f"unknown size {size!r}; choose one of {', '.join(SIZES)}")
    preset = SIZES[size]
    kw = dict(size=size, width=preset["width"], times=preset["times"],
              days=int(days) if days is not None else preset["days"], seed=int(seed))
    kw["tls_points"] = {"tiny": 60_000, "small": 250_000, "medium": 1_000_000,
                        "large": 4_000_000}[size]
    names = {f.name for f in dataclasses.fields(SiteParams)}
    for k, v in overrides.items():
        if k not in names:
            raise ConfigError(f"unknown generator setting {k!r}")
        kw[k] = v
    return SiteParams(**kw)


def load_generator_settings(path) -> SiteParams:
    """Read generator settings from a TOML file (``sample_project/sample.toml``).

    The file has a ``[generator]`` table with ``size`` and optionally any other
    :class:`SiteParams` field (``days``, ``seed``, ``start``, ``width``…).
    """
    from ..site import _read_toml

    path = Path(path)
    doc = _read_toml(path)
    gen = doc.get("generator")
    if not isinstance(gen, dict):
        raise ConfigError(f"{path}: missing table [generator]")
    gen = dict(gen)
    size = gen.pop("size", "small")
    days = gen.pop("days", None)
    seed = gen.pop("seed", 0)
    try:
        return site_params(size, days=days, seed=seed, **gen)
    except ConfigError as exc:
        raise ConfigError(f"{path}: [generator] {exc}") from None
    except TypeError as exc:
        raise ConfigError(f"{path}: [generator] bad value: {exc}") from None
