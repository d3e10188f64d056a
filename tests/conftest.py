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
class PostgisServer:
    """A throwaway PostgreSQL + PostGIS cluster for the tests (``initdb`` in a temporary folder,
    listening only on a Unix socket there). As root, the server runs as ``postgres``
    (PostgreSQL refuses root). ``url`` is a service-file URL, as a monitoring centre writes it.
    """

    SERVICE = "diphorm_test"
    DATABASE = "diphorm_test"

    def __init__(self, bindir: Path):
        import os
        import shutil
        import socket
        import subprocess
        import tempfile

        self.bindir = bindir
        self.dir = Path(tempfile.mkdtemp(prefix="diphorm-pg-"))
        self.data = self.dir / "data"
        self.user = "postgres" if os.geteuid() == 0 else None
        if self.user:
            shutil.chown(self.dir, self.user)
        with socket.socket() as s:      # a free port number names the socket file
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self._sh([str(bindir / "initdb"), "-D", str(self.data), "-U", "postgres", "-A", "trust",
                  "-E", "UTF8", "--no-sync"])
        conf = self.data / "postgresql.conf"
        with open(conf, "a") as fh:
            fh.write(f"\nlisten_addresses = ''\nunix_socket_directories = '{self.dir}'\n"
                     f"port = {self.port}\nfsync = off\nmax_connections = 40\n")
        self.start()
        self.service_file = self.dir / "pg_service.conf"
        self.service_file.write_text(f"[{self.SERVICE}]\nhost={self.dir}\nport={self.port}\n"
                                     f"user=postgres\ndbname={self.DATABASE}\n")
        self.env = {"PGSERVICEFILE": str(self.service_file)}
        subprocess.run([str(bindir.parent / "bin" / "createdb"), "-h", str(self.dir), "-p",
                        str(self.port), "-U", "postgres", self.DATABASE], check=True)
        with self.connect() as con:
            con.cursor().execute("CREATE EXTENSION postgis")
        self.url = f"postgresql:///?service={self.SERVICE}"

    def _sh(self, cmd):
        import subprocess

        if self.user:
            cmd = ["runuser", "-u", self.user, "--", *cmd]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    def start(self) -> None:
        self._sh([str(self.bindir / "pg_ctl"), "-D", str(self.data), "-l",
                  str(self.dir / "server.log"), "-w", "start"])

    def restart(self) -> None:
        """``pg_ctl restart -m fast``: every client connection is cut."""
        self._sh([str(self.bindir / "pg_ctl"), "-D", str(self.data), "-l",
                  str(self.dir / "server.log"), "-m", "fast", "-w", "restart"])

    def stop(self) -> None:
        self._sh([str(self.bindir / "pg_ctl"), "-D", str(self.data), "-m", "immediate", "-w",
                  "stop"])

    def connect(self, **kw):
        """A psycopg2 connection (autocommit) to the test database."""
        import psycopg2

        con = psycopg2.connect(host=str(self.dir), port=self.port, user="postgres",
                               dbname=kw.pop("dbname", self.DATABASE), **kw)
        con.autocommit = True
        return con

    def drop_schema(self, schema: str) -> None:
        with self.connect() as con:
            con.cursor().execute(f'DROP SCHEMA IF EXISTS "{schema}" CASCADE')


def _postgres_bindir():
    import shutil

    for cand in sorted(Path("/usr/lib/postgresql").glob("*/bin"), reverse=True):
        if (cand / "initdb").is_file() and (cand / "pg_ctl").is_file():
            return cand
    found = shutil.which("initdb")
    return Path(found).resolve().parent if found else None


@pytest.fixture(scope="session")
def postgis_server():
    """A running PostgreSQL + PostGIS server for the session, its service file in
    ``PGSERVICEFILE`` (so ``postgresql:///?service=diphorm_test`` reaches it); stopped and
    removed at the end. Skips only when the PostgreSQL binaries or psycopg2 are absent."""
    import os
    import shutil

    pytest.importorskip("psycopg2", reason="psycopg2 is not installed (pip install "
                        "psycopg2-binary, or Debian's python3-psycopg2)")
    bindir = _postgres_bindir()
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
