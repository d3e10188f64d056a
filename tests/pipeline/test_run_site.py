"""``diphorm run`` end to end on a week-long tiny site: incremental, kill-safe, bad input."""

from __future__ import annotations

import datetime as dt
import json
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from diphorm.core.cli import main

from .helpers import assert_same_record, canonical_record, copy_site


def canonical_store(path) -> dict:
    """Every table of the GeoPackage store at ``path`` as :func:`helpers.canonical_record`
    gives it (sorted rows, no row ids, natural keys, volatile columns out, the site folder's
    path replaced): two stores with the same record compare equal."""
    from diphorm.core.store import Store

    with Store.open(path, create=False) as store:
        return canonical_record(store, path.parent)


def _run_cli(site_dir, *extra):
    rc = main(["run", str(site_dir), "--json", "--quiet", "--workers", "1", *extra])
    assert rc == 0
    return rc


@pytest.fixture
def site_copy(week_site, tmp_path):
    site = copy_site(week_site, tmp_path / "site")
    # these tests are about the run's bookkeeping, not the rating (tests/quality checks that):
    # every day with a photo is usable, so that the days and pairs do not hang on the rules
    toml = site / "site.toml"
    toml.write_text(toml.read_text().replace("min_rating = 3", "min_rating = 1"))
    return site


def test_a_run_then_a_second_run_that_does_nothing(site_copy, capsys):
    _run_cli(site_copy)
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(s) >= {"days", "pairs", "gaps", "warnings", "seconds"}
    assert s["days"] >= 3 and s["pairs"] >= 2
    assert all(set(g) >= {"camera", "day", "reason"} for g in s["gaps"])
    first = canonical_store(site_copy / "diphorm.gpkg")
    assert first["series"] and first["pairs"]
    _run_cli(site_copy)
    s2 = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert s2["pairs"] == 0
    assert_same_record(canonical_store(site_copy / "diphorm.gpkg"), first)
    assert (site_copy / "logs" / "run.log").is_file()


def test_a_new_day_costs_one_day(site_copy, capsys, monkeypatch):
    """Photos of the last day arrive later: the second run computes only the new pairs, and
    prepares only the new photo (its partners' prepared pixels were kept by the first run)."""
    from diphorm.core.pipeline import _unit

    incoming = site_copy / "incoming" / "cam1"
    later = sorted(incoming.glob("*.jpg"))[-2:]
    hold = site_copy.parent / "held"
    hold.mkdir()
    for p in later:
        shutil.move(str(p), hold / p.name)
    _run_cli(site_copy, "--pairing", "network", "--k", "2")
    capsys.readouterr()
    kept = site_copy / "cache" / "photos" / "cam1"
    # the prepared photos the next day's pairs use (the last k = 2) are kept, no others
    assert len(list(kept.glob("*.npy"))) == 2
    for p in hold.iterdir():
        shutil.move(str(p), incoming / p.name)
    prepared = []
    real = _unit._prepare_photo
    monkeypatch.setattr(_unit, "_prepare_photo",
                        lambda key, *a: prepared.append(key[0]) or real(key, *a))
    _run_cli(site_copy, "--pairing", "network", "--k", "2")
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert 1 <= s["pairs"] <= 2     # the new photo with its previous k = 2
    # the new day's photo alone is decoded and undistorted: its partners were kept (one
    # worker thread here: the units ran in this process)
    assert len(prepared) == 1 and Path(prepared[0]).name in {p.name for p in later}, prepared
    assert len(list(kept.glob("*.npy"))) == 2 and not list(kept.glob(".*"))
    # the series: the new date's rows and those the solve changed, not the whole record
    c = s["cameras"]["cam1"]
    assert 0 < c["series_rows_written"] < c["series_rows"], c
    # … and the store holds what writing the whole series gives
    incremental = canonical_store(site_copy / "diphorm.gpkg")
    (site_copy / "cache" / "series" / "cam1.npz").unlink()
    with sqlite3.connect(site_copy / "diphorm.gpkg") as conn:
        conn.execute("DELETE FROM diphorm_meta WHERE key = 'series:cam1'")
    conn.close()
    _run_cli(site_copy, "--pairing", "network", "--k", "2")
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert s["cameras"]["cam1"]["series_rows_written"] == c["series_rows"]
    assert_same_record(canonical_store(site_copy / "diphorm.gpkg"), incremental,
                       " written whole")


@pytest.mark.parametrize("window", [None, 4])
def test_killed_runs_resume_to_the_same_store(site_copy, tmp_path, window):
    """SIGKILL at random moments, several times, then a run to the end: the store equals the
    store of an uninterrupted run — same rows and values, no duplicate, nothing partial; also
    with a series window shorter than the week (``run.series_window`` = 4 of 7 dates, k = 3)."""
    if window is not None:
        toml = site_copy / "site.toml"
        toml.write_text(toml.read_text() + f"\n[run]\nseries_window = {window}\n"
                        if "[run]" not in toml.read_text() else toml.read_text().replace(
                            "[run]\n", f"[run]\nseries_window = {window}\n", 1))
    ref = copy_site(site_copy, tmp_path / "reference")
    _run_cli(ref)
    want = canonical_store(ref / "diphorm.gpkg")
    rng = random.Random(7)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON") or
           k == "PYTHONPATH"}
    cmd = [sys.executable, "-m", "diphorm.core.cli", "run", str(site_copy), "--quiet",
           "--json", "--workers", "1"]
    kills = 0
    for _ in range(5):
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env=env)
        time.sleep(rng.uniform(0.5, 3.0))
        if proc.poll() is None:
            proc.send_signal(signal.SIGKILL)
            kills += 1
        proc.wait()
    assert kills >= 2, "the run finished before it could be killed: make the site larger"
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    got = canonical_store(site_copy / "diphorm.gpkg")
    assert_same_record(got, want, " after the killed runs")
    # no half-written file is left behind
    assert not list(site_copy.rglob("*.tmp*"))


def _knock(photo, dx_px: float):
    """The camera knocked sideways: the photo shifted by ``dx_px``, its EXIF kept."""
    import cv2
    import numpy as np
    import piexif

    img = cv2.imread(str(photo))
    M = np.float32([[1, 0, dx_px], [0, 1, 0]])
    moved = cv2.warpAffine(img, M, (img.shape[1], img.shape[0]), borderMode=cv2.BORDER_REFLECT)
    ok, buf = cv2.imencode(".jpg", moved, [cv2.IMWRITE_JPEG_QUALITY, 92])
    assert ok
    exif = piexif.dump(piexif.load(str(photo)))
    tmp = photo.with_suffix(".tmp")
    piexif.insert(exif, buf.tobytes(), str(tmp))
    tmp.replace(photo)


def test_bad_input_is_recorded_and_the_run_goes_on(site_copy, capsys):
    """A corrupt photo, a camera knocked out of place, a missing surface file: each shows in
    the summary with its reason; the other days are processed."""
    incoming = site_copy / "incoming" / "cam1"
    photos = sorted(incoming.glob("*.jpg"))
    photos[1].write_bytes(photos[1].read_bytes()[: 2000])          # truncated JPEG
    for p in photos[6:8]:                      # both photos of a day: whichever is selected
        _knock(p, 24.0)                        # 24 px > stabilise.max_shift_px = 10
    (site_copy / "surfaces" / "scan_e1.laz").rename(site_copy / "scan_e1.moved")
    _run_cli(site_copy, "--pairing", "consecutive")
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    text = json.dumps(s)
    # the missing scan: its epoch's pairs are not computed, said with the file's name
    assert any(f.get("epoch") == "e1" and "scan_e1" in f["reason"] for f in s["failed"]), text
    # the knocked camera: its pairs are rejected with "recalibrate", the others computed
    day = photos[6].name[:13]                  # CAM1_YYYYMMDD
    assert any("recalibrate" in g["reason"] and day in g["reason"] for g in s["gaps"]), text
    assert s["pairs"] >= 2
    # the corrupt photo never reached the pairs: quarantined at ingestion, with its reason
    con = sqlite3.connect(site_copy / "diphorm.gpkg")
    status, reason = con.execute("SELECT status, reason FROM images WHERE name = ?",
                                 (photos[1].name,)).fetchone()
    con.close()
    assert status == "quarantined" and reason
    # … and the run's summary says so
    assert s["ingest"]["quarantined"] == 1
    assert any(photos[1].name in w["warning"] and "quarantined" in w["warning"]
               for w in s["warnings"]), s["warnings"]


def _add_second_camera(site_dir):
    """cam2: the same camera model and photos under other names (a second camera of the site,
    processed independently)."""
    text = (site_dir / "site.toml").read_text()
    shutil.copy(site_dir / "cameras" / "cam1.json", site_dir / "cameras" / "cam2.json")
    src = site_dir / "incoming" / "cam1"
    dst = site_dir / "incoming" / "cam2"
    dst.mkdir()
    for p in sorted(src.glob("*.jpg")):
        shutil.copy(p, dst / p.name.replace("CAM1_", "CAM2_"))
    cam_block = text.split("[[cameras]]", 1)[1].split("[[", 1)[0]
    src_block = text.split("[[sources]]", 1)[1].split("[[", 1)[0]
    cam2 = cam_block.replace('"cam1"', '"cam2"').replace("cameras/cam1.json", "cameras/cam2.json")
    cam2 = cam2.replace('images = "images/cam1"', 'images = "images/cam2"')
    src2 = src_block.replace('"cam1"', '"cam2"').replace("incoming/cam1", "incoming/cam2")
    text = text.replace("[[sources]]", "[[cameras]]" + cam2 + "[[sources]]" + src2
                        + "[[sources]]", 1)
    (site_dir / "site.toml").write_text(text)


def test_two_cameras_are_processed_independently_and_tagged(site_copy, capsys):
    _add_second_camera(site_copy)
    _run_cli(site_copy, "--pairing", "consecutive")
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(s["cameras"]) == {"cam1", "cam2"}
    con = sqlite3.connect(site_copy / "diphorm.gpkg")
    per_cam = dict(con.execute("SELECT camera, count(*) FROM series GROUP BY camera"))
    a = con.execute("SELECT node_id, time_utc, de_mm FROM series WHERE camera = 'cam1' "
                    "ORDER BY node_id, time_utc").fetchall()
    b = con.execute("SELECT node_id, time_utc, de_mm FROM series WHERE camera = 'cam2' "
                    "ORDER BY node_id, time_utc").fetchall()
    con.close()
    assert per_cam["cam1"] == per_cam["cam2"] > 0
    # the same photos under another camera id give the same numbers
    assert a == b


def test_evaluate_and_export_read_the_run(site_copy, capsys):
    """After a run: evaluate reports every RTS target and ROI against the truth; export writes
    the products of the record from the store (the run wrote them too, but the node series
    file: its layer is the store's view)."""
    _run_cli(site_copy, "--pairing", "reference")
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    products = s["cameras"]["cam1"]["products"]
    assert {"map_raster", "arrows", "report_pdf"} <= set(products)
    assert "series" not in products and not list(Path(products["folder"]).glob("node_series*"))
    assert main(["evaluate", str(site_copy), "--json"]) == 0
    ev = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(ev) >= {"targets", "rois", "stable_mm", "stable_px"}
    measured = [t for t in ev["targets"].values() if "rmse_mm" in t]
    assert measured and all(t["gsd_mm"] > 0 and t["n"] >= 1 for t in measured)
    # the synthetic site holds its stable ROI out of the motion fit: the control zone exists
    assert ev["stable_px"] is not None
    # the weights apply to the targets' means only: the ROIs' plain means are the same
    assert ev["weights"] == "sigma"
    assert main(["evaluate", str(site_copy), "--json", "--weights", "equal"]) == 0
    eq = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert eq["weights"] == "equal" and eq["rois"] == ev["rois"]
    assert {k: t["nodes"] for k, t in eq["targets"].items()} == {
        k: t["nodes"] for k, t in ev["targets"].items()}
    # export on its own, a sub-period, a few products
    out = site_copy / "exported"
    assert main(["export", str(site_copy), "--what", "arrows,series", "--out", str(out),
                 "--json"]) == 0
    ex = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    gpd = pytest.importorskip("geopandas")
    arrows = gpd.read_file(ex["products"]["cam1"]["arrows"])
    assert arrows.crs.to_epsg() == 32633 and len(arrows) > 0
    series = gpd.read_file(ex["products"]["cam1"]["series"], layer="node_series")
    assert len(series) == len(gpd.read_file(site_copy / "diphorm.gpkg", layer="node_series"))
    # a site without truth cannot be evaluated: a user error naming the file
    toml = site_copy / "site.toml"
    text = toml.read_text()
    toml.write_text(text[: text.index("[truth]")] + text[text.index("[generator]"):])
    assert main(["evaluate", str(site_copy)]) == 2
    assert "[truth]" in capsys.readouterr().err


def test_a_daily_run_replaces_the_previous_runs_products(site_copy, capsys):
    """Each day's run writes the whole record's products in a new folder (one day longer):
    the previous run's folder goes once the new one is complete (50–60 MB a day at 18 MP),
    a folder the user exported is kept, and ``run.keep_products = "all"`` keeps every one."""
    root = site_copy / "products" / "cam1"
    _run_cli(site_copy, "--pairing", "consecutive", "--to", "2023-10-13")
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    folder1 = Path(first["cameras"]["cam1"]["products"]["folder"])
    assert folder1.parent == root and (folder1 / f"arrows_{folder1.name}.gpkg").is_file()
    assert main(["export", str(site_copy), "--from", "2023-10-11", "--to", "2023-10-12",
                 "--what", "arrows", "--json"]) == 0
    user = Path(json.loads(capsys.readouterr().out.strip().splitlines()[-1])
                ["products"]["cam1"]["folder"])
    _run_cli(site_copy, "--pairing", "consecutive", "--to", "2023-10-14")
    second = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    folder2 = Path(second["cameras"]["cam1"]["products"]["folder"])
    assert folder2 != folder1 and (folder2 / f"arrows_{folder2.name}.gpkg").is_file()
    assert sorted(p.name for p in root.iterdir()) == sorted([folder2.name, user.name])
    toml = site_copy / "site.toml"
    toml.write_text(toml.read_text().replace("[run]\n", '[run]\nkeep_products = "all"\n', 1))
    _run_cli(site_copy, "--pairing", "consecutive")
    third = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    folder3 = Path(third["cameras"]["cam1"]["products"]["folder"])
    assert folder3 != folder2
    assert {folder2.name, folder3.name, user.name} == {p.name for p in root.iterdir()}
    # a wrong value names the key and what it takes
    toml.write_text(toml.read_text().replace('keep_products = "all"', 'keep_products = "none"'))
    assert main(["run", str(site_copy), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "keep_products" in err and '"latest" or "all"' in err


def test_a_daily_runs_products_equal_an_export_of_the_record(site_copy, capsys):
    """The next day's run writes what ``diphorm export`` writes for the same record: every
    layer row for row, every raster cell for cell, the CSVs and styles — but the node series
    file, which only the export writes (the run's series layer is the store's view
    ``node_series``; tests/store/test_series_view.py compares the two)."""
    import numpy as np
    import pandas as pd
    import rasterio

    gpd = pytest.importorskip("geopandas")
    _run_cli(site_copy, "--pairing", "reference", "--to", "2023-10-12")
    capsys.readouterr()
    _run_cli(site_copy, "--pairing", "reference", "--to", "2023-10-13")
    run = Path(json.loads(capsys.readouterr().out.strip().splitlines()[-1])
               ["cameras"]["cam1"]["products"]["folder"])
    out = site_copy / "exported"
    # the run made every product in its own process, the export with a helper process
    assert main(["export", str(site_copy), "--out", str(out), "--json", "--quiet",
                 "--workers", "2"]) == 0
    ex = Path(json.loads(capsys.readouterr().out.strip().splitlines()[-1])
              ["products"]["cam1"]["folder"])
    assert ex.name == run.name
    names = sorted(p.name for p in run.iterdir() if not p.name.startswith("."))
    exported = sorted(p.name for p in ex.iterdir() if not p.name.startswith("."))
    assert sorted(set(exported) - set(names)) == [f"node_series_{ex.name}.gpkg",
                                                  f"node_series_{ex.name}.qml"]
    assert set(names) < set(exported)
    for name in names:
        a, b = run / name, ex / name
        if name.endswith(".gpkg"):
            con = sqlite3.connect(a)
            layers = [r[0] for r in con.execute("SELECT table_name FROM gpkg_contents WHERE "
                                                "data_type = 'features'")]
            con.close()
            for layer in layers:
                ga, gb = (gpd.read_file(f, layer=layer) for f in (a, b))
                keys = [c for c in ("node_id", "time_utc", "roi", "level_mm")
                        if c in ga.columns]
                ga, gb = (g.sort_values(keys, kind="stable").reset_index(drop=True)
                          for g in (ga, gb))
                pd.testing.assert_frame_equal(pd.DataFrame(ga.drop(columns="geometry")),
                                              pd.DataFrame(gb.drop(columns="geometry")),
                                              check_exact=True, obj=f"{name}:{layer}")
                assert list(ga.geometry.to_wkb()) == list(gb.geometry.to_wkb()), name
        elif name.endswith(".tif"):
            with rasterio.open(a) as ra, rasterio.open(b) as rb:
                assert np.array_equal(ra.read(), rb.read()), name
        elif name.endswith((".csv", ".qml")):
            assert a.read_text() == b.read_text(), name
        elif name.endswith(".png"):         # drawn by the same matplotlib, pixel for pixel
            assert a.read_bytes() == b.read_bytes(), name
    assert not [p.name for p in ex.iterdir() if p.name.startswith(".")]


def _meta(site_dir, key):
    from diphorm.core.store import Store

    with Store.open(site_dir / "diphorm.gpkg", create=False) as store:
        return store.meta(key)


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_figure_that_cannot_be_written_is_a_warning_and_the_products_are_not_done(
        site_copy, capsys, workers):
    """A part of the products fails (here the RTS figure: a folder holds its name), in this
    process or in the helper process: the run ends ok with a warning naming the part, the
    products are not marked written (the next run makes them again) and no temporary file
    is left; once the obstacle is gone the next run writes them."""
    _run_cli(site_copy, "--pairing", "consecutive", "--to", "2023-10-12")
    capsys.readouterr()
    folder = site_copy / "products" / "cam1" / "20231010_20231013"
    (folder / "rts_comparison_20231010_20231013.png").mkdir(parents=True)
    assert main(["run", str(site_copy), "--json", "--quiet", "--workers", workers,
                 "--pairing", "consecutive", "--to", "2023-10-13"]) == 0
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    warned = [w["warning"] for w in s["warnings"] if "products not written" in w["warning"]]
    assert len(warned) == 1 and warned[0].startswith("products not written: rts figure: ")
    assert _meta(site_copy, "products:cam1") != _meta(site_copy, "series:cam1")
    assert not [p.name for p in folder.iterdir() if p.name.startswith(".")]
    # the other parts were finished (the report is the last: it waits for the figures)
    assert (folder / "map_20231010_20231013.png").is_file()
    (folder / "rts_comparison_20231010_20231013.png").rmdir()
    assert main(["run", str(site_copy), "--json", "--quiet", "--workers", workers,
                 "--pairing", "consecutive", "--to", "2023-10-13"]) == 0
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert not [w for w in s["warnings"] if "products not written" in w["warning"]]
    assert _meta(site_copy, "products:cam1") == _meta(site_copy, "series:cam1")
    assert (folder / "rts_comparison_20231010_20231013.png").is_file()


@pytest.mark.parametrize("window", [0, 3])
def test_the_products_read_the_series_from_the_runs_cache_as_from_the_store(site_copy, window):
    """The products read the run's series cache instead of the store's rows: the same frames
    row for row (collapse restarts included), the same period displacement from the few rows
    it needs as from the whole record, for periods on and between the dates; a cache that is
    not of the store's series (rows deleted behind its back, another key) is not used. With
    a window of 3 dates (k = 2) the cache holds the last dates only, and the earlier ones
    come from the store."""
    import pandas as pd

    from diphorm.core.analysis import period_displacement
    from diphorm.core.pipeline._series_source import SeriesSource
    from diphorm.core.site import load_site
    from diphorm.core.store import open_site_store

    toml = site_copy / "site.toml"
    text = toml.read_text()
    toml.write_text(text.replace("[run]\n", f"[run]\nseries_window = {window}\n", 1)
                    if "[run]\n" in text else text + f"\n[run]\nseries_window = {window}\n")
    _run_cli(site_copy, "--k", "2")
    site = load_site(site_copy)
    cache = site_copy / "cache" / "series" / "cam1.npz"
    with open_site_store(site) as store:
        src = SeriesSource(site, store, "cam1")
        assert src.from_cache
        assert (src._head_before is not None) == (window > 0)
        cache.rename(cache.with_name("aside.npz"))
        ref = SeriesSource(site, store, "cam1")
        cache.with_name("aside.npz").rename(cache)
        assert not ref.from_cache
        whole = ref.frame()
        assert whole["restart"].any() and whole["interpolated"].any()
        pd.testing.assert_frame_equal(src.frame(), whole, check_exact=True)
        assert src.current_epochs() == ref.current_epochs()
        assert len(set(src.current_epochs().values())) == 1
        t = src.times
        ids = np.unique(whole["node_id"])[::7]
        half = pd.Timedelta(hours=12)

        def same_as_the_store(got):
            pd.testing.assert_frame_equal(got.frame(), whole, check_exact=True)
            for a, b in ((t[0], t[-1]), (t[1], t[3]), (t[2] - half, t[-2] + half),
                         (t[-3], t[-1]), (t[0] - half, t[1]), (t[4], t[5]), (t[0], t[4]),
                         (t[1], t[5])):
                pd.testing.assert_frame_equal(got.frame(ids, a, b), ref.frame(ids, a, b),
                                              check_exact=True)
                few = got.period_rows(a, b)
                assert len(few) < len(whole)
                pd.testing.assert_frame_equal(period_displacement(few, a, b),
                                              period_displacement(whole, a, b),
                                              check_exact=True)

        same_as_the_store(src)
        if window == 0:
            # the cache of a windowed series holds the last dates only (from record index
            # `first` on): every split of this record, the collapse's date in the head too
            from diphorm.core.pipeline._run import _cache_series, _cached_series

            full = cache.read_bytes()
            c = _cached_series(cache, store.meta("series:cam1"))
            for first in range(1, len(t)):
                _cache_series(cache, store.meta("series:cam1"), str(c["pairing"]),
                              c["times"][first:].tolist(), c["vals"][first:],
                              c["flags"][first:], c["status_vocab"].tolist(),
                              c["epoch_vocab"].tolist(), first=first)
                split = SeriesSource(site, store, "cam1")
                assert split.from_cache and split._head_before == str(c["times"][first])
                same_as_the_store(split)
            cache.write_bytes(full)
        # a collapse recorded after the series: the store flags its nodes, the cache must too
        from diphorm.core.store import _monitoring as ms

        t_after = t[3].strftime("%Y-%m-%dT%H:%M:%SZ")
        assert ms.write_collapse(store, "cam1", {
            "time_before_utc": t[2].strftime("%Y-%m-%dT%H:%M:%SZ"), "time_after_utc": t_after,
            "area_px": 100, "drop": 0.5, "centroid_px": [10, 10], "bbox_px": [0, 0, 20, 20]},
            ids[:5])
        flagged = SeriesSource(site, store, "cam1")
        assert flagged.from_cache
        got = flagged.frame()
        assert (got["status"] == "collapse").sum() == 5 * sum(x >= t[3] for x in t)
        ref_rows = store.query("SELECT count(*) FROM series WHERE status = 'collapse'")[0][0]
        assert ref_rows == (got["status"] == "collapse").sum()
        cache.rename(cache.with_name("aside.npz"))
        pd.testing.assert_frame_equal(got, SeriesSource(site, store, "cam1").frame(),
                                      check_exact=True)
        cache.with_name("aside.npz").rename(cache)
        with store.transaction() as conn:
            conn.execute("DELETE FROM series WHERE node_id = 0")
        assert not SeriesSource(site, store, "cam1").from_cache
        store.set_meta("series:cam1", "another key")
        assert not SeriesSource(site, store, "cam1").from_cache


def test_the_progress_moves_through_the_products_too(site_copy):
    """The bar goes up to 100 % without going back, and the products (the last stage, 15 s at
    18 MP) have its last tenth instead of sitting at 100 % without a move."""
    from diphorm.core.pipeline import RunOptions, run_site
    from diphorm.core.site import load_site

    events = []
    run_site(load_site(site_copy), RunOptions(workers=1, pairing="consecutive",
                                              date_to=dt.date(2023, 10, 13)),
             progress=lambda p: events.append(("bar", p)),
             progress_text=lambda t: events.append(("text", t)))
    seen = [v for k, v in events if k == "bar"]
    assert seen[-1] == 100.0
    assert all(b >= a - 1e-9 for a, b in zip(seen, seen[1:]))
    at = events.index(("text", "cam1: products"))
    before = [v for k, v in events[:at] if k == "bar"]
    after = {v for k, v in events[at:] if k == "bar"}
    assert before and max(before) <= 90.0 + 1e-9
    assert len({v for v in after if 90.0 < v < 100.0}) >= 3, sorted(after)


def test_roi_levels_call_the_users_hook_once_per_change(site_copy, capsys, monkeypatch, tmp_path):
    """Thresholds low enough that every moving ROI is at 'attention': the run records the
    levels, passes each change as JSON to the hook the user set in their environment, and a
    second run with nothing new calls it no more."""
    got = tmp_path / "alerts.jsonl"
    hook = tmp_path / "hook.py"
    hook.write_text("import sys\nwith open(sys.argv[1], 'a') as f:\n"
                    "    f.write(sys.stdin.read().replace('\\n', ' ') + '\\n')\n")
    monkeypatch.setenv("DIPHORM_ALERT_COMMAND", f"{sys.executable} {hook} {got}")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))   # no user settings file
    toml = site_copy / "site.toml"
    toml.write_text(toml.read_text() + "\n[warning]\nvelocity_mm_d = { attention = 0.01 }\n"
                    "acceleration_mm_d2 = { alarm = 1000.0 }\nvelocity_window_days = 4.0\n")
    _run_cli(site_copy, "--pairing", "reference", "--no-products")
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    levels = {a["roi"]: a["level"] for a in s["alerts"]}
    assert "attention" in levels.values(), s["alerts"]
    sent = [json.loads(line) for line in got.read_text().splitlines()]
    assert sent and all(a["changed"] and a["level"] == "attention" for a in sent)
    assert {a["roi"] for a in sent} == {r for r, lv in levels.items() if lv == "attention"}
    con = sqlite3.connect(site_copy / "diphorm.gpkg")
    stored = con.execute("SELECT count(*) FROM alerts WHERE level = 'attention'").fetchone()[0]
    con.close()
    assert stored == len(sent)
    _run_cli(site_copy, "--pairing", "reference", "--no-products")
    capsys.readouterr()
    assert len(got.read_text().splitlines()) == len(sent)
    # a bad [warning] table is a user error that names the table and the key
    from diphorm.core.errors import ConfigError
    from diphorm.core.pipeline._warning import warning_thresholds
    from diphorm.core.site import load_site

    toml.write_text(toml.read_text().replace("attention = 0.01", "attention = -1"))
    with pytest.raises(ConfigError, match=r"\[warning\].*velocity_mm_d"):
        warning_thresholds(load_site(site_copy))


def test_stabilise_site_reports_the_motion_of_the_record(site_copy, capsys, tmp_path):
    """``diphorm stabilise SITE``: one row per selected photo after the first, from the
    store; without a run it says what to do."""
    assert main(["stabilise", str(site_copy), "--out", str(tmp_path / "m.csv")]) == 2
    assert "diphorm run" in capsys.readouterr().err
    _run_cli(site_copy, "--pairing", "network", "--k", "2", "--no-products")
    s = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert main(["stabilise", str(site_copy), "--out", str(tmp_path / "m.csv"), "--plot",
                 str(tmp_path / "m.png"), "--json"]) == 0
    m = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    import csv

    rows = list(csv.DictReader(open(tmp_path / "m.csv")))
    assert m["photos"] == len(rows) == s["days"] - 1
    ok = [r for r in rows if not r["error"]]
    assert ok and all(r["model"] == "rotation" and r["rx_deg"] != "" for r in ok)
    assert (tmp_path / "m.png").stat().st_size > 10_000


def test_a_second_run_of_the_same_site_is_refused(site_copy, capsys):
    """While one run holds the site's lock, another is a user error (exit 2) that says so."""
    fcntl = pytest.importorskip("fcntl")
    lock = site_copy / ".diphorm-run.lock"
    with open(lock, "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fh.write("pid 12345")
        fh.flush()
        assert main(["run", str(site_copy), "--quiet", "--workers", "1"]) == 2
        assert "another diphorm run" in capsys.readouterr().err
    # the lock released, the run goes
    _run_cli(site_copy, "--pairing", "consecutive", "--no-products")


def test_compare_and_export_compare_read_the_store(site_copy, capsys, tmp_path):
    """`diphorm compare SITE` takes DIPHORM's series from the store: against RTS positions
    built from one node's own stored series it finds no error; `export --what compare` puts
    the targets' IDW on the map raster's grid and DIPHORM − IDW beside it."""
    import numpy as np
    import pandas as pd

    from diphorm.core.cli.compare import store_series
    from diphorm.core.io.rasters import read_raster
    from diphorm.core.site import load_site

    _run_cli(site_copy, "--pairing", "reference")
    capsys.readouterr()
    site = load_site(site_copy)
    cam, series, nodes = store_series(site)
    ok = series[series["status"] == "ok"].groupby("node_id")["time_utc"].count()
    nid = int(ok.idxmax())                    # the node with the most usable dates
    node = nodes.set_index("node_id").loc[nid]
    s = series[(series["node_id"] == nid) & (series["status"] == "ok")]
    rts = pd.DataFrame({"target_id": "N1", "datetime": s["time_utc"].dt.strftime(
        "%Y-%m-%dT%H:%M:%S+00:00"), "E": node["x"] + s["de_mm"] / 1000.0,
        "N": node["y"] + s["dn_mm"] / 1000.0, "H": node["z"] + s["dz_mm"] / 1000.0})
    rts.to_csv(tmp_path / "node_rts.csv", index=False, float_format="%.6f")
    gpd = pytest.importorskip("geopandas")
    from shapely.geometry import Point

    gpd.GeoDataFrame({"id": ["N1"]}, geometry=[Point(node["x"], node["y"], node["z"])],
                     crs=site.crs).to_file(tmp_path / "node_target.gpkg")
    assert main(["compare", str(site_copy), "--targets", str(tmp_path / "node_target.gpkg"),
                 "--series", str(tmp_path / "node_rts.csv"), "--radius", "0.01",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    m = out["targets"]["N1"]
    assert set(out["overall"]) == {"rmse_mm", "bias_mm", "r", "n"} and out["camera"] == cam
    # the positions are written to 1 µm: the comparison of the node with itself to 0.01 mm
    assert m["n"] >= 2 and m["rmse_mm"] < 0.01 and abs(m["bias_mm"]) < 0.01
    # the site's own targets by default; a camera without a series is a user error
    assert main(["compare", str(site_copy), "--json"]) == 0
    dflt = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert dflt["source"] == f"store ({cam})" and dflt["overall"]["n"] > 0
    assert main(["compare", str(site_copy), "--camera", "nope"]) == 2
    assert "nope" in capsys.readouterr().err
    # export --what compare: the IDW raster on the map raster's grid and the difference
    assert main(["export", str(site_copy), "--what", "compare", "--out",
                 str(tmp_path / "exp"), "--json"]) == 0
    ex = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["products"][cam]
    # the map raster the IDW needs is written with its figure (the report's first)
    from matplotlib.image import imread

    assert imread(ex["map_png"]).shape[0] > 100
    bands, meta = read_raster(ex["map_raster"])
    idw, imeta = read_raster(ex["idw_tif"])
    diff, _ = read_raster(ex["idw_difference_tif"])
    assert imeta["geotransform"] == meta["geotransform"] and idw.shape[1:] == bands.shape[1:]
    assert imeta["crs"] == meta["crs"]
    mag = np.where(bands[4] == meta["nodata"], np.nan, bands[4])
    i = np.where(idw[0] == imeta["nodata"], np.nan, idw[0])
    d = np.where(diff[0] == imeta["nodata"], np.nan, diff[0])
    both = np.isfinite(mag) & np.isfinite(i)
    assert both.any() and np.allclose(d[both], (mag - i)[both], atol=1e-3)
    stats = json.loads(open(ex["compare_json"]).read())["idw"]["difference_statistics"]
    assert stats["n"] == int(both.sum())
    assert stats["mean_mm"] == pytest.approx(float(np.mean((mag - i)[both])), abs=1e-3)


def test_a_run_removes_what_killed_runs_left_half_written(tmp_path):
    """The temporary files of writers killed mid-way (cache and products, SQLite's journal
    of a half-written GeoPackage) go; finished files stay."""
    from types import SimpleNamespace

    from diphorm.core.pipeline._run import _clean_partial_files

    pair = tmp_path / "products" / "cam1" / "20231010_20231016"
    (tmp_path / "cache" / "undistort").mkdir(parents=True)
    pair.mkdir(parents=True)
    partial = [tmp_path / "cache" / "undistort" / ".maps.tmp4242.npz",
               pair / ".map_20231010_20231016.tmp22184.png",
               pair / ".node_series_20231010_20231016.tmp27220.gpkg-journal"]
    kept = [pair / "map_20231010_20231016.png", tmp_path / "cache" / "undistort" / "maps.npz"]
    for p in partial + kept:
        p.write_bytes(b"x")
    _clean_partial_files(SimpleNamespace(root=tmp_path))
    assert [p for p in partial if p.exists()] == []
    assert all(p.exists() for p in kept)


def test_the_early_warning_curves_are_those_of_the_products_path(site_copy, capsys):
    """The ROI curves of the early warning (the ROI nodes' series as arrays, the membership
    kept in cache/rois) are to the last bit those of the node and series frames the products
    use, with the membership kept or computed; another ROI file is another kept file."""
    import numpy as np
    import pandas as pd

    from diphorm.core.analysis import nodes_in_rois, roi_curve, roi_curves
    from diphorm.core.pipeline._export import _node_frame, _series_frame, read_rois
    from diphorm.core.pipeline._warning import _membership_file, roi_series
    from diphorm.core.site import load_site
    from diphorm.core.store import open_site_store

    _run_cli(site_copy, "--no-products")
    capsys.readouterr()
    site = load_site(site_copy)
    with open_site_store(site) as store:
        kept = _membership_file(site, store, "cam1")
        assert kept.is_file()                       # the run kept it
        membership, grid = roi_series(site, store, "cam1")
        kept.unlink()
        computed, grid2 = roi_series(site, store, "cam1")
        nodes = _node_frame(store, "cam1")
        rois, idf = read_rois(site)
        frame = nodes_in_rois(nodes, rois, id_field=idf)
        series = _series_frame(store, "cam1", node_ids=np.unique(frame["node_id"]))
        rois_file = site.rois["file"]
        rois_file.write_bytes(rois_file.read_bytes() + b"\0")
        assert _membership_file(site, store, "cam1") != kept
    order = ["roi", "node_id"]
    for m in (membership, computed):
        pd.testing.assert_frame_equal(m.sort_values(order).reset_index(drop=True),
                                      frame.sort_values(order).reset_index(drop=True))
    curves = roi_curves(grid, membership)
    assert curves and set(curves) == set(frame["roi"])
    for rid, curve in curves.items():
        pd.testing.assert_frame_equal(curve, roi_curve(series, frame, rid).reset_index(
            drop=True), check_exact=True)
        pd.testing.assert_frame_equal(curve, roi_curves(grid2, computed)[rid],
                                      check_exact=True)
