"""A windowed series (``run.series_window``): one estimator of the record whatever the history
of runs — a reprocessing, one day at a time, a late photo — and the whole record's solve when
the window holds the record."""

from __future__ import annotations

import csv
import json
import shutil

import pytest

from diphorm.core.cli import main

from .helpers import assert_same_record, copy_site
from .test_run_site import canonical_store

#: A window shorter than the week (7 dates) and a k = 2 network: each run past the third date
#: freezes dates (k + 1 = 3 is the shortest window a network of k = 2 allows).
WINDOW, K = 3, 2


def _site(week_site, dst, window=WINDOW):
    site = copy_site(week_site, dst)
    toml = site / "site.toml"
    text = toml.read_text().replace("min_rating = 3", "min_rating = 1")
    toml.write_text(text.replace("[run]\n", f"[run]\nseries_window = {window}\n", 1)
                    if "[run]\n" in text else text + f"\n[run]\nseries_window = {window}\n")
    return site


def _run(site, capsys, *extra) -> dict:
    rc = main(["run", str(site), "--json", "--quiet", "--workers", "1", "--no-products",
               "--pairing", "network", "--k", str(K), *extra])
    assert rc == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def _series_meta(record) -> dict:
    return {d["key"]: d["value"] for d in map(dict, record["diphorm_meta"])
            if d["key"].startswith("series")}


def assert_same_series(got, want, context):
    """The same series rows and series keys (the alerts and warnings of daily runs are those
    of each day's record: a history, not the series)."""
    assert_same_record({"series": got["series"]}, {"series": want["series"]}, context)
    assert _series_meta(got) == _series_meta(want), context


def _days(site) -> list:
    rows = csv.DictReader(open(site / "truth" / "conditions.csv"))
    return sorted({r["datetime_local"][:10] for r in rows})


@pytest.fixture(scope="module")
def batch(week_site, tmp_path_factory):
    """The week reprocessed in one run with the window, its store and the run's summary."""
    site = _site(week_site, tmp_path_factory.mktemp("batch") / "site")
    rc = main(["run", str(site), "--json", "--quiet", "--workers", "1", "--no-products",
               "--pairing", "network", "--k", str(K)])
    assert rc == 0
    return site, canonical_store(site / "diphorm.gpkg")


def test_a_reprocessing_equals_daily_runs_row_for_row(week_site, batch, tmp_path, capsys):
    """The week run one day at a time (``--to`` each day; the series cache removed before
    every other day, so that the frozen dates come from the cache and from the store) gives
    the series of the one run over the week, row for row."""
    _, want = batch
    site = _site(week_site, tmp_path / "site")
    summaries = []
    for n, day in enumerate(_days(site)):
        if n % 2:
            shutil.rmtree(site / "cache" / "series", ignore_errors=True)
        summaries.append(_run(site, capsys, "--to", day)["cameras"].get("cam1", {}))
    windowed = [s for s in summaries if s.get("series_window") == WINDOW]
    # the window was exercised: several days froze dates and each solved once
    assert len(windowed) >= 3, summaries
    assert all(s["series_solves"] == 1 for s in windowed[1:]), [
        (s.get("photos"), s.get("series_solves"), s.get("series_rows_written")) for s in summaries]
    # a day after the first windowed one writes the window's rows, not the whole record
    assert all(s["series_rows_written"] < s["series_rows"] for s in windowed[1:]), summaries
    assert_same_series(canonical_store(site / "diphorm.gpkg"), want, " (daily against batch)")


def test_a_late_photo_solves_again_from_its_date(week_site, batch, tmp_path, capsys):
    """A photo of the fifth day arrives after the week was run without it: the dates from its
    place on are solved again (not the whole record), and the store equals the reprocessing
    of the whole week."""
    _, want = batch
    site = _site(week_site, tmp_path / "site")
    day = _days(site)[4]
    incoming = site / "incoming" / "cam1"
    held = tmp_path / "held"
    held.mkdir()
    for r in csv.DictReader(open(site / "truth" / "conditions.csv")):
        if r["datetime_local"][:10] == day:
            shutil.move(str(incoming / r["image"]), held / r["image"])
    first = _run(site, capsys)["cameras"]["cam1"]
    assert first["photos"] == 6 and first["series_solves"] > 1, first
    for p in held.iterdir():
        shutil.move(str(p), incoming / p.name)
    late = _run(site, capsys)["cameras"]["cam1"]
    # the late photo is the fifth date (index 4): the solves from the one that first sees it
    # (5 dates) to the last (7): 3, not the 5 of a solve from the start (3…7 dates)
    assert late["photos"] == 7 and late["series_solves"] == 3, late
    assert_same_series(canonical_store(site / "diphorm.gpkg"), want, " (late photo)")


def test_a_window_that_holds_the_record_is_the_whole_solve(week_site, tmp_path, capsys):
    """With the window longer than the record the series is the whole record's solve, bit for
    bit, and its key is the same (a store made without a window is not written again)."""
    whole = _site(week_site, tmp_path / "whole", window=0)
    _run(whole, capsys)
    long = _site(week_site, tmp_path / "long", window=50)
    _run(long, capsys)
    a = canonical_store(whole / "diphorm.gpkg")
    b = canonical_store(long / "diphorm.gpkg")
    assert a["series"] == b["series"]          # exact: the same floats
    assert _series_meta(a) == _series_meta(b)  # the same key, no date fingerprints
    # the window becomes shorter than the record: the series is solved with it
    toml = long / "site.toml"
    toml.write_text(toml.read_text().replace("series_window = 50", f"series_window = {WINDOW}"))
    s = _run(long, capsys)["cameras"]["cam1"]
    assert s["series_window"] == WINDOW and s["series_solves"] > 1, s


def test_a_window_a_network_cannot_judge_is_refused(week_site, tmp_path, capsys):
    site = _site(week_site, tmp_path / "site", window=2)
    rc = main(["run", str(site), "--json", "--quiet", "--workers", "1", "--no-products",
               "--pairing", "network", "--k", "3"])
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rc == 0                  # a camera that cannot run is reported, the run goes on
    reasons = " ".join(f["reason"] for f in out["failed"])
    assert "run.series_window = 2" in reasons and "k = 3" in reasons, out
    # refused before any pair is computed
    assert out["pairs"] == 0, out


def test_the_window_of_each_pairing():
    """Unset: 20 dates, or k + 1 for a larger network (a photo is frozen once its next k are
    paired with it); the reference pairing solves the whole record; a window a network cannot
    judge is named."""
    from diphorm.core.errors import ConfigError
    from diphorm.core.pipeline._run import SERIES_WINDOW, _series_window

    assert _series_window({"series_window": None}, "network", 3) == SERIES_WINDOW == 20
    assert _series_window({"series_window": None}, "network", 25) == 26
    assert _series_window({"series_window": None}, "reference", 3) == 0
    assert _series_window({"series_window": 7}, "reference", 3) == 0
    assert _series_window({"series_window": 2}, "consecutive", 3) == 2
    assert _series_window({"series_window": 0}, "network", 3) == 0
    with pytest.raises(ConfigError, match=r"run.series_window = 3 must be 0 .* more than k = 3"):
        _series_window({"series_window": 3}, "network", 3)
