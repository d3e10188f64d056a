"""The plugin zip of scripts/package installs into a fresh QGIS profile and runs.

As a user would: unzip into ``<profile>/python/plugins``, ``qgis_process.bin plugins enable
diphorm``, list the algorithms, run one. QGIS's own Python (Debian's /usr/bin/python3) has the
Debian geo stack but not laspy/lazrs; they are put where the plugin's installer puts them (the
profile's ``python/diphorm-packages/<tag>`` folder, linked here from this venv instead of
downloaded), so the test also shows that the plugin puts that folder on ``sys.path`` at start.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from test_image_displacement_alg import SHIFT, speckle_pair

ROOT = Path(__file__).resolve().parents[2]
PROFILE = Path(".local/share/QGIS/QGIS3/profiles/default")


@pytest.fixture(scope="module")
def installed_profile(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("zip_install")
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "package"), "--out",
                          str(tmp / "dist")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    (zpath,) = (tmp / "dist").glob("diphorm-*.zip")
    home = tmp / "home"
    plugins = home / PROFILE / "python" / "plugins"
    plugins.mkdir(parents=True)
    with zipfile.ZipFile(zpath) as z:
        z.extractall(plugins)
    # the installer's folder for this Python, holding laspy and lazrs (as the button makes it)
    import laspy
    import lazrs

    from diphorm.diphorm_qgis.dependencies import packages_dir

    deps = packages_dir(home / PROFILE)
    deps.mkdir(parents=True)
    for mod in (laspy, lazrs):
        os.symlink(Path(mod.__file__).parent, deps / mod.__name__)
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("PYTHON", "QGIS_", "PIP_")) and k not in ("PROJ_LIB", "GDAL_DATA")}
    env.update(HOME=str(home), QT_QPA_PLATFORM="offscreen", XDG_RUNTIME_DIR=str(tmp / "xdg"))
    (tmp / "xdg").mkdir(mode=0o700)
    return {"env": env, "plugins": plugins, "deps": deps, "tmp": tmp}


def test_zip_installs_enables_lists_and_runs(installed_profile, qgis_process, tmp_path):
    env = installed_profile["env"]
    plugin_dir = installed_profile["plugins"] / "diphorm"
    assert (plugin_dir / "metadata.txt").is_file() and not (plugin_dir / "tests").exists()
    out = qgis_process(env, "plugins", "enable", "diphorm")
    assert out.returncode == 0, out.stdout + out.stderr
    listed = qgis_process(env, "list")
    assert listed.returncode == 0, listed.stderr
    for alg in ("diphorm:imagedisplacement", "diphorm:calibratecamera",
                "diphorm:builddepthmap", "diphorm:projectdisplacements"):
        assert alg in listed.stdout
    # Debian's /usr/bin/python3 has no laspy: the run passes its dependency check (laspy and
    # lazrs) only because the plugin put the profile folder on sys.path at start
    ref, dfm = speckle_pair(tmp_path)
    run = qgis_process(env, "--json", "run", "diphorm:imagedisplacement", "--",
                       f"REFERENCE={ref}", f"DEFORMED={dfm}", "PATCH=31", "SPACING=30",
                       "SEARCH=6", f"OUTPUT_NODES={tmp_path / 'nodes.gpkg'}",
                       f"OUTPUT_MAGNITUDE={tmp_path / 'm.tif'}")
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    results = json.loads(run.stdout[run.stdout.index("{"):])["results"]
    assert results["NODES"] > 0 and results["OK"] > 0.5 * results["NODES"]
    assert (tmp_path / "nodes.gpkg").is_file()
    import numpy as np
    from qgis.core import QgsVectorLayer

    layer = QgsVectorLayer(str(tmp_path / "nodes.gpkg"), "nodes", "ogr")
    u = np.median([f["u"] for f in layer.getFeatures() if f["status"] == "ok"])
    del layer
    assert abs(u - SHIFT[0]) < 0.02  # the tolerance of test_image_displacement_alg

