"""Helpers of the monitoring-run tests: a private copy of the synthetic site and a selection."""

from __future__ import annotations

import csv
import datetime as dt
import shutil
from pathlib import Path

from diphorm.core.pipeline import SelectedPhoto


def copy_site(src: Path, dst: Path) -> Path:
    """A copy of a generated site without its store, caches and logs."""
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("diphorm.gpkg*", "cache", "logs",
                                                            "images", "products"))
    return dst


def truth_selection(site_dir: Path, min_rating: int = 2, camera: str = "cam1") -> list:
    """The best photo of each local day by the generator's truth labels — a stand-in for the
    quality stage, used only to test the stages after it in isolation."""
    cond = {r["image"]: r for r in csv.DictReader(open(site_dir / "truth" / "conditions.csv"))}
    best: dict = {}
    for r in csv.DictReader(open(site_dir / "truth" / "labels.csv")):
        rating = int(r["rating"])
        day = cond[r["image"]]["datetime_local"][:10]
        if rating >= min_rating and (day not in best or rating > best[day][1]):
            best[day] = (r["image"], rating)
    return [SelectedPhoto(camera=camera, day=day, image=img,
                          path=site_dir / "incoming" / camera / img,
                          time_utc=dt.datetime.fromisoformat(
                              cond[img]["datetime_utc"].replace("Z", "+00:00")))
            for day, (img, _) in sorted(best.items())]


#: Columns that record when or how fast, not what: left out of the store comparisons.
VOLATILE = {"computed_utc", "seconds", "ingested_utc", "rated_utc", "applied_utc",
            "started_utc", "ended_utc", "last_change", "selected_utc"}
#: Tables of what a run did (one row per run), not of the record itself.
RUN_TABLES = {"runs", "run_events", "diphorm_migrations"}


def canonical_record(store, site_root) -> dict:
    """Every table of the record of ``store`` (either back end, read through the store) as
    sorted rows without row ids, foreign ids resolved to natural keys, volatile columns left
    out, points decoded, the site folder's path replaced — two stores of the same record
    compare equal whatever their back end."""
    from diphorm.core.store import decode_point
    from diphorm.core.store._copy import record_tables

    site_root = str(site_root)
    pair_key = {r["id"]: (r["camera"], r["ref_image"], r["later_image"], r["settings"])
                for r in store.query("SELECT * FROM pairs")}
    image_key = {r["id"]: (r["camera"], r["name"]) for r in store.query("SELECT * FROM images")}
    out = {}
    for name in record_tables(store):
        if name in RUN_TABLES:
            continue
        cols = store.columns(name)
        rows = []
        for r in store.query(f"SELECT * FROM {name}"):
            d = {k: v for k, v in zip(cols, tuple(r)) if k not in VOLATILE
                 and k not in ("id", "fid")}
            if "pair_id" in d:
                d["pair_id"] = pair_key.get(d["pair_id"], d["pair_id"])
            if "image_id" in d:
                d["image_id"] = image_key.get(d["image_id"], d["image_id"])
            if "geom" in d:
                d["geom"] = decode_point(d["geom"])
            for k, v in d.items():
                if isinstance(v, str) and site_root in v:
                    d[k] = v.replace(site_root, "<site>")
            if name == "diphorm_meta" and d.get("key", "").startswith("run"):
                continue
            rows.append(tuple(sorted((k, repr(v)) for k, v in d.items())))
        out[name] = sorted(rows)
    return out
