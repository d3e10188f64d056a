"""``diphorm dic`` through ``diphorm.core.cli.main``: outputs, JSON summary, exit statuses."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from diphorm.core.cli import main
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    d = tmp_path_factory.mktemp("photos")
    ref = fractal_texture((160, 200), seed=8)
    moved = fourier_shift(ref, 1.25, -0.5)
    for name, img in (("ref.png", ref), ("def.png", moved)):
        cv2.imwrite(str(d / name), np.clip(img, 0, 255).round().astype(np.uint8))
    mask = np.full(ref.shape, 255, np.uint8)
    mask[:, :100] = 0
    cv2.imwrite(str(d / "mask.png"), mask)
    cv2.imwrite(str(d / "small.png"), np.zeros((50, 50), np.uint8))
    return d


def _args(d, *extra):
    return [str(d / "ref.png"), str(d / "def.png"), "--patch", "31", "--spacing", "20",
            "--search", "4", *extra]


def test_csv_and_json(photos, tmp_path, capsys):
    out = tmp_path / "nodes.csv"
    assert main(["dic", *_args(photos), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {"nodes", "ok", "median_ncc", "seconds", "out"} <= set(summary)
    assert summary["out"] == str(out) and summary["nodes"] == 7 * 9
    assert summary["ok"] >= 0.9 * summary["nodes"] and summary["median_ncc"] > 0.95
    lines = out.read_text().splitlines()
    assert lines[0] == "x,y,u,v,ncc,sigma,status" and len(lines) == summary["nodes"] + 1
    row = dict(zip(lines[0].split(","), lines[1 + 3 * 9 + 4].split(",")))  # an interior node
    assert row["status"] == "ok"
    # 8-bit rounding of the test photos: 0.02 px per node.
    assert abs(float(row["u"]) - 1.25) < 0.02 and abs(float(row["v"]) + 0.5) < 0.02


def test_gpkg_mask_plot_and_text(photos, tmp_path, capsys):
    import geopandas as gpd

    out = tmp_path / "nodes.gpkg"
    plot = tmp_path / "fig" / "nodes.png"
    code = main(["dic", *_args(photos), "--mask", str(photos / "mask.png"), "--refine",
                 "parabola", "--ncc-min", "0.5", "--percentile", "100", "--out", str(out),
                 "--plot", str(plot), "--quiet"])
    assert code == 0
    text = capsys.readouterr().out
    assert "nodes" in text and str(out) in text
    frame = gpd.read_file(out)
    assert set(frame["status"]) == {"masked", "ok"}
    assert (frame.loc[frame["x"] < 100, "status"] == "masked").all()
    assert plot.stat().st_size > 10_000 and cv2.imread(str(plot)) is not None


@pytest.mark.parametrize("extra, words", [
    (["--out", "n.txt"], "use a .csv or .gpkg"),
    (["--out", "n.csv", "--percentile", "0"], "percentile=0"),
    (["--out", "n.csv", "--patch", "500"], "larger than the image"),
    (["--out", "n.csv", "--plot", "p.tif"], "--plot"),
])
def test_user_errors_exit_2(photos, tmp_path, monkeypatch, capsys, extra, words):
    monkeypatch.chdir(tmp_path)
    assert main(["dic", *_args(photos), *extra]) == 2
    err = capsys.readouterr().err
    assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "n.csv").exists()


def test_missing_and_mismatched_files(photos, tmp_path, capsys):
    out = str(tmp_path / "n.csv")
    assert main(["dic", str(photos / "ref.png"), str(photos / "nope.png"), "--out", out]) == 2
    assert "image not found" in capsys.readouterr().err
    assert main(["dic", str(photos / "ref.png"), str(photos / "small.png"), "--out", out,
                 "--json"]) == 2
    captured = capsys.readouterr()
    assert json.loads(captured.out)["type"] == "InputError"
    assert "differ in size" in captured.err


def test_shape_similarity_and_median_options(photos, tmp_path, capsys):
    out = tmp_path / "nodes.csv"
    code = main(["dic", *_args(photos), "--shape", "affine", "--similarity", "gradient",
                 "--median-threshold", "2", "--percentile", "100", "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert "affine_nodes" in summary and 0 <= summary["affine_nodes"] <= summary["nodes"]
    assert "outlier" in summary["counts"]
    assert summary["ok"] >= 0.8 * summary["nodes"]
    rows = [line.split(",") for line in out.read_text().splitlines()[1:]]
    ok = [r for r in rows if r[-1] == "ok"]
    # A rigid 8-bit shift: the gradient similarity is noisier than NCC on 8-bit levels (we
    # measure ≤ 0.03 px per node against NCC's 0.004 px).
    assert all(abs(float(r[2]) - 1.25) < 0.05 and abs(float(r[3]) + 0.5) < 0.05 for r in ok)


def test_bad_shape_exits_2(photos, tmp_path, capsys):
    code = main(["dic", *_args(photos), "--shape", "affine", "--refine", "parabola", "--out",
                 str(tmp_path / "n.csv")])
    assert code == 2
    assert "affine" in capsys.readouterr().err
