"""diphorm:ingestphotos, diphorm:rateimages, diphorm:selectdailyimages through processing.run."""

from __future__ import annotations

import datetime as dt
import io
import json
import sqlite3

import numpy as np
import pytest

W, H = 320, 240


def _photo(local, fog=0.0, seed=0):
    """A JPEG of a fixed smooth texture (the same scene every time) with sensor noise;
    ``fog`` blends it toward grey airlight (Koschmieder, transmission 1 − fog)."""
    import cv2
    import piexif

    base = np.random.default_rng(7).random((H, W)).astype(np.float32)
    base = cv2.GaussianBlur(base, (0, 0), 1.5)
    base = (base - base.min()) / (base.max() - base.min())
    noise = np.random.default_rng(seed).normal(0, 0.01, base.shape).astype(np.float32)
    rgb = np.dstack([base * 0.8, base, base * 0.9])          # a coloured scene
    rgb = rgb * (1 - fog) + 0.8 * fog + noise[..., None]      # grey airlight
    img = np.clip(rgb * 255, 0, 255).astype(np.uint8)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 95])
    exif = {"Exif": {piexif.ExifIFD.DateTimeOriginal: local.strftime("%Y:%m:%d %H:%M:%S")
                     .encode()}}
    out = io.BytesIO()
    piexif.insert(piexif.dump(exif), buf.tobytes(), out)
    return out.getvalue()


@pytest.fixture
def site(tmp_path):
    root = tmp_path / "site"
    (root / "cameras").mkdir(parents=True)
    (root / "cameras" / "cam1.json").write_text(json.dumps({"width": W, "height": H}))
    (root / "site.toml").write_text(
        'crs = "EPSG:32633"\ntimezone = "Europe/Rome"\n[[cameras]]\nid = "cam1"\n'
        'file = "cameras/cam1.json"\n[[sources]]\ncamera = "cam1"\ntype = "folder"\n'
        'path = "incoming"\n')
    inc = root / "incoming"
    inc.mkdir()
    photos = {"C_20231030_103000.jpg": _photo(dt.datetime(2023, 10, 30, 10, 30), seed=1),
              "C_20231030_133000.jpg": _photo(dt.datetime(2023, 10, 30, 13, 30), seed=2),
              "C_20231031_103000.jpg": _photo(dt.datetime(2023, 10, 31, 10, 30), fog=0.85,
                                              seed=3),
              "C_20231101_103000.jpg": _photo(dt.datetime(2023, 11, 1, 10, 30), seed=4),
              "C_20231101_133000.jpg": b"\xff\xd8broken"}
    for name, data in photos.items():
        (inc / name).write_bytes(data)
    return root


def _features(layer_id, context_layer=None):
    from qgis.core import QgsVectorLayer

    layer = layer_id if isinstance(layer_id, QgsVectorLayer) else QgsVectorLayer(layer_id)
    rows = [{f.name(): feat[f.name()] for f in layer.fields()} for feat in layer.getFeatures()]
    names = [f.name() for f in layer.fields()]
    del layer
    return names, rows


def test_ingest_rate_select(run_alg, site, tmp_path):
    toml = str(site / "site.toml")
    res = run_alg("diphorm:ingestphotos", {"SITE": toml})
    assert (res["NEW"], res["SKIPPED"], res["QUARANTINED"]) == (4, 0, 1)
    assert res["STORE"].endswith("diphorm.gpkg")
    again = run_alg("diphorm:ingestphotos", {"SITE": toml})
    assert (again["NEW"], again["SKIPPED"]) == (0, 5)      # the quarantined one too

    out = str(tmp_path / "ratings.gpkg")
    res = run_alg("diphorm:rateimages", {"SITE": toml, "OUTPUT": out})
    assert (res["RATED"], res["UNUSABLE"]) == (4, 1)
    names, rows = _features(res["OUTPUT"])
    assert {"camera", "image", "time_utc", "rating", "reason", "ncc_share",
            "haze_excess"} <= set(names)
    by = {r["image"]: r for r in rows}
    assert (by["C_20231031_103000.jpg"]["rating"], by["C_20231031_103000.jpg"]["reason"]) == (
        1, "fog")
    for n in ("C_20231030_103000.jpg", "C_20231030_133000.jpg", "C_20231101_103000.jpg"):
        assert by[n]["rating"] >= 4 and by[n]["ncc_share"] > 0.9
    assert by["C_20231030_103000.jpg"]["time_utc"] == "2023-10-30T09:30:00Z"
    # the same ratings are in the store
    con = sqlite3.connect(site / "diphorm.gpkg")
    stored = dict(con.execute("SELECT i.name, r.rating FROM ratings r JOIN images i "
                              "ON i.id = r.image_id").fetchall())
    con.close()
    assert stored == {n: r["rating"] for n, r in by.items()}

    res = run_alg("diphorm:selectdailyimages", {"SITE": toml,
                                                "OUTPUT": str(tmp_path / "sel.gpkg"),
                                                "GAPS": str(tmp_path / "gaps.gpkg")})
    assert (res["SELECTED"], res["GAP_DAYS"]) == (2, 1)
    _, sel = _features(res["OUTPUT"])
    assert sorted((r["day"], r["rank"]) for r in sel) == [("2023-10-30", 0), ("2023-11-01", 0)]
    _, gaps = _features(res["GAPS"])
    assert gaps[0]["day"] == "2023-10-31" and json.loads(gaps[0]["reasons"]) == {"fog": 1}


def test_rate_a_folder_without_site(run_alg, site, tmp_path):
    res = run_alg("diphorm:rateimages", {"FOLDER": str(site / "incoming"),
                                         "PATTERN": "C_2023103*.jpg",
                                         "OUTPUT": str(tmp_path / "r.gpkg")})
    assert (res["RATED"], res["UNUSABLE"]) == (3, 1)
    assert not (site / "diphorm.gpkg").exists()


def test_site_or_folder_is_required(run_alg, tmp_path):
    from qgis.core import QgsProcessingException

    with pytest.raises(QgsProcessingException, match="either a site file or a folder"):
        run_alg("diphorm:rateimages", {"OUTPUT": str(tmp_path / "r.gpkg")})
