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


# distributed 2022.12 (Debian 12) with tornado 6.2: dask's own warning, not ours
@pytest.mark.filterwarnings("ignore:make_current is deprecated:DeprecationWarning")
def test_run_monitoring_on_a_dask_scheduler_reports_the_clusters_progress(run_alg, small_site,
                                                                         tmp_path):
    """The pairs computed by a real dask cluster (two worker processes), the store written and
    the progress bar moved by this process, as a geologist's QGIS does with a centre's
    scheduler."""
    from distributed import LocalCluster
    from qgis.core import QgsProcessingFeedback

    site = tmp_path / "site"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns("diphorm.gpkg*", "cache",
                                                                    "logs", "images"))
    seen, infos = [], []

    class Feedback(QgsProcessingFeedback):
        def setProgress(self, p):  # noqa: N802
            seen.append(p)
            super().setProgress(p)

        def pushInfo(self, text):  # noqa: N802
            infos.append(text)

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=":0")
    try:
        res = run_alg("diphorm:runmonitoring", {"SITE": str(site / "site.toml"), "PAIRING": 1,
                                                "SCHEDULER": cluster.scheduler_address},
                      feedback=Feedback())
    finally:
        cluster.close()
    assert res["OUTPUT_PAIRS"] >= 1
    assert f"units of work: dask scheduler {cluster.scheduler_address}" in infos
    assert seen == sorted(seen) and seen[-1] == 100.0 and len(seen) > res["OUTPUT_PAIRS"]
    valid, _, n = _node_layer_facts(res["OUTPUT_STORE"])
    assert valid and n > 0


def test_run_monitoring_names_an_unreachable_scheduler(run_alg, small_site, tmp_path):
    import socket

    import dask
    import distributed  # noqa: F401 - its defaults first: leaving the context restores them

    site = tmp_path / "site"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns("diphorm.gpkg*", "cache",
                                                                    "logs", "images"))
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}), \
            pytest.raises(QgsProcessingException, match=f"cannot reach the dask scheduler at "
                                                        f"'{address}'"):
        run_alg("diphorm:runmonitoring", {"SITE": str(site / "site.toml"),
                                          "SCHEDULER": address})
    assert not (site / "diphorm.gpkg").exists()
