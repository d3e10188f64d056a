"""FTP ingestion against a real server (pyftpdlib on 127.0.0.1) with injected faults."""

from __future__ import annotations

import datetime as dt
import logging
import socket
import threading
import time

import pytest
from acq_helpers import jpeg_bytes

from diphorm.core.acquisition import ingest_site
from diphorm.core.store import open_site_store
from diphorm.core.store._acquisition import catalogue

pyftpdlib = pytest.importorskip("pyftpdlib", reason="pyftpdlib (a test dependency) is missing")
from pyftpdlib.authorizers import DummyAuthorizer  # noqa: E402
from pyftpdlib.filesystems import AbstractedFS  # noqa: E402
from pyftpdlib.handlers import FTPHandler  # noqa: E402
from pyftpdlib.servers import FTPServer  # noqa: E402

# pyftpdlib 1.5 imports asyncore/asynchat (deprecated in Python 3.11)
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")

PASSWORD = "Pw-7d1e!x"
NOW = dt.datetime(2023, 11, 1, 12, 0, tzinfo=dt.timezone.utc)


class _Short:
    """A file whose first read stops after ``n`` bytes: the transfer ends early."""

    def __init__(self, fh, n):
        self._fh, self._left = fh, n

    def read(self, size=-1):
        if self._left <= 0:
            return b""
        data = self._fh.read(min(size if size > 0 else self._left, self._left))
        self._left -= len(data)
        return data

    def __getattr__(self, name):
        return getattr(self._fh, name)


class FaultyFS(AbstractedFS):
    """Cuts the first download of each name in ``drop`` after 1000 bytes, and lists two
    unsafe names that do not exist (a '../' name and a name with a newline)."""

    drop: set = set()
    retr_calls: list = []

    def open(self, filename, mode):
        fh = super().open(filename, mode)
        name = filename.rsplit("/", 1)[-1]
        FaultyFS.retr_calls.append(name)
        if "r" in mode and name in FaultyFS.drop:
            FaultyFS.drop.discard(name)
            return _Short(fh, 1000)
        return fh

    def format_mlsx(self, basedir, listing, perms, facts, ignore_err=True):
        yield from super().format_mlsx(basedir, listing, perms, facts, ignore_err)
        yield b"type=file;size=1200; ../evil.jpg\r\n"
        yield b"type=file;size=1200; bad\nname.jpg\r\n"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, home, port, certfile=None):
        auth = DummyAuthorizer()
        auth.add_user("cam", PASSWORD, str(home), perm="elradfmw")
        if certfile is None:
            handler = type("H", (FTPHandler,), {})
        else:
            from pyftpdlib.handlers import TLS_FTPHandler

            handler = type("H", (TLS_FTPHandler,), {})
            handler.certfile = str(certfile)
            handler.tls_control_required = handler.tls_data_required = True
        handler.authorizer = auth
        handler.abstracted_fs = FaultyFS
        handler.use_sendfile = False      # reads go through FaultyFS (the cut)
        self.server = FTPServer(("127.0.0.1", port), handler)
        self.thread = threading.Thread(target=self.server.serve_forever,
                                       kwargs=dict(timeout=0.05, blocking=True,
                                                   handle_exit=False), daemon=True)
        self.thread.start()

    def stop(self):
        self.server.close_all()
        self.thread.join(5)


@pytest.fixture
def ftp_home(tmp_path):
    home = tmp_path / "ftphome"
    home.mkdir()
    FaultyFS.drop = set()
    FaultyFS.retr_calls = []
    return home


def _ftp_site(make_site, port, extra=""):
    return make_site([f'[[sources]]\ncamera = "cam1"\ntype = "ftp"\nhost = "127.0.0.1"\n'
                      f'port = {port}\nretries = 4\nbackoff_s = 0.2\ntimeout_s = 5\n{extra}'])


def _everything_outside(tmp_path, site_root, home):
    return sorted(p for p in tmp_path.rglob("*") if p.is_file()
                  and site_root not in p.parents and home not in p.parents)


def test_ftp_with_faults(make_site, ftp_home, tmp_path, monkeypatch, caplog):
    caplog.set_level(logging.DEBUG)
    monkeypatch.setenv("DIPHORM_FTP_USER", "cam")
    monkeypatch.setenv("DIPHORM_FTP_PASSWORD", PASSWORD)
    photos = {f"CAM1_20231030_{h:02d}3000.jpg": jpeg_bytes(dt.datetime(2023, 10, 30, h, 30),
                                                           seed=h) for h in (7, 10, 13)}
    photos["CAM1_20231030_163000.jpg"] = photos["CAM1_20231030_103000.jpg"]   # same photo twice
    good = jpeg_bytes(dt.datetime(2023, 10, 30, 17, 0), seed=17)
    photos["CAM1_20231030_170000.jpg"] = good[: len(good) - 300]                # truncated
    for name, data in photos.items():
        (ftp_home / name).write_bytes(data)
    FaultyFS.drop = {"CAM1_20231030_133000.jpg"}      # connection cut after 1000 bytes
    port = _free_port()
    site = _ftp_site(make_site, port)
    before = _everything_outside(tmp_path, site.root, ftp_home)
    # the server is down when the ingestion starts, and comes up 0.5 s later
    holder = {}
    timer = threading.Timer(0.5, lambda: holder.setdefault("s", Server(ftp_home, port)))
    timer.start()
    try:
        with open_site_store(site) as store:
            t0 = time.perf_counter()
            rep = ingest_site(site, store, now=NOW)
            waited = time.perf_counter() - t0
            rows = {r["name"]: r for r in catalogue(store)}
            again = ingest_site(site, store, now=NOW)
            n_rows = len(catalogue(store))
    finally:
        timer.join()
        holder["s"].stop()
    assert waited >= 0.4                        # it did wait for the server (back-off)
    assert rep.errors == []
    ok = sorted(n for n, r in rows.items() if r["status"] == "ok")
    assert ok == ["CAM1_20231030_073000.jpg", "CAM1_20231030_103000.jpg",
                  "CAM1_20231030_133000.jpg"]
    for name in ok:                              # nothing lost: byte-identical copies
        assert (site.root / rows[name]["path"]).read_bytes() == photos[name]
    q = {x["name"]: x["reason"] for x in rep.quarantined}
    assert q["CAM1_20231030_163000.jpg"].startswith("duplicate")
    assert q["CAM1_20231030_170000.jpg"].startswith("truncated")
    refused = {r["name"]: r["reason"] for r in rep.refused}
    assert "path separator" in refused["'../evil.jpg'"]
    # the listing line with a newline splits in two: neither piece is a usable name
    assert "empty name" in refused["''"] and "does not match" in refused["'bad'"]
    assert any("resuming 'CAM1_20231030_133000.jpg' at byte 1000" in r.getMessage()
               for r in caplog.records)
    # nothing duplicated, nothing fetched twice, nothing outside the site
    assert (len(again.new), again.skipped, n_rows) == (0, 5, 5)
    assert FaultyFS.retr_calls.count("CAM1_20231030_073000.jpg") == 1
    assert _everything_outside(tmp_path, site.root, ftp_home) == before
    assert not (tmp_path / "evil.jpg").exists() and not (site.root / "evil.jpg").exists()
    assert not any(PASSWORD in r.getMessage() for r in caplog.records)
    assert PASSWORD.encode() not in (site.root / "diphorm.gpkg").read_bytes()


def test_wrong_credentials_fail_cleanly(make_site, ftp_home, tmp_path, monkeypatch, caplog):
    caplog.set_level(logging.DEBUG)
    monkeypatch.setenv("DIPHORM_FTP_USER", "cam")
    monkeypatch.setenv("DIPHORM_FTP_PASSWORD", "wrong-" + PASSWORD)
    (ftp_home / "CAM1_20231030_103000.jpg").write_bytes(
        jpeg_bytes(dt.datetime(2023, 10, 30, 10, 30)))
    port = _free_port()
    server = Server(ftp_home, port)
    try:
        site = _ftp_site(make_site, port)
        with open_site_store(site) as store:
            rep = ingest_site(site, store, now=NOW)
            assert catalogue(store) == []
    finally:
        server.stop()
    assert len(rep.errors) == 1 and "login refused for user 'cam'" in rep.errors[0]["error"]
    assert PASSWORD not in rep.errors[0]["error"]
    assert not any(PASSWORD in r.getMessage() for r in caplog.records)
    assert (ftp_home / "CAM1_20231030_103000.jpg").is_file()


def test_netrc_credentials_and_delete_after_download(make_site, ftp_home, tmp_path,
                                                     monkeypatch):
    monkeypatch.delenv("DIPHORM_FTP_USER", raising=False)
    netrc = tmp_path / "netrc"
    netrc.write_text(f"machine 127.0.0.1 login cam password {PASSWORD}\n")
    netrc.chmod(0o600)
    monkeypatch.setenv("NETRC", str(netrc))
    (ftp_home / "CAM1_20231030_103000.jpg").write_bytes(
        jpeg_bytes(dt.datetime(2023, 10, 30, 10, 30)))
    port = _free_port()
    server = Server(ftp_home, port)
    try:
        site = _ftp_site(make_site, port, 'after_download = "delete"\n')
        with open_site_store(site) as store:
            rep = ingest_site(site, store, now=NOW)
    finally:
        server.stop()
    assert [r["name"] for r in rep.new] == ["CAM1_20231030_103000.jpg"]
    assert not (ftp_home / "CAM1_20231030_103000.jpg").exists()
    assert (site.root / "images" / "cam1" / "CAM1_20231030_103000.jpg").is_file()


def _self_signed(tmp_path):
    import shutil
    import subprocess

    if shutil.which("openssl") is None:
        pytest.skip("the openssl command is needed to make a test certificate")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout",
                    str(key), "-out", str(cert), "-days", "1", "-subj", "/CN=127.0.0.1",
                    "-addext", "subjectAltName=IP:127.0.0.1"], check=True,
                   capture_output=True)
    both = tmp_path / "server.pem"
    both.write_text(key.read_text() + cert.read_text())
    return cert, both


def test_ftps_verifies_the_server_certificate(make_site, ftp_home, tmp_path, monkeypatch):
    pytest.importorskip("OpenSSL", reason="pyftpdlib's FTPS server needs pyOpenSSL")
    monkeypatch.setenv("DIPHORM_FTP_USER", "cam")
    monkeypatch.setenv("DIPHORM_FTP_PASSWORD", PASSWORD)
    cert, server_pem = _self_signed(tmp_path)
    (ftp_home / "CAM1_20231030_103000.jpg").write_bytes(
        jpeg_bytes(dt.datetime(2023, 10, 30, 10, 30)))
    port = _free_port()
    server = Server(ftp_home, port, certfile=server_pem)
    try:
        # an unknown (self-signed) certificate is refused, once, without retrying
        site = _ftp_site(make_site, port, "tls = true\n")
        with open_site_store(site) as store:
            rep = ingest_site(site, store, now=NOW)
            assert catalogue(store) == []
        assert len(rep.errors) == 1 and "TLS failed" in rep.errors[0]["error"]
        # trusting the camera's certificate: the photo arrives over TLS
        (site.root / "site.toml").write_text((site.root / "site.toml").read_text().replace(
            "tls = true", f'tls = true\ntls_ca = "{cert}"'))
        from diphorm.core.site import load_site

        site = load_site(site.root)
        with open_site_store(site) as store:
            rep = ingest_site(site, store, now=NOW)
    finally:
        server.stop()
    assert rep.errors == [] and [r["name"] for r in rep.new] == ["CAM1_20231030_103000.jpg"]
