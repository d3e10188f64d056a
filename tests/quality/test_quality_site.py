"""ingest → rate → select on the tiny synthetic site, through the CLI (--json), incremental."""

from __future__ import annotations

import json
import shutil

import pytest

from diphorm.core.cli import main


@pytest.fixture
def site_copy(small_site, tmp_path):
    """A private copy of the session's tiny site (ingestion writes into the site folder)."""
    dst = tmp_path / "site"
    shutil.copytree(small_site, dst, ignore=shutil.ignore_patterns(
        "displacement", "depth", "diphorm.gpkg", "images", "quarantine", "products"))
    return dst


def _json(capsys, argv):
    rc = main(argv + ["--json", "--quiet"])
    out = capsys.readouterr().out
    return rc, json.loads(out)


def test_daily_chain_is_incremental(site_copy, capsys):
    s = str(site_copy)
    rc, ing = _json(capsys, ["ingest", s])
    assert rc == 0 and len(ing["new"]) == 6 and ing["quarantined"] == []
    rc, rated = _json(capsys, ["rate", s])
    assert rc == 0 and len(rated["images"]) == 6
    labels = {r["image"] for r in json.loads(json.dumps(rated))["images"]}
    truth = (site_copy / "truth" / "labels.csv").read_text().split()
    assert labels == {line.split(",")[0] for line in truth[1:]}
    for r in rated["images"]:
        assert 1 <= r["rating"] <= 5 and r["reason"] in (
            "ok", "fog", "haze", "snow", "rain", "darkness", "glare", "shadow",
            "obstruction", "blur")
        assert r["time"].endswith("Z") and "ncc_share" in r["measures"]
    # the generator's first clear photo (the GCP photo) is the camera's reference: NCC 1
    ref = [r for r in rated["images"] if r["measures"].get("clear")]
    assert len(ref) == 1 and ref[0]["measures"]["ncc_share"] == pytest.approx(1.0)
    rc, again = _json(capsys, ["rate", s])
    assert rc == 0 and again["images"] == []
    rc, forced = _json(capsys, ["rate", s, "--force"])
    assert [(r["image"], r["rating"]) for r in forced["images"]] == [
        (r["image"], r["rating"]) for r in rated["images"]]
    rc, sel = _json(capsys, ["select", s])
    assert rc == 0
    days = {(x["camera"], x["day"]) for x in sel["selected"]} | {
        (g["camera"], g["day"]) for g in sel["gaps"]}
    assert len(days) == 3                      # three local days, each selected or a gap
    for x in sel["selected"]:
        assert x["rating"] >= 2
    rc, sel2 = _json(capsys, ["select", s])
    assert (sel2["selected"], sel2["gaps"], sel2["changed_days"]) == (
        sel["selected"], sel["gaps"], 0)
    rc, rep = _json(capsys, ["quality", "report", s])
    assert rc == 0 and rep["photos"] == 6 and len(rep["rating_confusion"]) == 5
    assert (site_copy / "products" / "quality" / "contact_sheet.png").is_file()


def test_train_needs_enough_labels(site_copy, capsys):
    s = str(site_copy)
    assert main(["ingest", s, "--quiet"]) == 0
    capsys.readouterr()
    rc, out = _json(capsys, ["quality", "train", str(site_copy / "truth" / "labels.csv"),
                             "--site", s])
    assert rc == 2 and "at least 10" in out["error"]
