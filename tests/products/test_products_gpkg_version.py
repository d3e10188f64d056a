"""Every GeoPackage DIPHORM writes is version 1.2, which GDAL 3.6 (QGIS 3.22) opens cleanly.

GDAL ≥ 3.9 writes 1.4 by default, and GDAL 3.6 then warns "may only be partially supported".
The check opens each file with GDAL 3.6 and fails on any warning: in-process where ``osgeo``
is GDAL < 3.9 (the QGIS environment), else through Debian's /usr/bin/python3 (python3-gdal)
when the machine has it (the core environment writes with GDAL ≥ 3.9, the case that broke).
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from series_truth import CRS, make_series, nodes_grid

from diphorm.core.io.layers import GPKG_USER_VERSION, gpkg_user_version, write_gpkg
from diphorm.core.io.nodes import write_nodes_gpkg
from diphorm.core.products import write_arrows, write_node_series

_OPEN_WITH_GDAL = r"""
import json, sys
from osgeo import gdal, ogr
msgs = []
gdal.PushErrorHandler(lambda cls, no, msg: msgs.append(msg))
out = {"gdal": gdal.__version__, "files": {}}
for p in sys.argv[1:]:
    ds = ogr.Open(p)
    n = ds.GetLayerCount() if ds else -1
    feats = [ds.GetLayer(i).GetFeatureCount() for i in range(n)] if ds else []
    out["files"][p] = {"layers": n, "features": feats}
    ds = None
out["messages"] = msgs
print(json.dumps(out))
"""


def _gdal36_python() -> list[str] | None:
    try:
        from osgeo import gdal

        if int(gdal.VersionInfo()) < 3090000:
            import sys

            return [sys.executable]
    except ImportError:
        pass
    debian = Path("/usr/bin/python3")
    if debian.is_file():
        r = subprocess.run([str(debian), "-c", "from osgeo import gdal; "
                            "print(int(gdal.VersionInfo()) < 3090000)"],
                           capture_output=True, text=True, env={"PATH": "/usr/bin:/bin"})
        if r.returncode == 0 and r.stdout.strip() == "True":
            return [str(debian)]
    return None


@pytest.fixture
def written(tmp_path):
    import geopandas as gpd
    from shapely.geometry import Point

    from diphorm.core.analysis import period_displacement
    from diphorm.core.dic import DicResult

    nodes = nodes_grid(4, 3)
    series = make_series(nodes, [0, 1, 2])
    period = period_displacement(series, series["time_utc"].min(), series["time_utc"].max())
    files = {}
    files["arrows"] = write_arrows(tmp_path / "arrows.gpkg", period, nodes, CRS)
    files["series"] = write_node_series(tmp_path / "series.gpkg", series, nodes, CRS)
    two = {"a": gpd.GeoDataFrame({"v": [1.0]}, geometry=[Point(1, 2)], crs=CRS),
           "b": gpd.GeoDataFrame({"v": [2.0, 3.0]}, geometry=[Point(1, 2), Point(3, 4)], crs=CRS)}
    files["two_layers"] = write_gpkg(tmp_path / "two.gpkg", two)
    n = 6
    dic = DicResult(x=np.arange(n, dtype=float), y=np.zeros(n), u=np.zeros(n), v=np.zeros(n),
                    ncc=np.ones(n), sigma=np.zeros(n), status_code=np.zeros(n, np.int8),
                    shape=(1, n), params=None)
    files["image_space_nodes"] = write_nodes_gpkg(tmp_path / "nodes.gpkg", dic)
    return files


def test_every_geopackage_is_version_1_2(written):
    for name, p in written.items():
        assert gpkg_user_version(p) == GPKG_USER_VERSION, name


def test_gdal_3_6_opens_them_without_a_warning(written):
    py = _gdal36_python()
    if py is None:
        pytest.skip("no GDAL < 3.9 on this machine (python3-gdal of Debian 12) to open the files")
    r = subprocess.run(py + ["-c", _OPEN_WITH_GDAL] + [str(p) for p in written.values()],
                       capture_output=True, text=True, env={"PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["messages"] == [], out
    assert "partially supported" not in r.stderr
    counts = {Path(p).name: v for p, v in out["files"].items()}
    assert counts["two.gpkg"] == {"layers": 2, "features": [1, 2]}
    assert counts["arrows.gpkg"]["features"] == [12]
    assert counts["series.gpkg"]["features"] == [36]
