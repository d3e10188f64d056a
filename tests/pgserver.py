"""A throwaway PostgreSQL + PostGIS server (the tests' ``postgis_server`` fixture and
``benchmarks/bench_store.py``): ``initdb`` in a temporary folder, a Unix socket there, a
service file naming it. Needs Debian's ``postgresql-15`` and ``postgresql-15-postgis-3``."""

from __future__ import annotations

from pathlib import Path

__all__ = ["PostgisServer", "postgres_bindir"]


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


def postgres_bindir():
    import shutil

    for cand in sorted(Path("/usr/lib/postgresql").glob("*/bin"), reverse=True):
        if (cand / "initdb").is_file() and (cand / "pg_ctl").is_file():
            return cand
    found = shutil.which("initdb")
    return Path(found).resolve().parent if found else None
