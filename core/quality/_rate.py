"""Rating the catalogued photos of a site and writing the ratings to its store."""

from __future__ import annotations

import datetime as dt
import math
from typing import Callable

from ..errors import CancelledError, ConfigError
from ._measures import load_work_image, photo_measures, reference_measures
from ._rules import Rules, rate_measures

__all__ = ["rate_site", "rate_photo", "site_rater"]


def _now_text() -> str:
    return dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _masks(cam) -> dict:
    return {k: cam.masks[k] for k in ("aoi", "stable") if k in cam.masks}


def _clean(m: dict) -> dict:
    """JSON-safe measures: NaN → None, rounded to 5 significant digits."""
    out = {}
    for k, v in m.items():
        if isinstance(v, float):
            out[k] = None if math.isnan(v) else float(f"{v:.5g}")
        else:
            out[k] = v
    return out


def _reference_name(site, camera: str) -> str | None:
    ref = site.quality.get("reference")
    if isinstance(ref, dict):
        ref = ref.get(camera)
        if ref is not None and not isinstance(ref, str):
            raise ConfigError(f"{site.file}: key 'quality.reference.{camera}': expected a "
                              f"photo name, got {ref!r}")
    return ref


def site_rater(site):
    """A callable ``rate(measures) -> (rating, reason, method)`` for the site's method."""
    method = site.quality.get("method", "rules")
    rules = Rules.from_site(site)
    if method == "rules":
        return lambda m, im=None: (*rate_measures(m, rules), "rules")
    if method == "model":
        from ._model import load_classifier

        path = site.quality.get("model")
        if not path:
            raise ConfigError(f"{site.file}: key 'quality.model' is missing (method = "
                              f"\"model\" needs the JSON of `diphorm quality train`)")
        clf = load_classifier(site.root / path)
        return lambda m, im=None: (*clf.predict_one(m), "model")
    from ._onnx import OnnxClassifier

    path = site.quality.get("onnx")
    if not path:
        raise ConfigError(f"{site.file}: key 'quality.onnx' is missing (method = \"onnx\")")
    onnx = OnnxClassifier(site.root / path)
    return lambda m, im=None: (*onnx.predict_one(im), "onnx")


def rate_photo(path, masks=None, reference=None, rules: Rules | None = None,
               work_px: int = 800) -> tuple[int, str, dict]:
    """Rate one photo with the rules (no store): ``(rating, reason, measures)``.

    ``reference`` is the path of the camera's reference photo (None: no NCC measures).
    """
    rules = rules or Rules()
    im = load_work_image(path, masks, work_px)
    m = photo_measures(im)
    ref = ref_own = None
    if reference is not None:
        ref = load_work_image(reference, masks, work_px)
        ref_own = photo_measures(ref)
    m.update(reference_measures(im, ref, m, ref_own))
    rating, reason = rate_measures(m, rules)
    return rating, reason, m


def rate_site(site, store, force: bool = False,
              progress: Callable[[float], None] | None = None,
              is_cancelled: Callable[[], bool] | None = None) -> list[dict]:
    """Rate the site's ingested photos 1–5 with a reason, and store the ratings.

    Incremental: only photos without a rating are rated, unless ``force``. The camera's
    reference photo for the NCC measures is ``quality.reference`` (a name, or a table camera →
    name) when the site gives one, else the first photo (by capture time) whose other measures
    call it clear (recorded as ``measures.clear = 1``); photos before it are rated once it is
    known. Ratings are committed every 20 photos, so an interrupted run keeps its work.

    Returns
    -------
    list of dict
        One per photo rated now: ``image, camera, time, image_id, rating, reason, method,
        measures``.
    """
    from ..store._acquisition import catalogue, rated_images, save_ratings, unrated_images

    progress = progress or (lambda p: None)
    work_px = int(site.quality.get("work_px", 800))
    rules = Rules.from_site(site)
    rate = site_rater(site)
    todo = catalogue(store, status="ok") if force else unrated_images(store)
    done_before = {} if force else {r["camera"]: r for r in reversed(rated_images(store))
                                    if r["measures"].get("clear")}
    out, batch = [], []
    n = max(len(todo), 1)
    count = 0

    def flush():
        if batch:
            save_ratings(store, batch)
            batch.clear()

    def finish(row, im, own, ref, ref_own, ref_name):
        nonlocal count
        m = dict(own, **reference_measures(im, ref, own, ref_own))
        if ref_name is not None:
            m["reference"] = ref_name
        rating, reason, method = rate(m, im)
        rec = dict(image_id=row["id"], rating=rating, reason=reason, method=method,
                   measures=_clean(m), rated_utc=_now_text())
        batch.append(rec)
        out.append(dict(image=row["name"], camera=row["camera"], time=row["time_utc"],
                        **{k: rec[k] for k in ("image_id", "rating", "reason", "method",
                                               "measures")}))
        count += 1
        progress(100.0 * count / n)
        if len(batch) >= 20:
            flush()

    for cam in sorted({r["camera"] for r in todo}):
        entry = site.camera(cam)
        masks = _masks(entry)
        rows = [r for r in todo if r["camera"] == cam]
        ref = ref_own = None
        ref_name = _reference_name(site, cam)
        if ref_name is None and cam in done_before:
            ref_name = done_before[cam]["name"]
        if ref_name is not None:
            hit = catalogue(store, camera=cam)
            row = next((r for r in hit if r["name"] == ref_name and r["status"] == "ok"), None)
            if row is None:
                raise ConfigError(f"{site.file}: key 'quality.reference': photo {ref_name!r} "
                                  f"of camera {cam!r} is not in the catalogue (run "
                                  f"`diphorm ingest` first, or fix the name)")
            ref = load_work_image(site.root / row["path"], masks, work_px)
            ref_own = photo_measures(ref)
        pending = []
        for row in rows:
            if is_cancelled is not None and is_cancelled():
                flush()
                raise CancelledError("rating cancelled; the photos rated so far are stored, "
                                     "run it again to continue")
            im = load_work_image(site.root / row["path"], masks, work_px)
            own = photo_measures(im)
            if ref is None:
                probe = dict(own, **reference_measures(im, None, own, None))
                r, _ = rate_measures(probe, rules)
                if r >= rules.clear_min_rating:
                    ref, ref_own = im, own
                    own = dict(own, clear=1)
                    ref_name = row["name"]
                else:
                    pending.append((row, im, own))
                    continue
            for prow, pim, pown in pending + [(row, im, own)]:
                finish(prow, pim, pown, ref, ref_own, ref_name)
            pending = []
        for prow, pim, pown in pending:   # no clear photo at all: rate without NCC
            finish(prow, pim, pown, None, None, None)
    flush()
    progress(100.0)
    out.sort(key=lambda r: (r["camera"], r["time"] or "", r["image"]))
    return out
