"""``diphorm evaluate``'s ROI phases against a record built from the truth (known errors)."""

from __future__ import annotations

import datetime as dt
import json
import math
import sqlite3

import numpy as np
import pytest

from diphorm.core.cli import main

from .test_run_site import _run_cli, site_copy  # noqa: F401  (the fixture)


def _utc(t: str) -> dt.datetime:
    return dt.datetime.fromisoformat(t.replace("Z", "+00:00"))


def _truth_record(site_dir, offset_mm):
    """Replace the run's series by the truth at the nodes: within each phase (split at the
    collapse, as evaluate splits) the cumulative displacement since the phase's first date is
    the true displacement of the material at the node then; ``offset_mm`` is added at the last
    date. Nodes that restart at the collapse, or without a position, become ``missing``."""
    from diphorm.core.site import load_site
    from diphorm.core.store import _monitoring as ms
    from diphorm.core.store import open_site_store
    from diphorm.core.synthetic import true_displacement

    site = load_site(site_dir)
    with open_site_store(site, create=False) as store:
        times, _, _, restart, _ = ms.series_arrays(store, "cam1")
        nodes = ms.node_table(store, "cam1", ms.first_epoch(store, "cam1"))
    xyz = np.column_stack([nodes["x"], nodes["y"], nodes["z"]])
    use = np.isfinite(xyz).all(axis=1) & ~restart
    meta = json.loads((site_dir / "truth" / "site_truth.json").read_text())
    tc = _utc(meta["collapse_utc"])
    kc = next(k for k, t in enumerate(times) if _utc(t) > tc)
    rows = []
    for k, t in enumerate(times):
        a = 0 if k < kc else kc
        d = true_displacement(site_dir, xyz[use], _utc(t), _utc(times[a])) * 1000.0
        if k == len(times) - 1:
            d = d + np.asarray(offset_mm)
        ok = np.isfinite(d).all(axis=1)
        for n, dn, good in zip(np.flatnonzero(use), d, ok):
            rows.append((*(map(float, dn) if good else (None,) * 3),
                         "ok" if good else "missing", t, int(n)))
        rows += [(None, None, None, "missing", t, int(n)) for n in np.flatnonzero(~use)]
    con = sqlite3.connect(site_dir / "diphorm.gpkg")
    with con:
        con.executemany("UPDATE series SET de_mm = ?, dn_mm = ?, dz_mm = ?, status = ?, "
                        "interpolated = 0 WHERE camera = 'cam1' AND time_utc = ? AND "
                        "node_id = ?", rows)
    con.close()
    return times, kc


def _evaluate(site_dir, capsys) -> dict:
    assert main(["evaluate", str(site_dir), "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_phase_error_tolerance_and_scatter_in_pixels(site_copy, capsys):  # noqa: F811
    """A record equal to the truth: every ROI phase has no error and no scatter, and the
    tolerance is 10 % of the true displacement over the phase in pixels of the nodes' GSD.
    The same record with an offset c (|c| = 5 mm) at its last date: the last phase of every
    ROI has error |c| (mm), |c|/GSD (px), and scatter |c|/√m (px) over its m dates after the
    first — one date of m is off by |c|, the others are exact. Tolerances: 0.02 mm and 1e-4 px
    for the rounding of the stored series (1e-6 mm) and of the reported values (4 decimals)."""
    _run_cli(site_copy, "--no-products", "--pairing", "reference")
    capsys.readouterr()
    times, kc = _truth_record(site_copy, (0.0, 0.0, 0.0))
    exact = _evaluate(site_copy, capsys)
    phases = [ph for roi in exact["rois"].values() for ph in roi["phases"]]
    assert phases and any(ph["true_mm"] > 1.0 for ph in phases)
    for ph in phases:
        assert ph["error_mm"] <= 0.02 and ph["scatter_px"] <= 1e-4
        assert ph["tolerance_px"] == pytest.approx(0.1 * ph["true_mm"] / ph["gsd_mm"],
                                                   abs=1e-4)
        if ph["error_pct"] is not None:
            assert abs(ph["error_pct"]) <= 0.1

    _truth_record(site_copy, (3.0, -4.0, 0.0))
    off = _evaluate(site_copy, capsys)
    last = [roi["phases"][-1] for roi in off["rois"].values() if roi["phases"]]
    # the record has a phase after the collapse, of more than one date
    assert any(ph["from"] == times[kc] for ph in last) and len(times) - 1 - kc >= 2
    for ph in last:
        assert ph["to"] == times[-1]
        m = len(times) - 1 - times.index(ph["from"])
        assert ph["error_mm"] == pytest.approx(5.0, abs=0.02)
        assert ph["error_px"] == pytest.approx(5.0 / ph["gsd_mm"], abs=1e-4)
        assert ph["scatter_px"] == pytest.approx(5.0 / math.sqrt(m) / ph["gsd_mm"], abs=1e-4)
    # the text table shows the three columns
    assert main(["evaluate", str(site_copy)]) == 0
    text = capsys.readouterr().out
    assert "err px  10% px  scatter px" in text
