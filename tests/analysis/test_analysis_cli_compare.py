"""``diphorm compare`` on explicit files: the JSON per target and overall, and user errors."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest
from series_truth import CRS, make_series, nodes_grid
from test_analysis_rts import DAYS, _rts, _targets

from diphorm.core.cli import main


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def files(tmp_path):
    import geopandas as gpd
    from shapely.geometry import Point

    nodes = nodes_grid()
    series = make_series(nodes, DAYS).merge(nodes[["node_id", "x", "y", "z"]], on="node_id")
    series["time_utc"] = series["time_utc"].dt.strftime("%Y-%m-%dT%H:%M:%SZ")
    series.to_csv(tmp_path / "node_series.csv", index=False)
    targets = _targets().iloc[:2]
    gpd.GeoDataFrame({"id": targets["target_id"]}, crs=CRS, geometry=[
        Point(x, y, z) for _, x, y, z in targets.itertuples(index=False)]).to_file(
        tmp_path / "targets.shp")

    def err(td):                      # a known RTS error, east
        return np.array([0.6 * math.sin(2 * math.pi * td / 4.0), 0.0, 0.0])

    rts = _rts(targets, err).rename(columns={"time_utc": "datetime"})
    rts["datetime"] = rts["datetime"].dt.strftime("%Y-%m-%dT%H:%M:%SZ")
    rts.to_csv(tmp_path / "series.csv", index=False, float_format="%.6f")
    return tmp_path, err


def test_compare_json(files):
    d, err = files
    rc, out, _ = _run(["compare", "--targets", str(d / "targets.shp"), "--series",
                       str(d / "series.csv"), "--nodes", str(d / "node_series.csv"),
                       "--radius", "5", "--direction", "90,90", "--json", "--plot",
                       str(d / "fig14.png"), "--pairs", str(d / "pairs.csv")])
    assert rc == 0, out
    s = json.loads(out)
    td = np.array(DAYS, float)
    e = np.array([0.5 * (err(t - 0.5 / 24)[0] + err(t + 0.5 / 24)[0]) for t in td])
    want = -(e[1:] - e[0])
    for tid in ("T1", "T2"):
        m = s["targets"][tid]
        assert set(m) == {"rmse_mm", "bias_mm", "r", "n"}
        assert m["n"] == len(DAYS) - 1
        # the CSV positions are written with 6 decimals (1 µm): the metrics to 0.01 mm
        assert m["rmse_mm"] == pytest.approx(float(np.sqrt(np.mean(want ** 2))), abs=0.01)
        assert m["bias_mm"] == pytest.approx(float(np.mean(want)), abs=0.01)
    assert s["overall"]["n"] == 2 * (len(DAYS) - 1)
    assert (d / "fig14.png").stat().st_size > 0 and (d / "pairs.csv").is_file()


@pytest.mark.parametrize("argv, message", [
    (["--direction", "north"], "AZ,INC"),
    (["--radius", "-1"], "radius"),
    (["--series", "missing.csv"], "not found"),
])
def test_compare_user_errors_exit_2(files, argv, message):
    d, _ = files
    base = {"--targets": str(d / "targets.shp"), "--series": str(d / "series.csv"),
            "--nodes": str(d / "node_series.csv")}
    for k, v in zip(argv[::2], argv[1::2]):
        base[k] = v if k != "--series" else str(d / v)
    rc, out, err = _run(["compare", "--json"] + [x for kv in base.items() for x in kv])
    assert rc == 2
    assert message in json.loads(out)["error"] and message in err
