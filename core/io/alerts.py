"""Alerts out of DIPHORM: the alert JSON file and the notification hook.

The hook is a command and/or a URL that the *person running the site* configures — in the
environment (``DIPHORM_ALERT_COMMAND``, ``DIPHORM_ALERT_URL``), in their own settings file
(``$XDG_CONFIG_HOME/diphorm/settings.toml``, default ``~/.config/diphorm/settings.toml``,
table ``[alerts]`` with ``command`` and ``url``) or passed by the caller (the QGIS plugin's
settings). It is never read from the site folder, which may come from someone else: a
``site.toml`` must not be able to make this machine run a program or call a server.

The command is run without a shell (``shlex`` split), the alert JSON on its stdin; the URL
(http or https) receives it as the body of a POST with ``Content-Type: application/json``.
"""

from __future__ import annotations

import json
import os
import shlex
import subprocess
from pathlib import Path

from ..errors import ConfigError, InputError

__all__ = ["alert_hook_settings", "notify_alert", "write_alert_json"]

ENV_COMMAND = "DIPHORM_ALERT_COMMAND"
ENV_URL = "DIPHORM_ALERT_URL"


def _user_settings_file(environ) -> Path:
    base = environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "diphorm" / "settings.toml"


def alert_hook_settings(settings: dict | None = None, environ=None) -> dict:
    """The hook to call: ``{"command": str | None, "url": str | None, "source": …}``.

    Precedence: ``settings`` given by the caller, then the environment, then the user's
    settings file. Never the site folder.
    """
    environ = os.environ if environ is None else environ
    if settings and (settings.get("command") or settings.get("url")):
        return {"command": settings.get("command") or None, "url": settings.get("url") or None,
                "source": "caller settings"}
    cmd, url = environ.get(ENV_COMMAND), environ.get(ENV_URL)
    if cmd or url:
        return {"command": cmd or None, "url": url or None, "source": "environment"}
    f = _user_settings_file(environ)
    if f.is_file():
        from ..site import _toml_module

        try:
            doc = _toml_module().loads(f.read_text(encoding="utf-8"))
        except Exception as exc:  # tomllib / tomli raise their own TOMLDecodeError
            raise ConfigError(f"{f}: not valid TOML: {exc}") from exc
        table = doc.get("alerts", {})
        if not isinstance(table, dict):
            raise ConfigError(f"{f}: [alerts] must be a table")
        if table.get("command") or table.get("url"):
            return {"command": table.get("command") or None, "url": table.get("url") or None,
                    "source": str(f)}
    return {"command": None, "url": None, "source": None}


def write_alert_json(path, alert: dict) -> Path:
    """Write one alert (or a list of alerts) as JSON, atomically."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp = p.with_name(f".{p.stem}.tmp{os.getpid()}{p.suffix}")
    tmp.write_text(json.dumps(alert, indent=2, default=str), encoding="utf-8")
    os.replace(tmp, p)
    return p


def notify_alert(alert: dict, settings: dict | None = None, environ=None,
                 timeout_s: float = 20.0) -> list[dict]:
    """Call the configured hook(s) with ``alert`` as JSON; returns one result per hook.

    Each result: ``{"hook": "command" | "url", "ok": bool, "detail": str}``. A failing hook
    does not raise (an alert must never stop the run); an invalid configuration does
    (:class:`~diphorm.core.errors.ConfigError`).
    """
    hook = alert_hook_settings(settings, environ)
    body = json.dumps(alert, default=str).encode("utf-8")
    results = []
    if hook["command"]:
        argv = shlex.split(hook["command"])
        if not argv:
            raise ConfigError(f"alert command from {hook['source']} is empty")
        try:
            r = subprocess.run(argv, input=body, capture_output=True, timeout=timeout_s,
                               check=False)
            results.append({"hook": "command", "ok": r.returncode == 0,
                            "detail": f"exit {r.returncode}" + (
                                f": {r.stderr.decode(errors='replace').strip()[:200]}"
                                if r.returncode else "")})
        except (OSError, subprocess.TimeoutExpired) as exc:
            results.append({"hook": "command", "ok": False, "detail": str(exc)})
    if hook["url"]:
        import urllib.error
        import urllib.request

        url = hook["url"]
        if not url.lower().startswith(("http://", "https://")):
            raise InputError(f"alert URL from {hook['source']} must be http:// or https://, "
                             f"got {url!r}")
        req = urllib.request.Request(url, data=body, method="POST",
                                     headers={"Content-Type": "application/json",
                                              "User-Agent": "DIPHORM alert"})
        try:
            with urllib.request.urlopen(req, timeout=timeout_s) as resp:  # noqa: S310
                results.append({"hook": "url", "ok": 200 <= resp.status < 300,
                                "detail": f"HTTP {resp.status}"})
        except (urllib.error.URLError, OSError) as exc:
            results.append({"hook": "url", "ok": False, "detail": str(exc)})
    return results
