"""Ingestion from a folder source: catalogue, nothing twice, quarantine with reasons."""

from __future__ import annotations

import datetime as dt
import json

from acq_helpers import H, W, jpeg_bytes

from diphorm.core.acquisition import ingest_site
from diphorm.core.store import open_site_store
from diphorm.core.store._acquisition import catalogue

NOW = dt.datetime(2023, 11, 1, 12, 0, tzinfo=dt.timezone.utc)
FOLDER = '[[sources]]\ncamera = "cam1"\ntype = "folder"\npath = "incoming/cam1"\n'


def _fill(folder, photos):
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in photos.items():
        (folder / name).write_bytes(data)


def test_bad_photos_are_quarantined_and_the_day_goes_on(make_site):
    site = make_site([FOLDER + 'time_pattern = "CAM1_%Y%m%d_%H%M%S.jpg"\n'])
    good = jpeg_bytes(dt.datetime(2023, 10, 30, 10, 30), seed=1)
    photos = {
        "CAM1_20231030_103000.jpg": good,
        "CAM1_20231030_133000.jpg": jpeg_bytes(dt.datetime(2023, 10, 30, 13, 30), seed=2),
        "CAM1_20231030_163000.jpg": jpeg_bytes(None, seed=3),   # time from the name
        "CAM1_20231030_073000.jpg": b"\xff\xd8" + b"garbage" * 20 + b"\xff\xd9",
        "CAM1_20231030_080000.jpg": good[: len(good) // 2],
        "IMG_0001.jpg": jpeg_bytes(None, seed=4),                # no EXIF, name no match
        "CAM1_20231030_090000.jpg": jpeg_bytes(dt.datetime(2023, 10, 30, 9, 0),
                                               size=(W * 2, H), seed=5),
        "CAM1_20231030_120000.jpg": jpeg_bytes(dt.datetime(2024, 1, 1, 12, 0), seed=6),
        "CAM1_20231030_103001.jpg": good,                        # same content, other name
        "readme.txt": b"not a photo",
    }
    _fill(site.root / "incoming" / "cam1", photos)
    with open_site_store(site) as store:
        rep = ingest_site(site, store, now=NOW)
        rows = {r["name"]: r for r in catalogue(store)}
    ok = {r["name"] for r in rows.values() if r["status"] == "ok"}
    assert ok == {"CAM1_20231030_103000.jpg", "CAM1_20231030_133000.jpg",
                  "CAM1_20231030_163000.jpg"}
    reasons = {q["name"]: q["reason"] for q in rep.quarantined}
    assert reasons["CAM1_20231030_073000.jpg"].startswith("corrupt")
    assert reasons["CAM1_20231030_080000.jpg"].startswith("truncated")
    assert reasons["IMG_0001.jpg"].startswith("no capture time")
    assert reasons["CAM1_20231030_090000.jpg"].startswith("wrong size")
    assert reasons["CAM1_20231030_120000.jpg"].startswith("capture time in the future")
    assert reasons["CAM1_20231030_103001.jpg"].startswith("duplicate")
    assert [r["name"] for r in rep.refused] == ["'readme.txt'"]
    # every photo is where its row says, originals byte-identical, quarantine separate
    for name, r in rows.items():
        p = site.root / r["path"]
        assert p.read_bytes() == photos[name]
        assert r["path"].startswith("images/cam1/" if r["status"] == "ok" else "quarantine/")
    assert rows["CAM1_20231030_103000.jpg"]["time_utc"] == "2023-10-30T09:30:00Z"
    assert rows["CAM1_20231030_103000.jpg"]["local_day"] == "2023-10-30"
    assert rows["CAM1_20231030_163000.jpg"]["time_source"] == "name"
    assert rows["CAM1_20231030_103000.jpg"]["width"] == W
    assert rows["CAM1_20231030_103000.jpg"]["source"] == "folder incoming/cam1"
    assert not list((site.root / "images" / "cam1").glob(".*"))      # no temporary left


def test_second_run_fetches_nothing_and_new_photos_arrive(make_site):
    site = make_site([FOLDER])
    inc = site.root / "incoming" / "cam1"
    _fill(inc, {f"CAM1_2023103{d}_103000.jpg": jpeg_bytes(dt.datetime(2023, 10, 30 + d, 10, 30),
                                                          seed=d) for d in (0, 1)})
    with open_site_store(site) as store:
        first = ingest_site(site, store, now=NOW + dt.timedelta(days=3))
        again = ingest_site(site, store, now=NOW + dt.timedelta(days=3))
        _fill(inc, {"CAM1_20231102_103000.jpg": jpeg_bytes(dt.datetime(2023, 11, 2, 10, 30),
                                                           seed=9)})
        third = ingest_site(site, store, now=NOW + dt.timedelta(days=3))
        n = len(catalogue(store))
    assert (len(first.new), first.skipped) == (2, 0)
    assert (len(again.new), again.skipped, again.quarantined) == (0, 2, [])
    assert (len(third.new), third.skipped) == (1, 2)
    assert n == 3


def test_after_download_move(make_site):
    site = make_site([FOLDER + 'after_download = "move"\nmove_to = "done"\n'])
    inc = site.root / "incoming" / "cam1"
    _fill(inc, {"CAM1_20231030_103000.jpg": jpeg_bytes(dt.datetime(2023, 10, 30, 10, 30))})
    with open_site_store(site) as store:
        rep = ingest_site(site, store, now=NOW)
    assert len(rep.new) == 1
    assert not (inc / "CAM1_20231030_103000.jpg").exists()
    assert (inc / "done" / "CAM1_20231030_103000.jpg").is_file()
    assert (site.root / "images" / "cam1" / "CAM1_20231030_103000.jpg").is_file()


def test_store_tables_are_listed_for_qgis(make_site):
    site = make_site([FOLDER])
    with open_site_store(site) as store:
        listed = {r["table_name"] for r in store.query(
            "SELECT table_name FROM gpkg_contents WHERE data_type = 'attributes'")}
        assert store.schema_version >= 2
    assert {"images", "ratings", "selections", "gaps"} <= listed


def test_cli_ingest_json(make_site, capsys):
    from diphorm.core.cli import main

    site = make_site([FOLDER])
    _fill(site.root / "incoming" / "cam1",
          {"CAM1_20231030_103000.jpg": jpeg_bytes(dt.datetime(2023, 10, 30, 10, 30))})
    assert main(["ingest", str(site.root), "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [n["name"] for n in out["new"]] == ["CAM1_20231030_103000.jpg"]
    assert main(["ingest", str(site.file), "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["new"] == [] and out["skipped"] == 1
    assert main(["ingest", str(site.root / "nope"), "--json", "--quiet"]) == 2
