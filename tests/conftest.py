"""Shared fixtures of the core test suite (run in both environments)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
#: Real test data, not part of this repository (see ../shared/data/README.md).
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared real-data folder; tests that use it skip when it is absent."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"shared test data not found at {SHARED_DATA} (see shared/data/README.md)")
    return SHARED_DATA


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240613)


# ==== BEGIN synthetic site fixtures (issue 3; owner: the synthetic-site generator) ====
@pytest.fixture(scope="session")
def small_site(tmp_path_factory):
    """A tiny synthetic site (480 × 320 px, 3 days × 2 photos, collapse on day 3), generated
    once per session through the CLI; returns the site folder (``site.toml`` inside)."""
    import contextlib
    import io
    import json

    from diphorm.core.cli import main

    out = tmp_path_factory.mktemp("synthetic") / "site"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["sample", str(out), "--size", "tiny", "--days", "3", "--seed", "0",
                   "--preview", "--json", "--quiet", "--workers", "1"])
    assert rc == 0, buf.getvalue()
    (out / "generate_summary.json").write_text(buf.getvalue())
    json.loads(buf.getvalue())
    return out


@pytest.fixture(scope="session")
def synthetic_site(small_site):
    """Alias of :func:`small_site` for the other stages' tests."""
    return small_site
# ==== END synthetic site fixtures ====


# ==== BEGIN PostGIS server (issue 14; owner: the PostGIS store) ====
if str(Path(__file__).resolve().parent) not in __import__("sys").path:
    __import__("sys").path.insert(0, str(Path(__file__).resolve().parent))
from pgserver import PostgisServer, postgres_bindir  # noqa: E402


@pytest.fixture(scope="session")
def postgis_server():
    """A running PostgreSQL + PostGIS server for the session, its service file in
    ``PGSERVICEFILE`` (so ``postgresql:///?service=diphorm_test`` reaches it); stopped and
    removed at the end. Skips only when the PostgreSQL binaries or psycopg2 are absent."""
    import os
    import shutil

    pytest.importorskip("psycopg2", reason="psycopg2 is not installed (pip install "
                        "psycopg2-binary, or Debian's python3-psycopg2)")
    bindir = postgres_bindir()
    if bindir is None:
        pytest.skip("PostgreSQL server binaries (initdb, pg_ctl) not found: apt install "
                    "postgresql-15 postgresql-15-postgis-3")
    ext = list(Path("/usr/share/postgresql").glob("*/extension/postgis.control"))
    if not ext:
        pytest.skip("PostGIS is not installed: apt install postgresql-15-postgis-3")
    server = PostgisServer(bindir)
    saved = {k: os.environ.get(k) for k in server.env}
    os.environ.update(server.env)
    try:
        yield server
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        server.stop()
        shutil.rmtree(server.dir, ignore_errors=True)
# ==== END PostGIS server ====
