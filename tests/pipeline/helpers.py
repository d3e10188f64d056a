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
