"""The site file ``site.toml``: loading and validation (DESIGN §4; format: docs/site_toml.md).

:func:`load_site` reads a ``site.toml`` into a :class:`Site`; every problem raises a
:class:`~diphorm.core.errors.ConfigError` whose message names the file, the key (as a dotted
path such as ``cameras[1].file``) and what was expected. Relative paths are resolved against
the folder of the file. Times are timezone-aware: a TOML offset date-time is used as is, a
local date-time or a date (00:00) is taken in the site's ``timezone``; all are stored in UTC.
"""

from __future__ import annotations

import datetime as dt
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ConfigError, DependencyError

__all__ = ["Site", "CameraEntry", "SourceEntry", "SurfaceEntry", "load_site", "SITE_FORMAT"]

#: Value of the optional top-level ``format`` key.
SITE_FORMAT = "diphorm-site/1"

MASK_KINDS = ("aoi", "stable", "vegetation")
MASK_SPACES = ("undistorted", "original")
SOURCE_TYPES = ("folder", "ftp")

# key → (type(s), check, description); check returns True when the value is acceptable
_POS_INT = ((int,), lambda v: v > 0, "a positive integer")
_NONNEG_INT = ((int,), lambda v: v >= 0, "an integer ≥ 0")
_POS_NUM = ((int, float), lambda v: v > 0, "a positive number")
DIC_KEYS = {
    "patch": _POS_INT, "spacing": _POS_INT, "search": _POS_INT,
    "ncc_min": ((int, float), lambda v: -1 <= v <= 1, "a number in [-1, 1]"),
    "percentile": ((int, float), lambda v: 0 < v <= 100, "a number in (0, 100]"),
    "refine": ((str,), lambda v: v in ("icgn", "parabola"), '"icgn" or "parabola"'),
    "texture_min": ((int, float), lambda v: v >= 0, "a number ≥ 0"),
    "margin": _NONNEG_INT, "max_iter": _POS_INT, "tol_px": _POS_NUM,
    "interp_order": ((int,), lambda v: v in (3, 5), "3 or 5"),
    "coarse_levels": ((int,), lambda v: v in (0, 1), "0 or 1"),
    "workers": _POS_INT, "block": _POS_INT,
    "shape": ((str,), lambda v: v in ("translation", "affine"), '"translation" or "affine"'),
    "similarity": ((str,), lambda v: v in ("ncc", "gradient"), '"ncc" or "gradient"'),
    "median_threshold": ((int, float), lambda v: v >= 0, "a number ≥ 0 (0 = off)"),
    "median_eps_px": ((int, float), lambda v: v > 0, "a number > 0 (px)"),
    "affine_min_px": ((int, float), lambda v: v >= 0, "a number ≥ 0 (px)"),
}
PROJECTION_KEYS = {
    "theta_max_deg": ((int, float), lambda v: 0 < v <= 90, "a number in (0, 90]"),
}
QUALITY_KEYS = {
    "min_rating": ((int,), lambda v: 1 <= v <= 5, "an integer 1–5"),
    "per_day": _POS_INT,
    "select": ((str,), lambda v: v in ("rating", "rating_light", "time", "light"),
               '"rating", "rating_light", "time" or "light" (the daily selection rule)'),
    "time_of_day": ((str,), lambda v: re.fullmatch(r"([01]\d|2[0-3]):[0-5]\d", v) is not None,
                    'a local time of day "HH:MM"'),
    "method": ((str,), lambda v: v in ("rules", "model", "onnx"), '"rules", "model" or "onnx"'),
    "work_px": ((int,), lambda v: 200 <= v <= 4000, "an integer 200–4000 (working width, px)"),
    "reference": ((str, dict), lambda v: True, "a photo name or a table camera → photo name"),
    "model": ((str,), lambda v: True, "a path (JSON classifier of `diphorm quality train`)"),
    "onnx": ((str,), lambda v: True, "a path (ONNX image classifier)"),
    "rules": ((dict,), lambda v: all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                     for x in v.values()), "a table of numbers"),
}
AFTER_DOWNLOAD = ("keep", "delete", "move")
SOURCE_KEYS = {"camera", "type", "path", "host", "remote_dir", "pattern", "time_pattern",
               "port", "tls", "passive", "after_download", "move_to", "retries", "timeout_s",
               "backoff_s", "env", "tls_ca"}
_FRACTION = ((int, float), lambda v: 0 < v <= 1, "a number in (0, 1]")
STABILISE_KEYS = {  # see core/stabilise (StabiliseParams, DriftLimits) and docs/site_toml.md
    "max_shift_px": _POS_NUM,
    "model": ((str,), lambda v: v in ("rotation", "homography", "similarity", "translation"),
              '"rotation", "homography", "similarity" or "translation"'),
    "residual_max_px": _POS_NUM,
    "rejected_max_fraction": _FRACTION,
    "min_anchors": ((int,), lambda v: v >= 3, "an integer ≥ 3"),
    "max_anchors": ((int,), lambda v: v == 0 or v >= 3, "0 (no limit) or an integer ≥ 3"),
    "coarse": ((bool,), lambda v: True, "true or false"),
    "weights": ((str,), lambda v: v in ("sigma", "equal"), '"sigma" or "equal"'),
    "warp": ((str,), lambda v: v in ("auto", "always", "never"), '"auto", "always" or "never"'),
    "drift_deg_per_day": _POS_NUM,
    "drift_px_per_day": _POS_NUM,
    "drift_min_days": _POS_NUM,
    "drift_confidence": ((int, float), lambda v: 0.5 <= v < 1, "a number in [0.5, 1)"),
}
RUN_KEYS = {
    "pairing": ((str,), lambda v: v in ("consecutive", "reference", "network"),
                '"consecutive", "reference" or "network"'),
    "k": ((int,), lambda v: 1 <= v <= 30, "an integer 1–30"),
    "restart_m": _POS_NUM,
    "weighting": ((str,), lambda v: v in ("node", "pair"), '"node" or "pair"'),
    "vegetation_sigma_px": ((int, float), lambda v: 0 <= v <= 50, "a number of px in [0, 50]"),
    "vegetation": ((str,), lambda v: v in ("fill", "lowpass"), '"fill" or "lowpass"'),
    "shading_sigma_px": ((int, float), lambda v: 0 <= v <= 50, "a number of px in [0, 50]"),
    "transient_ncc_drop": ((int, float), lambda v: 0 <= v < 1, "an NCC margin in [0, 1)"),
    "workers": _POS_INT,
    "photo_cache": ((bool,), lambda v: True, "true or false"),
    "keep_products": ((str,), lambda v: v in ("latest", "all"), '"latest" or "all"'),
    "series_window": ((int,), lambda v: v == 0 or v >= 2,
                      "0 (the whole record) or a number of dates ≥ 2"),
    "control_roi": ((str, list), lambda v: bool(v) and (isinstance(v, str) or all(
        isinstance(x, str) for x in v)), "an ROI id or a list of ROI ids"),
    "executor": ((str,), lambda v: v in ("local", "dask"), '"local" or "dask"'),
    "scheduler": ((str,), lambda v: bool(v.strip()) and " " not in v.strip(),
                  'a dask scheduler address such as "tcp://host:8786"'),
}
TOP_KEYS = {"format", "name", "crs", "timezone", "cameras", "sources", "surfaces", "rois",
            "targets", "dic", "projection", "quality", "stabilise", "run", "warning", "truth",
            "generator", "store"}


@dataclass
class CameraEntry:
    """One camera of the site (paths resolved)."""

    id: str
    file: Path
    images: Path
    metashape: Path | None = None
    gcps: Path | None = None
    masks: dict = field(default_factory=dict)   # kind → Path
    mask_space: str = "undistorted"


@dataclass
class SourceEntry:
    """Where new photos of a camera come from (``folder`` or ``ftp``)."""

    camera: str
    type: str
    path: Path | None = None
    host: str | None = None
    remote_dir: str | None = None
    pattern: str = "*.jpg"
    #: ``strftime`` format of the file name giving the local capture time when a photo has
    #: no EXIF ``DateTimeOriginal`` (e.g. ``"CAM1_%Y%m%d_%H%M%S.jpg"``).
    time_pattern: str | None = None
    port: int = 21
    tls: bool = False
    passive: bool = True
    after_download: str = "keep"
    move_to: str | None = None
    retries: int = 3
    timeout_s: float = 30.0
    backoff_s: float = 2.0
    #: prefix of the credential variables ``<env>_USER`` and ``<env>_PASSWORD``
    env: str = "DIPHORM_FTP"
    #: certificate (PEM) to trust for FTPS besides the system's CAs (a camera's own)
    tls_ca: Path | None = None


@dataclass
class SurfaceEntry:
    """A reference surface epoch: a scan (LAS/LAZ) and/or a DEM, valid from a UTC time."""

    id: str
    file: Path | None
    dem: Path | None
    valid_from: dt.datetime


@dataclass
class Site:
    """A loaded and validated ``site.toml``.

    Attributes
    ----------
    root : Path
        Folder of the site (relative paths in the file are relative to it).
    file : Path
        The ``site.toml`` itself.
    surfaces : list of SurfaceEntry
        Sorted by ``valid_from`` (UTC-aware).
    dic, projection, quality, stabilise, run : dict
        Validated parameter tables (only keys that were given).
    rois, targets, truth, generator : dict or None
        As in the file, paths resolved for ``rois.file``, ``targets.points``,
        ``targets.series``.
    raw : dict
        The parsed TOML document.
    """

    root: Path
    file: Path
    name: str
    crs: str
    timezone: str
    cameras: list
    sources: list
    surfaces: list
    rois: dict | None
    targets: dict | None
    dic: dict
    projection: dict
    quality: dict
    stabilise: dict
    truth: dict | None
    generator: dict | None
    raw: dict
    run: dict = field(default_factory=dict)
    #: ``[store]``: ``url`` (a PostGIS store; the GeoPackage when absent), ``schema`` and
    #: ``authcfg`` (QGIS's authentication configuration of the connection).
    store: dict = field(default_factory=dict)

    @property
    def tz(self):
        from zoneinfo import ZoneInfo

        return ZoneInfo(self.timezone)

    def camera(self, camera_id: str) -> CameraEntry:
        """The camera entry with this id (ConfigError naming the known ids otherwise)."""
        for c in self.cameras:
            if c.id == camera_id:
                return c
        known = ", ".join(c.id for c in self.cameras)
        raise ConfigError(f"{self.file}: no camera {camera_id!r} (cameras: {known})")

    def surface_at(self, t: dt.datetime) -> SurfaceEntry:
        """The surface epoch valid at time ``t`` (aware): the last with ``valid_from ≤ t``."""
        if t.tzinfo is None:
            raise ValueError("time must be timezone-aware (DESIGN §3)")
        valid = [s for s in self.surfaces if s.valid_from <= t]
        if not valid:
            first = self.surfaces[0].valid_from.isoformat() if self.surfaces else "none"
            raise ConfigError(f"{self.file}: no surface is valid at {t.isoformat()} "
                              f"(first valid_from: {first}); add a [[surfaces]] entry")
        return valid[-1]


# ---------------------------------------------------------------------- reading
def _toml_module():
    if sys.version_info >= (3, 11):
        import tomllib

        return tomllib
    try:  # pragma: no cover - Python < 3.11
        import tomli

        return tomli
    except ImportError:  # pragma: no cover
        raise DependencyError("reading site.toml on Python < 3.11 needs the 'tomli' package "
                              "(pip install tomli)") from None


def _read_toml(path: Path) -> dict:
    toml = _toml_module()
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return toml.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"site file not found: {path}") from None
    except OSError as exc:
        raise ConfigError(f"cannot read {path}: {exc}") from exc
    except toml.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from exc


class _Checker:
    def __init__(self, path: Path, root: Path, check_files: bool):
        self.path = path
        self.root = root
        self.check_files = check_files

    def fail(self, key: str, msg: str):
        raise ConfigError(f"{self.path}: key '{key}': {msg}")

    def typed(self, table: dict, key: str, types, where: str, required: bool = True,
              default: Any = None):
        full = f"{where}.{key}" if where else key
        if key not in table:
            if required:
                self.fail(full, "is missing")
            return default
        v = table[key]
        if isinstance(v, bool) and bool not in types:
            self.fail(full, f"expected {self._names(types)}, got a boolean")
        if not isinstance(v, types):
            self.fail(full, f"expected {self._names(types)}, got {type(v).__name__} {v!r}")
        return v

    @staticmethod
    def _names(types) -> str:
        names = {str: "a string", int: "an integer", float: "a number", dict: "a table",
                 list: "an array", bool: "true/false", dt.datetime: "a date-time",
                 dt.date: "a date"}
        return " or ".join(names.get(t, t.__name__) for t in types)

    def path_key(self, table: dict, key: str, where: str, required: bool = True,
                 must_exist: bool = True) -> Path | None:
        v = self.typed(table, key, (str,), where, required)
        if v is None:
            return None
        p = Path(v)
        p = p if p.is_absolute() else self.root / p
        if must_exist and self.check_files and not p.exists():
            self.fail(f"{where}.{key}" if where else key,
                      f"file not found: {p} (fix the path or create the file)")
        return p

    def no_unknown(self, table: dict, allowed, where: str) -> None:
        extra = sorted(set(table) - set(allowed))
        if extra:
            self.fail(f"{where}.{extra[0]}" if where else extra[0],
                      f"unknown key (allowed: {', '.join(sorted(allowed))})")

    def params(self, table, spec: dict, where: str) -> dict:
        if table is None:
            return {}
        if not isinstance(table, dict):
            self.fail(where, "expected a table")
        self.no_unknown(table, spec, where)
        out = {}
        for k, (types, ok, desc) in spec.items():
            if k not in table:
                continue
            v = self.typed(table, k, types, where)
            if not ok(v):
                self.fail(f"{where}.{k}", f"expected {desc}, got {v!r}")
            out[k] = v
        return out

    def when(self, v, full: str, tz) -> dt.datetime:
        if isinstance(v, dt.datetime):
            return (v if v.tzinfo else v.replace(tzinfo=tz)).astimezone(dt.timezone.utc)
        if isinstance(v, dt.date):
            return dt.datetime.combine(v, dt.time(0, 0), tz).astimezone(dt.timezone.utc)
        if isinstance(v, str):
            try:
                return self.when(dt.datetime.fromisoformat(v), full, tz)
            except ValueError:
                pass
        self.fail(full, f"expected a TOML date or date-time (e.g. 2023-10-28T02:00:00+02:00), "
                        f"got {v!r}")


def load_site(path, check_files: bool = True) -> Site:
    """Load and validate a ``site.toml``.

    Parameters
    ----------
    path : str or Path
        The ``site.toml`` or the site folder that holds it.
    check_files : bool
        Also check that the files it names exist (cameras, surfaces, masks, ROIs, targets).

    Raises
    ------
    ConfigError
        Naming the file and the key of the first problem found.
    """
    from zoneinfo import ZoneInfo, ZoneInfoNotFoundError

    path = Path(path)
    if path.is_dir():
        path = path / "site.toml"
    doc = _read_toml(path)
    root = path.parent.resolve()
    ck = _Checker(path, root, check_files)
    ck.no_unknown(doc, TOP_KEYS, "")
    fmt = ck.typed(doc, "format", (str,), "", required=False)
    if fmt is not None and fmt != SITE_FORMAT:
        ck.fail("format", f"unsupported format {fmt!r}; this version reads {SITE_FORMAT!r}")
    name = ck.typed(doc, "name", (str,), "", required=False, default=root.name)
    crs = ck.typed(doc, "crs", (str,), "")
    if ":" not in crs and not crs.strip().startswith(("PROJCS", "PROJCRS", "COMPOUNDCRS")):
        ck.fail("crs", f"expected an authority code such as 'EPSG:32633' or a WKT, got {crs!r}")
    tzname = ck.typed(doc, "timezone", (str,), "")
    try:
        tz = ZoneInfo(tzname)
    except (ZoneInfoNotFoundError, ValueError):
        ck.fail("timezone", f"unknown IANA time zone {tzname!r} (e.g. 'Europe/Rome')")

    cams_raw = ck.typed(doc, "cameras", (list,), "")
    if not cams_raw:
        ck.fail("cameras", "at least one [[cameras]] entry is needed")
    cameras, ids = [], set()
    for i, c in enumerate(cams_raw):
        w = f"cameras[{i}]"
        if not isinstance(c, dict):
            ck.fail(w, "expected a table ([[cameras]])")
        ck.no_unknown(c, {"id", "file", "images", "metashape", "gcps", "masks"}, w)
        cid = ck.typed(c, "id", (str,), w)
        if cid in ids:
            ck.fail(f"{w}.id", f"duplicate camera id {cid!r}")
        ids.add(cid)
        masks, space = {}, "undistorted"
        m = ck.typed(c, "masks", (dict,), w, required=False)
        if m is not None:
            ck.no_unknown(m, set(MASK_KINDS) | {"space"}, f"{w}.masks")
            space = ck.typed(m, "space", (str,), f"{w}.masks", required=False,
                             default="undistorted")
            if space not in MASK_SPACES:
                ck.fail(f"{w}.masks.space", f"expected one of {', '.join(MASK_SPACES)}, "
                                            f"got {space!r}")
            for kind in MASK_KINDS:
                p = ck.path_key(m, kind, f"{w}.masks", required=False)
                if p is not None:
                    masks[kind] = p
        cameras.append(CameraEntry(
            id=cid, file=ck.path_key(c, "file", w),
            images=ck.path_key(c, "images", w, required=False, must_exist=False)
            or root / "images" / cid,
            metashape=ck.path_key(c, "metashape", w, required=False),
            gcps=ck.path_key(c, "gcps", w, required=False), masks=masks, mask_space=space))

    sources = []
    for i, s in enumerate(ck.typed(doc, "sources", (list,), "", required=False, default=[])):
        w = f"sources[{i}]"
        if not isinstance(s, dict):
            ck.fail(w, "expected a table ([[sources]])")
        ck.no_unknown(s, SOURCE_KEYS, w)
        cam = ck.typed(s, "camera", (str,), w)
        if cam not in ids:
            ck.fail(f"{w}.camera", f"unknown camera {cam!r} (cameras: {', '.join(sorted(ids))})")
        typ = ck.typed(s, "type", (str,), w)
        if typ not in SOURCE_TYPES:
            ck.fail(f"{w}.type", f"expected one of {', '.join(SOURCE_TYPES)}, got {typ!r}")
        if typ == "folder":
            p = ck.path_key(s, "path", w, must_exist=False)
            host = None
        else:
            p = None
            host = ck.typed(s, "host", (str,), w)
            if "@" in host or ":" in host:
                ck.fail(f"{w}.host", "must be a host name only (the port is 'port'); "
                                     "credentials never go in site.toml (use ~/.netrc or "
                                     "environment variables)")
        after = ck.typed(s, "after_download", (str,), w, required=False, default="keep")
        if after not in AFTER_DOWNLOAD:
            ck.fail(f"{w}.after_download", f"expected one of {', '.join(AFTER_DOWNLOAD)}, "
                                           f"got {after!r}")
        move_to = ck.typed(s, "move_to", (str,), w, required=False)
        if after == "move" and not move_to:
            ck.fail(f"{w}.move_to", "is missing (after_download = \"move\" needs the remote "
                                    "folder to move photos to)")
        time_pattern = ck.typed(s, "time_pattern", (str,), w, required=False)
        if time_pattern is not None and "%" not in time_pattern:
            ck.fail(f"{w}.time_pattern", f"expected a strftime format such as "
                                         f"'CAM1_%Y%m%d_%H%M%S.jpg', got {time_pattern!r}")
        port = ck.typed(s, "port", (int,), w, required=False, default=21)
        if not 0 < port < 65536:
            ck.fail(f"{w}.port", f"expected a TCP port 1–65535, got {port}")
        retries = ck.typed(s, "retries", (int,), w, required=False, default=3)
        if retries < 0:
            ck.fail(f"{w}.retries", f"expected an integer ≥ 0, got {retries}")
        timeout = ck.typed(s, "timeout_s", (int, float), w, required=False, default=30.0)
        backoff = ck.typed(s, "backoff_s", (int, float), w, required=False, default=2.0)
        if timeout <= 0 or backoff < 0:
            ck.fail(f"{w}.timeout_s", "timeout_s must be > 0 and backoff_s ≥ 0")
        env = ck.typed(s, "env", (str,), w, required=False, default="DIPHORM_FTP")
        if not env.replace("_", "").isalnum():
            ck.fail(f"{w}.env", f"expected a variable-name prefix such as 'DIPHORM_FTP', "
                                f"got {env!r}")
        sources.append(SourceEntry(
            camera=cam, type=typ, path=p, host=host,
            remote_dir=ck.typed(s, "remote_dir", (str,), w, required=False),
            pattern=ck.typed(s, "pattern", (str,), w, required=False, default="*.jpg"),
            time_pattern=time_pattern, port=port,
            tls=ck.typed(s, "tls", (bool,), w, required=False, default=False),
            passive=ck.typed(s, "passive", (bool,), w, required=False, default=True),
            after_download=after, move_to=move_to, retries=retries, timeout_s=float(timeout),
            backoff_s=float(backoff), env=env,
            tls_ca=ck.path_key(s, "tls_ca", w, required=False)))

    surfaces, sids = [], set()
    for i, s in enumerate(ck.typed(doc, "surfaces", (list,), "", required=False, default=[])):
        w = f"surfaces[{i}]"
        if not isinstance(s, dict):
            ck.fail(w, "expected a table ([[surfaces]])")
        ck.no_unknown(s, {"id", "file", "dem", "valid_from"}, w)
        sid = ck.typed(s, "id", (str,), w)
        if sid in sids:
            ck.fail(f"{w}.id", f"duplicate surface id {sid!r}")
        sids.add(sid)
        f = ck.path_key(s, "file", w, required=False)
        dem = ck.path_key(s, "dem", w, required=False)
        if f is None and dem is None:
            ck.fail(f"{w}.file", "a surface needs 'file' (LAS/LAZ) or 'dem' (GeoTIFF)")
        if "valid_from" not in s:
            ck.fail(f"{w}.valid_from", "is missing")
        vf = ck.when(s["valid_from"], f"{w}.valid_from", tz)
        surfaces.append(SurfaceEntry(id=sid, file=f, dem=dem, valid_from=vf))
    surfaces.sort(key=lambda s: s.valid_from)

    rois = ck.typed(doc, "rois", (dict,), "", required=False)
    if rois is not None:
        rois = dict(rois)
        ck.no_unknown(rois, {"file", "layer", "id_field"}, "rois")
        rois["file"] = ck.path_key(rois, "file", "rois")
        ck.typed(rois, "layer", (str,), "rois", required=False)
        ck.typed(rois, "id_field", (str,), "rois", required=False)
    targets = ck.typed(doc, "targets", (dict,), "", required=False)
    if targets is not None:
        targets = dict(targets)
        ck.no_unknown(targets, {"points", "series", "id_field"}, "targets")
        targets["points"] = ck.path_key(targets, "points", "targets")
        targets["series"] = ck.path_key(targets, "series", "targets", required=False)
        ck.typed(targets, "id_field", (str,), "targets", required=False)

    # [warning] (velocity/acceleration thresholds per level, windows): its values are checked
    # where the run builds them (diphorm.core.pipeline.warning_thresholds)
    ck.typed(doc, "warning", (dict,), "", required=False)
    truth = ck.typed(doc, "truth", (dict,), "", required=False)
    generator = ck.typed(doc, "generator", (dict,), "", required=False)
    store = _store_table(ck, doc)
    return Site(
        root=root, file=path, name=name, crs=crs, timezone=tzname, cameras=cameras,
        sources=sources, surfaces=surfaces, rois=rois, targets=targets,
        dic=ck.params(doc.get("dic"), DIC_KEYS, "dic"),
        projection=ck.params(doc.get("projection"), PROJECTION_KEYS, "projection"),
        quality=ck.params(doc.get("quality"), QUALITY_KEYS, "quality"),
        stabilise=ck.params(doc.get("stabilise"), STABILISE_KEYS, "stabilise"),
        truth=truth, generator=generator, raw=doc,
        run=ck.params(doc.get("run"), RUN_KEYS, "run"), store=store)


_SCHEMA_NAME = re.compile(r"[a-z_][a-z0-9_]{0,62}")


def _store_table(ck: _Checker, doc: dict) -> dict:
    """``[store]``: ``url`` checked to be a PostgreSQL URL without a password (the message
    never repeats it), ``schema`` a plain PostgreSQL name."""
    table = ck.typed(doc, "store", (dict,), "", required=False)
    if table is None:
        return {}
    ck.no_unknown(table, {"url", "schema", "authcfg"}, "store")
    out = {}
    url = ck.typed(table, "url", (str,), "store", required=False)
    if url is not None:
        from .store._postgis import check_url

        check_url(url, f"{ck.path}: key 'store.url'")
        out["url"] = url
    schema = ck.typed(table, "schema", (str,), "store", required=False)
    if schema is not None:
        if not _SCHEMA_NAME.fullmatch(schema):
            ck.fail("store.schema", f"expected lowercase letters, digits and _ (at most 63, not "
                                    f"starting with a digit), got {schema!r}")
        out["schema"] = schema
    # QGIS only: the id of an authentication configuration (user and password inside QGIS)
    authcfg = ck.typed(table, "authcfg", (str,), "store", required=False)
    if authcfg is not None:
        out["authcfg"] = authcfg
    return out
