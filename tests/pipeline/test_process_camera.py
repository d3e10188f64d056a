"""The pairs → series part of the monitoring run on a tiny synthetic site (known truth)."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from diphorm.core.pipeline import RunOptions, RunReport, process_camera
from diphorm.core.site import load_site
from diphorm.core.store import open_site_store
from diphorm.core.timeseries import pairs_for

from .helpers import copy_site, truth_selection


@pytest.fixture
def site_copy(week_site, tmp_path):
    return copy_site(week_site, tmp_path / "site")


def _run(site_dir, photos, **opts):
    site = load_site(site_dir)
    report = RunReport()
    with open_site_store(site) as store:
        process_camera(site, store, "cam1", photos, RunOptions(workers=1, **opts), report)
    return report


def _count(site_dir, table, where=""):
    con = sqlite3.connect(site_dir / "diphorm.gpkg")
    n = con.execute(f"SELECT count(*) FROM {table} {where}").fetchone()[0]
    con.close()
    return n


def test_pairs_nodes_and_series_land_in_the_store_once(site_copy):
    photos = truth_selection(site_copy)
    assert len(photos) >= 3
    r1 = _run(site_copy, photos, pairing="network", k=2)
    n_pairs = len(pairs_for(len(photos), "network", k=2))
    # the network crosses the surface epoch change (the collapse of day 3): each pair is one
    # unit, done or failed with a reason, never lost
    assert r1.pairs == n_pairs
    assert _count(site_copy, "pairs") == n_pairs
    n_nodes = _count(site_copy, "nodes", "WHERE epoch = 'e0'")
    assert n_nodes > 50
    assert _count(site_copy, "pair_nodes") == n_nodes * _count(site_copy, "pairs",
                                                              "WHERE status != 'failed'")
    assert _count(site_copy, "series") == n_nodes * len(photos)
    # a second run finds everything done and rewrites nothing
    con = sqlite3.connect(site_copy / "diphorm.gpkg")
    before = con.execute("SELECT max(fid) FROM series").fetchone()[0]
    con.close()
    r2 = _run(site_copy, photos, pairing="network", k=2)
    assert r2.pairs == 0 and r2.pairs_planned == 0
    con = sqlite3.connect(site_copy / "diphorm.gpkg")
    assert con.execute("SELECT max(fid) FROM series").fetchone()[0] == before
    con.close()


def test_series_starts_at_zero_and_nodes_open_as_a_pointz_layer(site_copy):
    gpd = pytest.importorskip("geopandas")
    photos = truth_selection(site_copy)
    _run(site_copy, photos, pairing="consecutive")
    con = sqlite3.connect(site_copy / "diphorm.gpkg")
    first = con.execute("SELECT min(time_utc) FROM series").fetchone()[0]
    vals = np.array(con.execute("SELECT de_mm, dn_mm, dz_mm FROM series WHERE time_utc = ? "
                                "AND status = 'ok'", (first,)).fetchall(), dtype=float)
    assert vals.size and np.all(vals == 0.0)
    statuses = {r[0] for r in con.execute("SELECT DISTINCT status FROM series")}
    assert statuses <= {"ok", "interpolated", "masked", "theta", "no_depth", "low_ncc",
                        "percentile", "edge", "no_texture", "outlier", "missing"}
    assert "masked" in statuses          # nodes outside the AOI keep a row with their reason
    con.close()
    nodes = gpd.read_file(site_copy / "diphorm.gpkg", layer="nodes")
    assert nodes.crs.to_epsg() == 32633
    assert nodes.geometry.has_z.any()


def test_a_missing_surface_file_fails_its_epoch_only(site_copy):
    photos = truth_selection(site_copy)
    (site_copy / "surfaces" / "scan_e1.laz").unlink()
    (site_copy / "surfaces" / "dem_e1.tif").unlink()
    site_toml = site_copy / "site.toml"
    # the site file still names it: load without the file check, as a run on a damaged
    # site would after the file vanished
    site = load_site(site_toml, check_files=False)
    report = RunReport()
    with open_site_store(site) as store:
        process_camera(site, store, "cam1", photos, RunOptions(workers=1,
                                                               pairing="consecutive"), report)
    assert any(f.get("epoch") == "e1" and "not found" in f["reason"] for f in report.failed)
    assert _count(site_copy, "pairs", "WHERE status = 'done' AND epoch = 'e0'") >= 1


def test_a_corrupt_photo_fails_its_pairs_with_the_file_named(site_copy):
    photos = truth_selection(site_copy)
    bad = photos[1].path
    bad.write_bytes(bad.read_bytes()[:500])        # truncated JPEG
    report = _run(site_copy, photos, pairing="consecutive")
    assert report.gaps and all(bad.name in g["reason"] or "decode" in g["reason"]
                               for g in report.gaps)
    assert _count(site_copy, "pairs", "WHERE status = 'failed'") >= 1


def test_the_shading_setting_reaches_every_pair_and_decides_its_numbers(site_copy,
                                                                         monkeypatch):
    """``run.shading_sigma_px`` (default 2 px) is handed to every pair unit and is part of the
    pairs' settings: set to 0, the same photos are correlated again, as they are, and their
    node displacements differ; a value outside 0–50 px is a user error naming the key."""
    from concurrent.futures import ThreadPoolExecutor

    from diphorm.core.errors import ConfigError
    from diphorm.core.pipeline import _unit

    seen = []
    real = _unit.run_pair

    def spy(task):
        seen.append(task.shading_sigma_px)
        return real(task)

    monkeypatch.setattr(_unit, "run_pair", spy)
    photos = truth_selection(site_copy)[:3]
    with ThreadPoolExecutor(1) as pool:
        r1 = _run(site_copy, photos, pairing="consecutive", executor=pool)
    assert r1.pairs == 2 and seen == [2.0, 2.0]
    toml = site_copy / "site.toml"
    plain = toml.read_text()
    assert "[run]" in plain
    toml.write_text(plain.replace("[run]", "[run]\nshading_sigma_px = 0"))
    seen.clear()
    with ThreadPoolExecutor(1) as pool:
        r2 = _run(site_copy, photos, pairing="consecutive", executor=pool)
    assert r2.pairs == 2 and seen == [0.0, 0.0]
    con = sqlite3.connect(site_copy / "diphorm.gpkg")
    rows = con.execute("SELECT p.settings, n.node_id, n.u_px FROM pair_nodes n JOIN pairs p "
                       "ON p.id = n.pair_id WHERE n.status = 'ok' AND p.ref_image = ?",
                       (photos[0].image,)).fetchall()
    con.close()
    by = {}
    for s, node, u in rows:
        by.setdefault(s, {})[node] = u
    assert len(by) == 2
    a, b = by.values()
    common = sorted(set(a) & set(b))
    assert common and any(abs(a[n] - b[n]) > 1e-4 for n in common)
    toml.write_text(plain.replace("[run]", "[run]\nshading_sigma_px = -1"))
    with pytest.raises(ConfigError, match="run.shading_sigma_px"):
        load_site(site_copy)
