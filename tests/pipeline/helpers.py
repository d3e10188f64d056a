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
            rows.append(tuple(sorted(d.items())))
        out[name] = sort_rows(rows)
    return out


# ---- comparing two records ----------------------------------------------------------------
#: Two runs of the same record may differ in the last bits of a float: numpy's SIMD reductions
#: and BLAS sum in an order that depends on the arrays' memory alignment, which differs between
#: processes (a run killed and resumed, a worker of another executor). 1e-9 relative (and 1e-12
#: absolute, for values near 0) is a million times the 1e-16 seen, and far below anything the
#: record means (a micrometre is 1e-3 mm).
REL_TOL, ABS_TOL = 1e-9, 1e-12


def _sort_key(row):
    """A row's sort key that a last-bit difference of a float does not change."""
    def k(v):
        if isinstance(v, float):
            return ("f", "nan" if v != v else f"{v:.6e}")
        if isinstance(v, tuple):
            return ("t", tuple(k(x) for x in v))
        return ("v", repr(v))
    return tuple((name, k(v)) for name, v in row)


def sort_rows(rows) -> list:
    return sorted(rows, key=_sort_key)


def _same_value(a, b) -> bool:
    import math

    if isinstance(a, float) and isinstance(b, float):
        return (a != a and b != b) or math.isclose(a, b, rel_tol=REL_TOL, abs_tol=ABS_TOL)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same_value(x, y) for x, y in zip(a, b))
    return a == b


def assert_same_record(got: dict, want: dict, context: str = "") -> None:
    """Every table of ``want`` in ``got`` with the same rows and values (floats within
    :data:`REL_TOL`): the first difference is named."""
    assert got.keys() == want.keys(), f"tables differ{context}"
    for table, rows in want.items():
        other = got[table]
        assert len(other) == len(rows), (
            f"table {table} differs{context}: {len(other)} rows, expected {len(rows)}")
        for g, w in zip(other, rows):
            assert [k for k, _ in g] == [k for k, _ in w] and all(
                _same_value(x, y) for (_, x), (_, y) in zip(g, w)), (
                f"table {table} differs{context}: {g} != {w}")
# ---- a unit that kills its worker (tests of the executors only) -----------------------------
#: The file in a site folder that arms :func:`dying_unit`: one line "REF LATER MODE", MODE
#: ``once`` (the first attempt dies) or ``always``; each death appends a line to ``died``.
HOOK = "test-dying-unit.txt"


def arm_dying_unit(site_dir: Path, ref: str, later: str, mode: str) -> None:
    (site_dir / HOOK).write_text(f"{ref} {later} {mode}\n")


def deaths(site_dir: Path) -> int:
    f = site_dir / "test-died.txt"
    return len(f.read_text().splitlines()) if f.is_file() else 0


def _armed(task) -> bool:
    """Is this attempt of ``task`` to fail? (the pair named in the site's :data:`HOOK` file, on
    its first attempt for ``once``, on every one for ``always``); a failure is counted."""
    import os

    site_dir = Path(task.cache_dir).parent
    hook = site_dir / HOOK
    if not hook.is_file():
        return False
    ref, later, mode = hook.read_text().split()
    if (task.ref_image, task.later_image) != (ref, later) or (
            mode == "once" and deaths(site_dir) > 0):
        return False
    with open(site_dir / "test-died.txt", "a") as f:
        f.write(f"{os.getpid()}\n")
    return True


def dying_unit(task):
    """``run_pair``, except that an armed attempt (:func:`_armed`) ends its worker process at
    once (``os._exit``: no exception, no clean-up — a worker killed mid-unit)."""
    import os

    from diphorm.core.pipeline import run_pair

    out = run_pair(task)
    if _armed(task):      # the pair is computed, but its worker dies before returning it
        os._exit(3)
    return out


def failing_unit(task):
    """``run_pair``, except that an armed attempt raises (a bug in the unit)."""
    from diphorm.core.pipeline import run_pair

    if _armed(task):
        raise RuntimeError(f"test hook: {task.ref_image} → {task.later_image} raises")
    return run_pair(task)
