"""Where photos come from: a local folder or an FTP(S) server (site.toml ``[[sources]]``).

A source lists ``(name, size_bytes)`` pairs, fetches one photo into a temporary file (FTP:
resuming a partial file with REST, reconnecting with an exponential back-off on a dropped
connection or a server that is down), and optionally deletes or moves the photo once its copy
is safely in the site (``after_download``; off by default).

Credentials come only from the environment, ``<env>_USER`` and ``<env>_PASSWORD`` (``env``
defaults to ``DIPHORM_FTP``), or from ``~/.netrc`` (the file named by ``NETRC`` when set);
with neither the login is anonymous. The password is never put in a log line, an exception
message or the store: every message that leaves this module is scrubbed of it.
"""

from __future__ import annotations

import logging
import netrc
import os
import shutil
import time
from pathlib import Path

from ..errors import ConfigError, InputError

__all__ = ["open_source", "FolderSource", "FtpSource", "ftp_credentials", "TransferError"]

log = logging.getLogger("diphorm.acquisition")


class TransferError(InputError):
    """A photo (or the listing) could not be fetched; the next run tries again."""


def ftp_credentials(src) -> tuple[str, str]:
    """(user, password) for an FTP source: environment, then ~/.netrc, then anonymous."""
    user = os.environ.get(f"{src.env}_USER")
    if user:
        return user, os.environ.get(f"{src.env}_PASSWORD", "")
    path = os.environ.get("NETRC") or None
    try:
        entries = netrc.netrc(path)
    except FileNotFoundError:
        entries = None
    except netrc.NetrcParseError as exc:
        # the parser's own message may quote a token of the file: name only file and line
        raise ConfigError(f"{exc.filename or path or '~/.netrc'}: line {exc.lineno}: cannot "
                          f"be parsed (or is readable by others); fix it or use the "
                          f"{src.env}_USER/{src.env}_PASSWORD variables") from None
    auth = entries.authenticators(src.host) if entries is not None else None
    if auth:
        return auth[0] or "anonymous", auth[2] or ""
    return "anonymous", "anonymous@"


class FolderSource:
    """Photos that appear in a local folder (not recursive)."""

    def __init__(self, src):
        self.src = src
        self.label = f"folder {src.path}"

    def listing(self) -> list[tuple[str, int | None]]:
        folder = Path(self.src.path)
        if not folder.is_dir():
            raise TransferError(f"source folder not found: {folder} (sources.path of camera "
                                f"{self.src.camera!r})")
        out = []
        with os.scandir(folder) as it:
            for e in it:
                if e.is_file(follow_symlinks=True):
                    out.append((e.name, e.stat().st_size))
        return sorted(out)

    def fetch(self, name: str, size: int | None, tmp: Path) -> None:
        with open(Path(self.src.path) / name, "rb") as fin, open(tmp, "wb") as fout:
            shutil.copyfileobj(fin, fout, 1 << 20)

    def after(self, name: str) -> None:
        p = Path(self.src.path) / name
        if self.src.after_download == "delete":
            p.unlink()
        elif self.src.after_download == "move":
            dest = Path(self.src.move_to)
            dest = dest if dest.is_absolute() else Path(self.src.path) / dest
            dest.mkdir(parents=True, exist_ok=True)
            os.replace(p, dest / name)

    def close(self) -> None:
        pass


class FtpSource:
    """Photos on an FTP server (passive by default, explicit TLS with ``tls = true``)."""

    def __init__(self, src, sleep=time.sleep):
        self.src = src
        self.label = f"ftp://{src.host}:{src.port}/{(src.remote_dir or '').lstrip('/')}"
        self.user, self._password = ftp_credentials(src)
        self._ftp = None
        self._sleep = sleep

    # ------------------------------------------------------------------ plumbing
    def _scrub(self, text) -> str:
        text = str(text)
        if self._password and len(self._password) >= 1:
            text = text.replace(self._password, "***")
        return text

    def _connect(self):
        import ftplib

        src = self.src
        ftp = ftplib.FTP_TLS(timeout=src.timeout_s) if src.tls else ftplib.FTP(
            timeout=src.timeout_s)
        ftp.connect(src.host, src.port)
        ftp.login(self.user, self._password)
        if src.tls:
            ftp.prot_p()          # protect the data connections too
        ftp.set_pasv(src.passive)
        if src.remote_dir:
            ftp.cwd(src.remote_dir)
        return ftp

    def _drop(self) -> None:
        if self._ftp is not None:
            try:
                self._ftp.close()
            except OSError:  # pragma: no cover - closing a dead socket
                pass
        self._ftp = None

    def _retry(self, what: str, op):
        import ftplib

        src = self.src
        last = None
        for attempt in range(src.retries + 1):
            try:
                if self._ftp is None:
                    self._ftp = self._connect()
                return op(self._ftp)
            except ftplib.error_perm as exc:
                self._drop()
                msg = self._scrub(exc)
                if msg.startswith("530"):
                    raise TransferError(f"{self.label}: login refused for user "
                                        f"{self.user!r} ({msg}); check {src.env}_USER/"
                                        f"{src.env}_PASSWORD or ~/.netrc") from None
                raise TransferError(f"{self.label}: {what}: {msg}") from None
            except (OSError, EOFError, ftplib.error_temp, ftplib.error_reply,
                    ftplib.error_proto) as exc:
                self._drop()
                last = exc
                if attempt < src.retries:
                    wait = src.backoff_s * (2 ** attempt)
                    log.warning("%s: %s failed (%s); retry %d/%d in %.1f s", self.label, what,
                                self._scrub(exc) or type(exc).__name__, attempt + 1,
                                src.retries, wait)
                    self._sleep(wait)
        raise TransferError(f"{self.label}: {what} failed after {src.retries + 1} attempts: "
                            f"{self._scrub(last) or type(last).__name__}") from None

    # ------------------------------------------------------------------ interface
    def listing(self) -> list[tuple[str, int | None]]:
        import ftplib

        def op(ftp):
            try:
                out = [(name, int(f["size"]) if "size" in f else None)
                       for name, f in ftp.mlsd(facts=["type", "size"])
                       if f.get("type", "file") == "file"]
            except ftplib.error_perm:   # no MLSD: names, then SIZE of each
                ftp.voidcmd("TYPE I")
                out = []
                for name in ftp.nlst():
                    try:
                        out.append((name, ftp.size(name)))
                    except ftplib.error_perm:
                        out.append((name, None))
            return sorted(out, key=lambda x: x[0])

        return self._retry("listing", op)

    def fetch(self, name: str, size: int | None, tmp: Path) -> None:
        def op(ftp):
            offset = tmp.stat().st_size if tmp.exists() else 0
            if size is not None and offset > size:
                tmp.unlink()
                offset = 0
            if size is not None and offset == size:
                return
            if offset:
                log.info("%s: resuming %r at byte %d", self.label, name, offset)
            ftp.voidcmd("TYPE I")
            with open(tmp, "ab") as fh:
                ftp.retrbinary(f"RETR {name}", fh.write, rest=offset or None)
            got = tmp.stat().st_size
            if size is not None and got < size:
                raise EOFError(f"transfer of {name!r} stopped at {got} of {size} bytes")

        self._retry(f"download of {name!r}", op)

    def after(self, name: str) -> None:
        mode = self.src.after_download
        if mode == "delete":
            self._retry(f"delete of {name!r}", lambda ftp: ftp.delete(name))
        elif mode == "move":
            target = f"{self.src.move_to.rstrip('/')}/{name}"
            self._retry(f"move of {name!r}", lambda ftp: ftp.rename(name, target))

    def close(self) -> None:
        if self._ftp is not None:
            try:
                self._ftp.quit()
            except Exception:  # noqa: BLE001 - the server may already be gone
                pass
        self._drop()


def open_source(src):
    """The source object of a ``[[sources]]`` entry."""
    return FolderSource(src) if src.type == "folder" else FtpSource(src)
