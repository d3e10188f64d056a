"""Ingestion: from every ``[[sources]]`` entry into ``images/<camera>/`` and the catalogue."""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from ..errors import CancelledError, DiphormError
from ._names import name_problem
from ._photo import FUTURE_TOLERANCE, capture_time, jpeg_problem
from ._sources import open_source

__all__ = ["ingest_site", "IngestReport"]

log = logging.getLogger("diphorm.acquisition")


@dataclass
class IngestReport:
    """What one ingestion run did.

    ``new``: photos catalogued as ``ok`` (camera, name, time_utc); ``quarantined``: photos kept
    aside with their reason; ``refused``: names not used at all (unsafe or not matching the
    pattern; the name is given as ``repr``); ``skipped``: photos already catalogued;
    ``errors``: sources or photos that failed (the next run tries them again).
    """

    new: list = field(default_factory=list)
    quarantined: list = field(default_factory=list)
    refused: list = field(default_factory=list)
    skipped: int = 0
    errors: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return dict(new=self.new, quarantined=self.quarantined, refused=self.refused,
                    skipped=self.skipped, errors=self.errors)


def _utc_text(t: dt.datetime) -> str:
    return t.astimezone(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _camera_size(cam) -> tuple[int, int] | None:
    try:
        d = json.loads(Path(cam.file).read_text())
        return int(d["width"]), int(d["height"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _rel(site, p: Path) -> str:
    return Path(os.path.relpath(p, site.root)).as_posix()


def ingest_site(site, store, progress: Callable[[float], None] | None = None,
                is_cancelled: Callable[[], bool] | None = None,
                now: dt.datetime | None = None) -> IngestReport:
    """Fetch every new photo of every source of the site into the site and the catalogue.

    A photo already catalogued for its camera with the same name and size is skipped without
    being fetched. Every fetched photo is written to a temporary name and renamed; whole,
    decodable JPEGs of the camera's size with a capture time not in the future go to
    ``images/<camera>/`` (status ``ok``); the others to ``quarantine/<camera>/`` with their
    reason. A photo is catalogued (one transaction) only once its file is in place, and only
    then deleted or moved on the source (``after_download``).

    Parameters
    ----------
    site : Site
    store : Store
        The site's store (schema ≥ 2).
    progress, is_cancelled : callable, optional
        ``progress(percent)``; ``is_cancelled() -> bool`` (checked between photos).
    now : datetime, optional
        "Now" for the future-time check (default: the clock; tests pass a fixed time).
    """
    from ..store._acquisition import add_images, catalogue

    progress = progress or (lambda p: None)
    now = now or dt.datetime.now(dt.timezone.utc)
    report = IngestReport()
    tz = site.tz
    n_src = max(len(site.sources), 1)
    for k, src in enumerate(site.sources):
        cam = site.camera(src.camera)
        size_px = _camera_size(cam)
        rows = catalogue(store, camera=cam.id)
        known = {r["name"]: r for r in rows}
        known_sha = {r["sha256"]: r["name"] for r in rows}
        images_dir = Path(cam.images)
        quarantine_dir = site.root / "quarantine" / cam.id
        try:
            source = open_source(src)
        except DiphormError as exc:
            report.errors.append(dict(camera=cam.id, source=src.type, error=str(exc)))
            log.error("%s", exc)
            continue
        try:
            listing = source.listing()
        except DiphormError as exc:
            report.errors.append(dict(camera=cam.id, source=source.label, error=str(exc)))
            log.error("%s", exc)
            source.close()
            continue
        todo = []
        for name, size in listing:
            problem = name_problem(name, src.pattern)
            if problem:
                if not (problem.startswith("does not match") or problem.startswith("hidden")):
                    log.warning("%s: refused photo name %r: %s", source.label, name, problem)
                report.refused.append(dict(camera=cam.id, name=repr(name), reason=problem))
                continue
            row = known.get(name)
            if row is not None:
                if size is not None and row["size_bytes"] != size:
                    report.refused.append(dict(
                        camera=cam.id, name=repr(name),
                        reason=f"already catalogued with another size ({row['size_bytes']} "
                               f"bytes, source has {size}); rename one of them"))
                else:
                    report.skipped += 1
                continue
            todo.append((name, size))
        images_dir.mkdir(parents=True, exist_ok=True)
        try:
            for j, (name, size) in enumerate(todo):
                if is_cancelled is not None and is_cancelled():
                    raise CancelledError("ingestion cancelled; the photos fetched so far are "
                                         "catalogued, run it again to continue")
                rec = _fetch_one(site, source, src, cam, name, size, size_px, tz, now,
                                 images_dir, quarantine_dir, known_sha, report)
                if rec is not None:
                    add_images(store, [rec])
                    known[name] = rec
                    known_sha.setdefault(rec["sha256"], name)
                    try:
                        source.after(name)
                    except DiphormError as exc:
                        report.errors.append(dict(camera=cam.id, source=source.label,
                                                  name=name, error=str(exc)))
                progress(100.0 * (k + (j + 1) / max(len(todo), 1)) / n_src)
        finally:
            source.close()
        progress(100.0 * (k + 1) / n_src)
    progress(100.0)
    return report


def _fetch_one(site, source, src, cam, name, size, size_px, tz, now, images_dir,
               quarantine_dir, known_sha, report):
    tmp = images_dir / f".{name}.part"
    try:
        source.fetch(name, size, tmp)
    except (DiphormError, OSError) as exc:
        report.errors.append(dict(camera=cam.id, source=source.label, name=name,
                                  error=str(exc)))
        log.error("%s", exc)
        return None
    data = tmp.read_bytes()
    sha = hashlib.sha256(data).hexdigest()
    reason = None
    if size is not None and len(data) != size:
        reason = f"wrong length: {len(data)} bytes received, the source listed {size}"
    reason = reason or jpeg_problem(data, size_px)
    t_utc, how = capture_time(data, name, tz, src.time_pattern)
    if reason is None and t_utc is None:
        reason = how
    if reason is None and t_utc > now + FUTURE_TOLERANCE:
        reason = (f"capture time in the future: {_utc_text(t_utc)} (now {_utc_text(now)}); "
                  f"check the camera clock")
    if reason is None and sha in known_sha:
        reason = f"duplicate: same content as {known_sha[sha]}"
    dest_dir = images_dir if reason is None else quarantine_dir
    dest_dir.mkdir(parents=True, exist_ok=True)
    dest = dest_dir / name
    os.replace(tmp, dest)
    wh = None
    if reason is None or not reason.startswith(("corrupt", "truncated")):
        from ._photo import jpeg_size

        wh = jpeg_size(data)
    rec = dict(camera=cam.id, name=name, path=_rel(site, dest),
               time_utc=_utc_text(t_utc) if t_utc else None,
               local_day=t_utc.astimezone(tz).date().isoformat() if t_utc else None,
               width=wh[0] if wh else None, height=wh[1] if wh else None,
               size_bytes=len(data), sha256=sha, source=source.label,
               status="ok" if reason is None else "quarantined", reason=reason,
               time_source=how if t_utc else None, ingested_utc=_utc_text(now))
    if reason is None:
        report.new.append(dict(camera=cam.id, name=name, time_utc=rec["time_utc"]))
    else:
        log.warning("quarantined %s/%s: %s", cam.id, name, reason)
        report.quarantined.append(dict(camera=cam.id, name=name, reason=reason))
    return rec
