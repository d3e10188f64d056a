"""diphorm:runmonitoring through processing.run on a tiny synthetic site."""

from __future__ import annotations

import shutil

import pytest
from qgis.core import QgsProcessingException, QgsVectorLayer


def _node_layer_facts(store):
    layer = QgsVectorLayer(f"{store}|layername=nodes", "nodes", "ogr")
    facts = (layer.isValid(), layer.crs().authid(), layer.featureCount())
    del layer
    return facts


def test_run_monitoring_fills_the_store(run_alg, small_site, tmp_path):
    site = tmp_path / "site"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns("diphorm.gpkg*", "cache",
                                                                    "logs", "images"))
    res = run_alg("diphorm:runmonitoring", {"SITE": str(site / "site.toml"),
                                            "PAIRING": 1})        # consecutive
    assert res["OUTPUT_PAIRS"] >= 1
    assert res["OUTPUT_DAYS"] >= 2
    valid, authid, n = _node_layer_facts(res["OUTPUT_STORE"])
    assert valid and authid == "EPSG:32633" and n > 0
    series = QgsVectorLayer(f"{res['OUTPUT_STORE']}|layername=series", "series", "ogr")
    assert series.isValid() and series.featureCount() > 0
    del series
    # a second run computes nothing new
    again = run_alg("diphorm:runmonitoring", {"SITE": str(site / "site.toml"), "PAIRING": 1})
    assert again["OUTPUT_PAIRS"] == 0


def test_a_missing_site_file_fails_loudly_with_its_name(run_alg, tmp_path):
    missing = tmp_path / "nowhere" / "site.toml"
    with pytest.raises(QgsProcessingException, match="nowhere"):
        run_alg("diphorm:runmonitoring", {"SITE": str(missing)})
