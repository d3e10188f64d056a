"""Fixtures for tests that need PyQGIS (run only in the QGIS environment).

pytest-qgis starts one offscreen ``QgsApplication`` for the session. The Processing framework's
Python package lives in /usr/share/qgis/python/plugins, which is not on ``sys.path`` by default.

A rule for these tests: a layer still alive when pytest-qgis calls ``exitQgis()`` makes the
interpreter exit with a segmentation fault (status 139) after every test passed. A test that
opens a layer and later expects a ``QgsProcessingException`` keeps its frame, and the layer,
referenced from the exception's traceback: ``del`` the layer (or open it in a helper function)
before the ``pytest.raises`` block.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("qgis.core", reason="PyQGIS is not installed (core environment)")

ROOT = Path(__file__).resolve().parents[2]
_PROVIDERS: list = []

for _p in ("/usr/share/qgis/python/plugins", "/usr/lib/qgis/python/plugins"):
    if Path(_p).is_dir() and _p not in sys.path:
        sys.path.append(_p)


@pytest.fixture(scope="session")
def ran_small_site(small_site, tmp_path_factory):
    """The tiny site run once (consecutive pairs, products written), every day with a photo
    usable (the rating rules are not under test here). Read it, or copy it before changing
    it: the site project and the PostGIS layer tests share it."""
    from diphorm.core.cli import main

    site = tmp_path_factory.mktemp("ran_small") / "site"
    shutil.copytree(small_site, site, ignore=shutil.ignore_patterns(
        "diphorm.gpkg*", "cache", "logs", "images", "products"))
    toml = site / "site.toml"
    toml.write_text(toml.read_text().replace("min_rating = 3", "min_rating = 1"))
    assert main(["run", str(site), "--quiet", "--workers", "1", "--pairing", "consecutive"]) == 0
    return site


@pytest.fixture
def diphorm_provider(qgis_app, qgis_processing):
    """The ``diphorm`` provider, registered if it is not (test_plugin unloads it on purpose)."""
    from qgis.core import QgsApplication

    from diphorm.processing_algs.provider import DiphormProvider

    registry = QgsApplication.processingRegistry()
    if registry.providerById("diphorm") is None:
        # keep a Python reference: without one the algorithms lose their Python side
        _PROVIDERS.append(DiphormProvider())
        registry.addProvider(_PROVIDERS[-1])
    return registry.providerById("diphorm")


@pytest.fixture
def layer_tree_view(qgis_iface, monkeypatch):
    """A real ``QgsLayerTreeView`` of the project's tree behind ``iface.layerTreeView()``.

    QGIS's own post-processing (``processing.gui.Postprocessing.handleAlgorithmResults``, what
    the window runs when an algorithm ends) asks the window for its layer tree view in QGIS 3.40
    and 3.44 (3.22 does not); pytest-qgis 2.1's mock window has none.
    """
    from qgis.core import QgsLayerTreeModel, QgsProject
    from qgis.gui import QgsLayerTreeView

    if hasattr(qgis_iface, "layerTreeView"):
        yield qgis_iface.layerTreeView()
        return
    view = QgsLayerTreeView()
    model = QgsLayerTreeModel(QgsProject.instance().layerTreeRoot())
    view.setModel(model)
    monkeypatch.setattr(qgis_iface, "layerTreeView", lambda: view, raising=False)
    yield view
    monkeypatch.undo()
    view.setModel(None)


@pytest.fixture
def run_alg(diphorm_provider):
    """``run_alg(alg_id, params) -> result dict`` through ``processing.run``.

    A ``QgsProcessingException`` from the algorithm propagates to the test.
    """
    import processing
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback

    def run(alg_id: str, params: dict, feedback=None):
        context = QgsProcessingContext()
        return processing.run(
            alg_id, params, context=context, feedback=feedback or QgsProcessingFeedback()
        )

    return run


def qgis_process_env(tmp_path: Path) -> dict:
    """An isolated profile (HOME) whose plugin path holds this checkout as ``diphorm``."""
    plugins = tmp_path / "plugins"
    plugins.mkdir()
    os.symlink(ROOT, plugins / "diphorm")
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PYTHON", "QGIS_")) and k not in ("PROJ_LIB", "GDAL_DATA")}
    # qgis_process runs Debian's /usr/bin/python3, not this venv: give it the pure-Python
    # extras pip put in the venv (laspy, lazrs…), as a user's `pip install --user` would.
    import site

    env["PYTHONPATH"] = os.pathsep.join(site.getsitepackages())
    env.update(HOME=str(tmp_path / "home"), QGIS_PLUGINPATH=str(plugins),
               QT_QPA_PLATFORM="offscreen", XDG_RUNTIME_DIR=str(tmp_path / "xdg"))
    (tmp_path / "home").mkdir()
    (tmp_path / "xdg").mkdir(mode=0o700)
    return env


def _qgis_process(env, *args, timeout=300):
    # /usr/bin/qgis_process fails on every command on Debian 12 (/etc/default/qgis): use .bin
    exe = shutil.which("qgis_process.bin") or "/usr/lib/qgis/qgis_process.bin"
    if not Path(exe).exists():
        pytest.skip("qgis_process.bin not installed")
    return subprocess.run([exe, *args], env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="session")
def qgis_process():
    """``qgis_process(env, *args) -> CompletedProcess`` (skips if qgis_process is absent)."""
    return _qgis_process


@pytest.fixture(scope="session")
def qp_env(tmp_path_factory):
    """Environment for qgis_process with this checkout enabled as the plugin ``diphorm``."""
    env = qgis_process_env(tmp_path_factory.mktemp("qgis_process"))
    out = _qgis_process(env, "plugins", "enable", "diphorm")
    assert out.returncode == 0, out.stderr
    return env
