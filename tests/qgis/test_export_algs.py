"""diphorm:exportproducts and diphorm:comparetargets through processing.run on the tiny
synthetic site after a run: every output opened (CRS, bands, features, styles, temporal
properties) and checked against what the store holds and against the core's own numbers."""

from __future__ import annotations

import contextlib
import io
import json
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from qgis.core import (
    QgsProcessingContext,
    QgsProcessingException,
    QgsProcessingFeedback,
    QgsProject,
    QgsRasterLayer,
    QgsVectorLayer,
)

SITE_CRS = "EPSG:32633"
MAP_BANDS = ["dE_mm", "dN_mm", "dZ_mm", "horizontal_mm", "magnitude_mm", "velocity_mm_d"]


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("diphorm.gpkg*", "cache", "logs",
                                                            "images", "products"))
    toml = dst / "site.toml"
    # the rating rules are not under test here: every day with a photo is usable
    toml.write_text(toml.read_text().replace("min_rating = 3", "min_rating = 1"))
    return dst


@pytest.fixture(scope="module")
def ran_site(small_site, tmp_path_factory):
    """A copy of the tiny site whose store holds a run (no products): its site.toml."""
    from diphorm.core.cli import main

    site = _copy(small_site, tmp_path_factory.mktemp("export_algs") / "site")
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["run", str(site), "--quiet", "--workers", "1", "--no-products"]) == 0
    return site / "site.toml"


@pytest.fixture(scope="module")
def store_counts(ran_site):
    con = sqlite3.connect(ran_site.parent / "diphorm.gpkg")
    rows, nodes, times = con.execute("SELECT count(*), count(DISTINCT node_id), "
                                     "count(DISTINCT time_utc) FROM series").fetchone()
    con.close()
    assert rows > 0 and nodes > 0 and times >= 2
    return {"rows": rows, "nodes": nodes, "times": times}


def _raster_facts(path):
    import rasterio

    layer = QgsRasterLayer(str(path), "r", "gdal")
    facts = {"valid": layer.isValid(), "crs": layer.crs().authid(),
             "bands": layer.bandCount()}
    del layer
    with rasterio.open(path) as src:
        facts["names"] = list(src.descriptions)
        facts["geotransform"] = tuple(src.transform.to_gdal())
        facts["data"] = src.read(masked=True).astype(np.float64).filled(np.nan)
    return facts


def _vector_facts(path, layer_name):
    layer = QgsVectorLayer(f"{path}|layername={layer_name}", layer_name, "ogr")
    facts = {"valid": layer.isValid(), "crs": layer.crs().authid(),
             "count": layer.featureCount(), "fields": [f.name() for f in layer.fields()]}
    feats = []
    for f in layer.getFeatures():
        g = f.geometry()
        pts = [] if g.isNull() else [(p.x(), p.y(), p.z()) for p in g.vertices()]
        feats.append({k: f[k] for k in facts["fields"]} | {"points": pts})
    facts["features"] = feats
    del layer
    return facts


# ---------------------------------------------------------------------------------- export


def test_export_names_follow_the_core(diphorm_provider):
    from diphorm.core.pipeline import EXPORTS
    from diphorm.processing_algs.export_products import WHAT

    assert WHAT == EXPORTS


def test_export_products_writes_opens_and_loads_styled(ran_site, store_counts, tmp_path,
                                                       layer_tree_view):
    """The whole record, every product: files in OUT/cam1/<period>/, each output opened, and
    the map raster, arrows and node series loaded into the project with their styles."""
    import processing
    from processing.gui.Postprocessing import handleAlgorithmResults
    from qgis.core import QgsApplication

    out = tmp_path / "out"
    project = QgsProject.instance()
    context = QgsProcessingContext()
    context.setProject(project)
    feedback = QgsProcessingFeedback()
    res = processing.run("diphorm:exportproducts", {
        "SITE": str(ran_site), "OUTPUT_FOLDER": str(out)}, context=context, feedback=feedback)
    assert res["OUTPUT_FOLDER"] == str(out)
    products = json.loads(res["OUTPUT_PRODUCTS"])
    assert list(products) == ["cam1"]
    files = products["cam1"]
    period_dir = Path(res["OUTPUT_MAP"]).parent
    assert period_dir.parent == out / "cam1"
    for key, output in (("map_raster", "OUTPUT_MAP"), ("arrows", "OUTPUT_ARROWS"),
                        ("series", "OUTPUT_SERIES"), ("report_pdf", "OUTPUT_REPORT")):
        assert res[output] == files[key] and Path(files[key]).parent == period_dir
        assert Path(files[key]).is_file()
    for key in ("roi_stats_csv", "compare_json", "report_html", "image_raster"):
        assert Path(files[key]).is_file(), key
    assert Path(res["OUTPUT_REPORT"]).read_bytes()[:5] == b"%PDF-"

    m = _raster_facts(res["OUTPUT_MAP"])
    assert m["valid"] and m["crs"] == SITE_CRS and m["bands"] == 6
    assert m["names"] == MAP_BANDS

    a = _vector_facts(res["OUTPUT_ARROWS"], "arrows")
    assert a["valid"] and a["crs"] == SITE_CRS
    assert a["count"] == store_counts["nodes"]              # one row per node of the store
    drawn = [f for f in a["features"] if f["points"]]
    assert drawn
    for f in drawn:
        # the arrow is the vector: end − start = (dE, dN, dZ) · exaggeration, within 1e-6 m
        # (float64 coordinates near 5·10⁶ m carry ~1e-9 m)
        (x0, y0, z0), (x1, y1, z1) = f["points"]
        k = f["exaggeration"] / 1000.0
        assert np.allclose([x1 - x0, y1 - y0, z1 - z0],
                           [f["de_mm"] * k, f["dn_mm"] * k, f["dz_mm"] * k], atol=1e-6)
    # the raster at each drawn node = its magnitude, ≤ 1 mm (issue 11's criterion; a cell of
    # half a node spacing holds one node, which it takes exactly, stored as float32)
    from diphorm.core.products import grid_from_raster, sample_grid

    grid = grid_from_raster(res["OUTPUT_MAP"])
    xy = np.array([f["points"][0][:2] for f in drawn])
    mag = sample_grid(m["data"][4], grid, xy[:, 0], xy[:, 1])
    want = np.array([f["mag_mm"] for f in drawn], float)
    assert np.isfinite(mag).all()
    assert np.abs(mag - want).max() <= 1.0

    s = _vector_facts(res["OUTPUT_SERIES"], "node_series")
    assert s["valid"] and s["crs"] == SITE_CRS
    assert s["count"] == store_counts["rows"]               # every node at every date
    assert len({f["time_utc"].toString() for f in s["features"]}) == store_counts["times"]

    # loaded on completion (the QGIS window), styled
    alg = QgsApplication.processingRegistry().algorithmById("diphorm:exportproducts")
    assert handleAlgorithmResults(alg, context, feedback)
    try:
        loaded = {lyr.source().split("|")[0]: lyr for lyr in project.mapLayers().values()}
        assert set(loaded) == {files["map_raster"], files["arrows"], files["series"]}
        raster = loaded[files["map_raster"]]
        assert raster.bandCount() == 6 and raster.crs().authid() == SITE_CRS
        arrows = loaded[files["arrows"]].renderer()
        assert arrows.type() == "graduatedSymbol" and arrows.classAttribute() == "mag_mm"
        from qgis.core import QgsRenderContext

        assert all(sym.symbolLayer(0).layerType() == "ArrowLine"
                   for sym in arrows.symbols(QgsRenderContext()))
        series = loaded[files["series"]]
        assert series.renderer().type() == "graduatedSymbol"
        assert series.renderer().classAttribute() == "mag_mm"
        props = series.temporalProperties()
        assert props.isActive() and props.startField() == "time_utc"
        del raster, arrows, series, loaded, props
    finally:
        project.removeAllMapLayers()


def test_export_of_one_product_and_a_period(run_alg, ran_site, store_counts, tmp_path):
    """WHAT = arrows only, the period of one local day (11 October, two rainy photos both
    rated 3: the store's selection names the day's photo): only the arrows are written, each
    from the node's last photo before the period (10 October 08:30 UTC, the core's rule) to
    that photo; nothing is loaded without a project (processing.run, qgis_process)."""
    con = sqlite3.connect(ran_site.parent / "diphorm.gpkg")
    (day_photo,) = con.execute(
        "SELECT i.time_utc FROM selections s JOIN images i ON i.id = s.image_id "
        "WHERE s.day = '2023-10-11' AND s.rank = 0").fetchone()
    con.close()
    out = tmp_path / "out"
    res = run_alg("diphorm:exportproducts", {
        "SITE": str(ran_site), "OUTPUT_FOLDER": str(out), "WHAT": [1],
        "DATE_FROM": "2023-10-11", "DATE_TO": "2023-10-11"})
    assert res["OUTPUT_MAP"] is None and res["OUTPUT_SERIES"] is None
    assert res["OUTPUT_REPORT"] is None
    files = json.loads(res["OUTPUT_PRODUCTS"])["cam1"]
    assert set(files) == {"folder", "arrows", "arrow_exaggeration"}
    assert Path(files["folder"]) == Path(res["OUTPUT_ARROWS"]).parent
    written = sorted(p.name for p in Path(res["OUTPUT_ARROWS"]).parent.iterdir())
    assert [n for n in written if not n.endswith(".qml")] == [Path(res["OUTPUT_ARROWS"]).name]
    a = _vector_facts(res["OUTPUT_ARROWS"], "arrows")
    assert a["valid"] and a["crs"] == SITE_CRS and a["count"] == store_counts["nodes"]
    drawn = [f for f in a["features"] if f["points"]]
    assert drawn
    fmt = "yyyy-MM-ddTHH:mm"
    assert day_photo[:10] == "2023-10-11"
    assert {f["date_to"].toUTC().toString(fmt) for f in drawn} == {day_photo[:16]}
    assert {f["date_from"].toUTC().toString(fmt) for f in drawn} == {"2023-10-10T08:30"}


def test_export_default_folder_is_the_sites_products(run_alg, ran_site, tmp_path):
    site = _copy(ran_site.parent, tmp_path / "site")
    shutil.copy(ran_site.parent / "diphorm.gpkg", site / "diphorm.gpkg")
    res = run_alg("diphorm:exportproducts", {"SITE": str(site / "site.toml"), "WHAT": [1]})
    assert res["OUTPUT_FOLDER"] == str(site / "products")
    assert Path(res["OUTPUT_ARROWS"]).is_relative_to(site / "products" / "cam1")


def test_export_errors_name_the_problem(run_alg, small_site, ran_site, tmp_path):
    fresh = _copy(small_site, tmp_path / "fresh")                # no store yet
    with pytest.raises(QgsProcessingException, match=r"no DIPHORM store.*run `diphorm run`"):
        run_alg("diphorm:exportproducts", {"SITE": str(fresh / "site.toml")})
    with pytest.raises(QgsProcessingException, match=r"not a date: '11/10/2023'.*YYYY-MM-DD"):
        run_alg("diphorm:exportproducts", {"SITE": str(ran_site), "DATE_FROM": "11/10/2023",
                                           "OUTPUT_FOLDER": str(tmp_path / "o")})
    with pytest.raises(QgsProcessingException, match=r"no camera 'cam9'.*cam1"):
        run_alg("diphorm:exportproducts", {"SITE": str(ran_site), "CAMERA": "cam9",
                                           "OUTPUT_FOLDER": str(tmp_path / "o")})
    with pytest.raises(QgsProcessingException, match=r"period .* is empty"):
        run_alg("diphorm:exportproducts", {"SITE": str(ran_site), "DATE_FROM": "2023-10-12",
                                           "DATE_TO": "2023-10-10",
                                           "OUTPUT_FOLDER": str(tmp_path / "o")})


# --------------------------------------------------------------------------------- compare


@pytest.fixture(scope="module")
def core_comparison(ran_site, tmp_path_factory):
    """The core's own comparison of the record (diphorm export --what compare): its radius,
    metrics and compared dates."""
    from diphorm.core.pipeline import export_site
    from diphorm.core.site import load_site
    from diphorm.core.store import open_site_store

    site = load_site(ran_site, check_files=False)
    with open_site_store(site, create=False) as store:
        files = export_site(site, store, out_dir=tmp_path_factory.mktemp("core_cmp"),
                            what=("compare",))["cam1"]
    import pandas as pd

    return {"summary": json.loads(Path(files["compare_json"]).read_text()),
            "pairs": pd.read_csv(files["compare_csv"])}


def _table(path):
    layer = QgsVectorLayer(str(path), "t", "ogr")
    assert layer.isValid()
    rows = {f["target"]: {k: (None if f[k] is None or f[k] == "" else float(f[k]))
                          for k in ("n", "rmse_mm", "bias_mm", "r")}
            for f in layer.getFeatures()}
    fields = [f.name() for f in layer.fields()]
    del layer
    return fields, rows


def _site_targets_rts(site_toml):
    from diphorm.core.io.rts import read_rts_series, read_rts_targets
    from diphorm.core.site import load_site

    site = load_site(site_toml, check_files=False)
    targets = read_rts_targets(site.targets["points"], id_field="id", crs=site.crs)
    rts = read_rts_series(site.targets["series"], timezone=site.timezone)
    return site, targets, rts


def _agree(row, want):
    assert row["n"] == want["n"]
    for k in ("rmse_mm", "bias_mm", "r"):
        if want[k] is None:
            assert row[k] is None, k
        else:       # through a CSV of 15 significant digits
            assert row[k] == pytest.approx(want[k], rel=1e-9, abs=1e-9), k


def test_compare_targets_table_idw_and_difference(run_alg, ran_site, core_comparison,
                                                  tmp_path):
    from diphorm.core.analysis import idw_grid, target_period_values
    from diphorm.core.products import grid_from_raster

    want = core_comparison["summary"]
    assert want["overall"]["n"] > 0
    res = run_alg("diphorm:comparetargets", {
        "SITE": str(ran_site), "RADIUS": want["radius_m"],
        "OUTPUT_TABLE": str(tmp_path / "cmp.csv"), "OUTPUT_IDW": str(tmp_path / "idw.tif"),
        "OUTPUT_DIFFERENCE": str(tmp_path / "diff.tif")})

    # the table: per target and overall, the same numbers as the core's comparison
    fields, rows = _table(res["OUTPUT_TABLE"])
    assert fields == ["target", "n", "rmse_mm", "bias_mm", "r"]
    assert set(rows) == set(want["targets"]) | {"overall"}
    for tid, m in want["targets"].items():
        _agree(rows[tid], m)
    _agree(rows["overall"], want["overall"])
    # overall n = the compared (target, date) pairs = the sum over the targets
    assert rows["overall"]["n"] == len(core_comparison["pairs"]) == \
        sum(rows[t]["n"] for t in want["targets"]) == res["OUTPUT_N"]
    assert res["OUTPUT_RMSE"] == pytest.approx(want["overall"]["rmse_mm"], rel=1e-12)

    # the rasters: on the map raster's grid, site CRS, one named band each
    mp = _raster_facts(res["OUTPUT_MAP"])
    idw = _raster_facts(res["OUTPUT_IDW"])
    diff = _raster_facts(res["OUTPUT_DIFFERENCE"])
    for r, name in ((idw, "rts_idw_mm"), (diff, "diphorm_minus_rts_idw_mm")):
        assert r["valid"] and r["crs"] == SITE_CRS and r["bands"] == 1
        assert r["names"] == [name]
        assert r["geotransform"] == mp["geotransform"]
        assert r["data"].shape[1:] == mp["data"].shape[1:]
    q = idw["data"][0]
    assert np.isfinite(q).all()          # IDW over every point: defined everywhere

    # QGIS's IDW = our own idw_grid (power 2, every target) on the same points: the same
    # formula at the same cell centres, so they differ only by the float32 storage of the
    # GeoTIFF (2⁻²⁴ ≈ 6e-8 relative): tolerance 1e-6 of the largest value
    _, targets, rts = _site_targets_rts(ran_site)
    period = json.loads(res["OUTPUT_SUMMARY"])["period"]
    tv = target_period_values(rts, targets, *period)
    tv = tv[np.isfinite(tv["value_mm"])]
    assert len(tv) >= 1
    grid = grid_from_raster(res["OUTPUT_IDW"])
    ours = idw_grid(tv["x"], tv["y"], tv["value_mm"], grid, power=2.0)
    vmax = float(np.abs(tv["value_mm"]).max())
    assert np.abs(q - ours).max() <= 1e-6 * vmax

    # at a target: the IDW of the cell holding it differs from the target's value by at most
    # Σ_j w_j |v_j − v_i| / w_i with w = 1/d² (the other targets' pull on that cell centre)
    X, Y = grid.centres()
    inside = 0
    for tid, x, y, v in tv[["target_id", "x", "y", "value_mm"]].itertuples(index=False):
        r, c = grid.index(x, y)
        if not (0 <= r < grid.shape[0] and 0 <= c < grid.shape[1]):
            continue
        inside += 1
        d_i = np.hypot(X[r, c] - x, Y[r, c] - y)
        others = tv[tv["target_id"] != tid]
        d_j = np.hypot(X[r, c] - others["x"], Y[r, c] - others["y"])
        bound = float(((d_i / d_j) ** 2 * np.abs(others["value_mm"] - v)).sum())
        assert abs(q[r, c] - v) <= bound + 1e-6 * vmax, tid
    assert inside >= 1

    # the difference = DIPHORM's magnitude − the IDW where DIPHORM has a value, nodata
    # elsewhere (both stored as float32: tolerance 1e-6 of the magnitudes)
    mag = mp["data"][4]
    d = diff["data"][0]
    assert (np.isfinite(d) == np.isfinite(mag)).all() and np.isfinite(d).any()
    ok = np.isfinite(d)
    scale = max(vmax, float(np.nanmax(np.abs(mag))))
    assert np.abs(d[ok] - (mag[ok] - q[ok])).max() <= 1e-6 * scale
    stats = json.loads(res["OUTPUT_SUMMARY"])["difference_statistics"]
    assert stats["n"] == int(ok.sum())
    assert stats["mean_mm"] == pytest.approx(float(np.mean(mag[ok] - q[ok])), abs=1e-4)


def test_compare_along_a_direction(run_alg, ran_site, core_comparison, tmp_path):
    """Along 180°/43° (the paper's 43° from the vertical): the core's numbers for that
    direction, not the magnitude's."""
    from diphorm.core.analysis import compare_with_targets
    from diphorm.core.pipeline._export import _frames
    from diphorm.core.store import open_site_store

    radius = core_comparison["summary"]["radius_m"]
    res = run_alg("diphorm:comparetargets", {
        "SITE": str(ran_site), "RADIUS": radius, "DIRECTION_AZ": 180.0, "DIRECTION_INC": 43.0,
        "OUTPUT_TABLE": str(tmp_path / "cmp.csv"), "OUTPUT_IDW": str(tmp_path / "idw.tif"),
        "OUTPUT_DIFFERENCE": str(tmp_path / "diff.tif")})
    site, targets, rts = _site_targets_rts(ran_site)
    with open_site_store(site, create=False) as store:
        series, nodes = _frames(store, "cam1")
    want = compare_with_targets(series, nodes, targets, rts, radius_m=radius,
                                direction=(180.0, 43.0)).metrics
    _, rows = _table(res["OUTPUT_TABLE"])
    for tid, m in want.items():
        _agree(rows[tid], m)
    assert want["overall"]["rmse_mm"] != core_comparison["summary"]["overall"]["rmse_mm"]
    summary = json.loads(res["OUTPUT_SUMMARY"])
    assert summary["direction"] == {"azimuth_deg": 180.0, "inclination_deg": 43.0}


def test_compare_errors_name_the_problem(run_alg, small_site, ran_site, tmp_path):
    outs = {"OUTPUT_TABLE": str(tmp_path / "t.csv"), "OUTPUT_IDW": str(tmp_path / "i.tif"),
            "OUTPUT_DIFFERENCE": str(tmp_path / "d.tif")}
    fresh = _copy(small_site, tmp_path / "fresh")                # no store yet
    with pytest.raises(QgsProcessingException, match=r"no DIPHORM store.*run `diphorm run`"):
        run_alg("diphorm:comparetargets", {"SITE": str(fresh / "site.toml"), **outs})
    toml = fresh / "site.toml"
    text = toml.read_text()
    start = text.index("[targets]")
    end = text.index("\n[", start + 1)
    toml.write_text(text[:start] + text[end + 1:])                # no [targets]
    with pytest.raises(QgsProcessingException, match=r"has no \[targets\].*RTS target layer"):
        run_alg("diphorm:comparetargets", {"SITE": str(toml), **outs})
    with pytest.raises(QgsProcessingException, match=r"both the azimuth and the inclination"):
        run_alg("diphorm:comparetargets", {"SITE": str(ran_site), "DIRECTION_AZ": 180.0,
                                           **outs})


def test_qgis_process_runs_both_and_fails_loudly(qgis_process, qp_env, ran_site, small_site,
                                                 store_counts, tmp_path):
    """The README's commands: qgis_process.bin run diphorm:exportproducts / comparetargets."""
    out = qgis_process(qp_env, "run", "diphorm:exportproducts", "--json", "--",
                       f"SITE={ran_site}", "WHAT=1", f"OUTPUT_FOLDER={tmp_path / 'out'}")
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout[out.stdout.index("{"):])["results"]
    a = _vector_facts(res["OUTPUT_ARROWS"], "arrows")
    assert a["valid"] and a["crs"] == SITE_CRS and a["count"] == store_counts["nodes"]
    out = qgis_process(qp_env, "run", "diphorm:comparetargets", "--json", "--",
                       f"SITE={ran_site}", "RADIUS=20", f"OUTPUT_TABLE={tmp_path / 't.csv'}",
                       f"OUTPUT_IDW={tmp_path / 'idw.tif'}",
                       f"OUTPUT_DIFFERENCE={tmp_path / 'diff.tif'}")
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout[out.stdout.index("{"):])["results"]
    _, rows = _table(res["OUTPUT_TABLE"])
    assert rows["overall"]["n"] == res["OUTPUT_N"] > 0
    r = _raster_facts(res["OUTPUT_IDW"])
    assert r["valid"] and r["crs"] == SITE_CRS and r["names"] == ["rts_idw_mm"]
    fresh = _copy(small_site, tmp_path / "fresh")                # no store: a non-zero exit
    bad = qgis_process(qp_env, "run", "diphorm:exportproducts", "--",
                       f"SITE={fresh / 'site.toml'}")
    assert bad.returncode != 0 and "diphorm run" in bad.stdout + bad.stderr
