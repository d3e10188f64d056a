"""A tiny synthetic site with a week of photos for the monitoring-run tests (generated once)."""

from __future__ import annotations

import contextlib
import io

import pytest


@pytest.fixture(scope="session")
def week_site(tmp_path_factory):
    """480 × 320 px, 7 days × 2 photos, the collapse on day 4 (round(0.6·7)); its folder."""
    from diphorm.core.cli import main

    out = tmp_path_factory.mktemp("week") / "site"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["sample", str(out), "--size", "tiny", "--days", "7", "--seed", "3",
                   "--json", "--quiet", "--workers", "1"])
    assert rc == 0, buf.getvalue()
    return out
