"""Store schema version 2 and its queries: the photo catalogue, ratings, daily selections, gaps.

Tables (issue 8; times are ISO-8601 UTC text ``YYYY-MM-DDTHH:MM:SSZ``, local days
``YYYY-MM-DD`` in the site's time zone):

``images``
    One row per photo that reached the site, ingested (``status = 'ok'``, ``path`` under
    ``images/<camera>/``) or refused (``'quarantined'``, ``path`` under
    ``quarantine/<camera>/``, ``reason`` says why). ``UNIQUE(camera, name)``: a photo is
    never catalogued twice.
``ratings``
    The quality rating 1–5 of an ingested photo, its reason, the method (``rules``,
    ``model``, ``onnx``) and the measures (JSON) it was decided on.
``selections``
    The photos kept per camera and local day (``rank`` 0 = the day's photo, 1 the next best…).
``gaps``
    Camera-days with photos but none usable, with the count of each reason (JSON).

This module is the only place that speaks SQL to these tables; the acquisition and quality
stages call the functions below.
"""

from __future__ import annotations

import json
from typing import Iterable

__all__ = ["apply_v2", "catalogue", "add_images", "rated_images", "unrated_images",
           "save_ratings", "save_selection", "load_selection"]

_TABLES = (
    ("images", "Photo catalogue: camera, name, capture time (UTC), local day, size, SHA-256, "
               "source, status (ok/quarantined) and reason"),
    ("ratings", "Quality rating 1-5 of each photo with its reason, method and measures"),
    ("selections", "Photos selected per camera and local day (rank 0 = best)"),
    ("gaps", "Camera-days without a usable photo, with the reasons of their photos"),
)


def apply_v2(conn) -> None:
    """Migration 2: create the acquisition/quality tables and list them for QGIS."""
    from ._dialect import register_attributes

    conn.execute("""CREATE TABLE images (
        id INTEGER PRIMARY KEY,
        camera TEXT NOT NULL,
        name TEXT NOT NULL,
        path TEXT NOT NULL,
        time_utc TEXT,
        local_day TEXT,
        width INTEGER,
        height INTEGER,
        size_bytes INTEGER NOT NULL,
        sha256 TEXT NOT NULL,
        source TEXT NOT NULL,
        status TEXT NOT NULL CHECK (status IN ('ok', 'quarantined')),
        reason TEXT,
        time_source TEXT,
        ingested_utc TEXT NOT NULL,
        UNIQUE (camera, name))""")
    conn.execute("CREATE INDEX images_camera_time ON images(camera, time_utc)")
    conn.execute("""CREATE TABLE ratings (
        image_id INTEGER PRIMARY KEY REFERENCES images(id),
        rating INTEGER NOT NULL CHECK (rating BETWEEN 1 AND 5),
        reason TEXT NOT NULL,
        method TEXT NOT NULL,
        measures TEXT,
        rated_utc TEXT NOT NULL)""")
    conn.execute("""CREATE TABLE selections (
        camera TEXT NOT NULL,
        day TEXT NOT NULL,
        rank INTEGER NOT NULL,
        image_id INTEGER NOT NULL REFERENCES images(id),
        rating INTEGER NOT NULL,
        PRIMARY KEY (camera, day, rank))""")
    conn.execute("""CREATE TABLE gaps (
        camera TEXT NOT NULL,
        day TEXT NOT NULL,
        reasons TEXT NOT NULL,
        PRIMARY KEY (camera, day))""")
    for table, description in _TABLES:
        register_attributes(conn, table, description)


_IMAGE_COLUMNS = ("camera", "name", "path", "time_utc", "local_day", "width", "height",
                  "size_bytes", "sha256", "source", "status", "reason", "time_source",
                  "ingested_utc")


def catalogue(store, camera: str | None = None, status: str | None = None) -> list[dict]:
    """Rows of ``images`` (dicts), ordered by camera, capture time and name."""
    sql, args = "SELECT * FROM images", []
    where = []
    if camera is not None:
        where.append("camera = ?")
        args.append(camera)
    if status is not None:
        where.append("status = ?")
        args.append(status)
    if where:
        sql += " WHERE " + " AND ".join(where)
    sql += " ORDER BY camera, time_utc, name"
    return [dict(r) for r in store.query(sql, tuple(args))]


def add_images(store, records: Iterable[dict]) -> list[int]:
    """Insert catalogue rows in one transaction; returns their ids.

    A row whose (camera, name) is already catalogued is not inserted again (its id is
    returned): ingestion can be interrupted and run again.
    """
    ids = []
    cols = ", ".join(_IMAGE_COLUMNS)
    marks = ", ".join("?" for _ in _IMAGE_COLUMNS)
    with store.transaction() as conn:
        for rec in records:
            conn.execute(f"INSERT OR IGNORE INTO images ({cols}) VALUES ({marks})",
                         tuple(rec.get(c) for c in _IMAGE_COLUMNS))
            ids.append(conn.execute("SELECT id FROM images WHERE camera = ? AND name = ?",
                                    (rec["camera"], rec["name"])).fetchone()[0])
    return ids


def unrated_images(store) -> list[dict]:
    """Ingested photos (status ok) without a rating, by camera and time."""
    return [dict(r) for r in store.query(
        "SELECT i.* FROM images i LEFT JOIN ratings r ON r.image_id = i.id "
        "WHERE i.status = 'ok' AND r.image_id IS NULL ORDER BY i.camera, i.time_utc, i.name")]


def rated_images(store, camera: str | None = None) -> list[dict]:
    """Ingested photos with their rating (``rating``, ``reason``, ``method``, ``measures``
    decoded from JSON), by camera and time."""
    sql = ("SELECT i.*, r.rating, r.reason AS rating_reason, r.method, r.measures, r.rated_utc "
           "FROM images i JOIN ratings r ON r.image_id = i.id WHERE i.status = 'ok'")
    args: tuple = ()
    if camera is not None:
        sql += " AND i.camera = ?"
        args = (camera,)
    out = []
    for r in store.query(sql + " ORDER BY i.camera, i.time_utc, i.name", args):
        d = dict(r)
        d["measures"] = json.loads(d["measures"]) if d["measures"] else {}
        out.append(d)
    return out


def save_ratings(store, ratings: Iterable[dict]) -> None:
    """Insert or replace ratings (``image_id, rating, reason, method, measures, rated_utc``)
    in one transaction."""
    from ._dialect import upsert

    with store.transaction() as conn:
        for r in ratings:
            upsert(conn, "ratings", ("image_id", "rating", "reason", "method", "measures",
                                     "rated_utc"), ("image_id",),
                   (r["image_id"], int(r["rating"]), r["reason"], r["method"],
                    json.dumps(r.get("measures") or {}, sort_keys=True), r["rated_utc"]))


def save_selection(store, selected: Iterable[dict], gaps: Iterable[dict],
                   clear_days: Iterable[tuple] = ()) -> None:
    """Replace the selections and gaps of the camera-days given, in one transaction.

    ``selected``: dicts with ``camera, day, rank, image_id, rating``; ``gaps``: dicts with
    ``camera, day, reasons`` (a dict of reason → count); ``clear_days``: further
    ``(camera, day)`` whose rows are removed. A camera-day is either selected or a gap:
    writing one removes the other.
    """
    selected, gaps = list(selected), list(gaps)
    days = {(s["camera"], s["day"]) for s in selected} | {(g["camera"], g["day"]) for g in gaps}
    days |= set(clear_days)
    with store.transaction() as conn:
        for cam, day in days:
            conn.execute("DELETE FROM selections WHERE camera = ? AND day = ?", (cam, day))
            conn.execute("DELETE FROM gaps WHERE camera = ? AND day = ?", (cam, day))
        for s in selected:
            conn.execute("INSERT INTO selections (camera, day, rank, image_id, rating) "
                         "VALUES (?, ?, ?, ?, ?)",
                         (s["camera"], s["day"], int(s["rank"]), s["image_id"],
                          int(s["rating"])))
        for g in gaps:
            conn.execute("INSERT INTO gaps (camera, day, reasons) VALUES (?, ?, ?)",
                         (g["camera"], g["day"], json.dumps(g["reasons"], sort_keys=True)))


def load_selection(store) -> tuple[list[dict], list[dict]]:
    """All selections (joined with their photo: name, time_utc, path) and gaps, ordered."""
    sel = [dict(r) for r in store.query(
        "SELECT s.camera, s.day, s.rank, s.image_id, s.rating, i.name, i.time_utc, i.path "
        "FROM selections s JOIN images i ON i.id = s.image_id "
        "ORDER BY s.camera, s.day, s.rank")]
    gaps = []
    for r in store.query("SELECT camera, day, reasons FROM gaps ORDER BY camera, day"):
        d = dict(r)
        d["reasons"] = json.loads(d["reasons"])
        gaps.append(d)
    return sel, gaps
