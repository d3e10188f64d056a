"""DIPHORM's Python dependencies inside QGIS: which are missing, and installing the pure ones.

No qgis import here (the plugin and the tests call it; QGIS supplies the profile folder).

The geo stack (numpy, OpenCV, rasterio, geopandas…) links GDAL/PROJ and must come from the
system that built QGIS (apt, OSGeo4W, the macOS installer). The small packages that Debian lacks
or that are pure Python (laspy, lazrs, piexif, defusedxml) can be installed by the plugin itself
into a folder it owns inside the QGIS profile::

    <profile>/python/diphorm-packages/cp311-linux-x86_64/

with ``pip install --target`` — which needs no root and is allowed on a system Python marked
externally managed (PEP 668: ``--target`` installs outside the managed environment) — from the
exact versions and sha256 hashes of ``requirements.txt`` next to this file
(``--require-hashes --no-deps --only-binary=:all:``: nothing else is downloaded, nothing is
built). The folder name carries the Python version and platform because lazrs is compiled: after
an upgrade from Python 3.11 to 3.13 the old folder is ignored and the button offers a fresh
install. :func:`activate` appends the folder to ``sys.path`` when the plugin starts (appended, so
a package the system provides wins).
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..core.errors import DependencyError

REQUIREMENTS_FILE = Path(__file__).resolve().parent / "requirements.txt"


@dataclass(frozen=True)
class Requirement:
    """A module DIPHORM imports, and where a user gets it."""

    module: str  #: import name
    pypi: str  #: name on PyPI
    debian: str = ""  #: Debian/Ubuntu package ("" when Debian does not package it)
    installable: bool = False  #: pinned in requirements.txt: the plugin's button installs it

    def where(self) -> str:
        """How to get it, in a few words (for the one message that lists what is missing)."""
        if self.installable and self.debian:
            return f"apt: {self.debian}, or the Install button"
        if self.installable:
            return "Install button"
        return f"apt: {self.debian}" if self.debian else f"pip: {self.pypi}"


#: import name → requirement; the order is the order of the message
REQUIRED: dict[str, Requirement] = {r.module: r for r in (
    Requirement("numpy", "numpy", "python3-numpy"),
    Requirement("scipy", "scipy", "python3-scipy"),
    Requirement("cv2", "opencv-python-headless", "python3-opencv"),
    Requirement("rasterio", "rasterio", "python3-rasterio"),
    Requirement("geopandas", "geopandas", "python3-geopandas"),
    Requirement("shapely", "shapely", "python3-shapely"),
    Requirement("pyproj", "pyproj", "python3-pyproj"),
    Requirement("matplotlib", "matplotlib", "python3-matplotlib"),
    Requirement("laspy", "laspy", installable=True),
    Requirement("lazrs", "lazrs", installable=True),
    Requirement("defusedxml", "defusedxml", "python3-defusedxml", installable=True),
    Requirement("piexif", "piexif", "python3-piexif", installable=True),
)}

_cache: list[Requirement] | None = None


def missing_dependencies(refresh: bool = False) -> list[Requirement]:
    """The requirements whose module cannot be imported (cached; ``refresh`` looks again)."""
    global _cache
    if _cache is None or refresh:
        importlib.invalidate_caches()
        _cache = [r for r in REQUIRED.values() if importlib.util.find_spec(r.module) is None]
    return list(_cache)


def missing_message(missing: list[Requirement]) -> str:
    """One sentence naming each missing package once, with where to get it.

    The packages only the Install button provides are grouped:
    ``Missing Python packages: laspy, lazrs (Install button); numpy (apt: python3-numpy)…``.
    """
    button = [r.pypi for r in missing if r.installable and not r.debian]
    items = [f"{', '.join(button)} (Install button)"] if button else []
    items += [f"{r.pypi} ({r.where()})" for r in missing if not (r.installable and not r.debian)]
    return (f"Missing Python packages: {'; '.join(items)}. The commands for Debian/Ubuntu, "
            "Windows and macOS are in the user guide, §1 (DIPHORM › Help: user guide).")


def packages_dir(profile_dir: str | os.PathLike) -> Path:
    """The plugin's package folder in a QGIS profile, for this Python version and platform."""
    tag = f"cp{sys.version_info[0]}{sys.version_info[1]}-{sysconfig.get_platform()}"
    return Path(profile_dir) / "python" / "diphorm-packages" / tag


def activate(profile_dir: str | os.PathLike) -> Path | None:
    """Append the profile's package folder to ``sys.path`` if it exists; return it (or None)."""
    folder = packages_dir(profile_dir)
    if not folder.is_dir():
        return None
    if str(folder) not in sys.path:
        sys.path.append(str(folder))
        importlib.invalidate_caches()
    missing_dependencies(refresh=True)
    return folder


def find_python() -> str:
    """The interpreter QGIS runs on (``sys.executable`` is the QGIS program itself in QGIS).

    Tried in order: ``sys.executable`` if it is a Python, then ``python3.X``/``python3``/
    ``python.exe`` under ``sys.base_exec_prefix`` and ``sys.exec_prefix`` (Debian: /usr/bin,
    OSGeo4W: apps/Python3X, macOS: QGIS.app's framework), then ``python3.X`` on PATH. Each
    candidate must report the same major.minor version as the running Python.
    """
    ver = f"{sys.version_info[0]}.{sys.version_info[1]}"
    names = (f"python{ver}", "python3", "python", "python.exe", "python3.exe")
    candidates = [sys.executable]
    for prefix in dict.fromkeys((sys.base_exec_prefix, sys.exec_prefix)):
        for sub in ("bin", "", "Scripts"):
            candidates += [str(Path(prefix) / sub / n) for n in names]
    candidates += [shutil.which(f"python{ver}") or "", shutil.which("python3") or ""]
    for exe in dict.fromkeys(c for c in candidates if c):
        if not (Path(exe).is_file() and os.access(exe, os.X_OK)):
            continue
        if Path(exe).stem.lower().startswith("qgis"):
            continue  # the QGIS program: never run it with -c
        try:
            out = subprocess.run([exe, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
                                 capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError):
            continue
        if out.returncode == 0 and out.stdout.strip() == ver:
            return exe
    raise DependencyError(
        f"cannot find the Python {ver} interpreter that QGIS uses (looked in "
        f"{sys.base_exec_prefix} and on PATH): install the packages by hand (README, "
        "'Installing the Python packages')")


def pinned_requirements(path: Path | None = None) -> dict[str, str]:
    """PyPI name (lowercase) → its requirement block (``name==version`` and its hashes)."""
    path = path or REQUIREMENTS_FILE
    blocks: dict[str, str] = {}
    text = re.sub(r"\\\n", " ", path.read_text(encoding="utf-8"))
    for line in text.splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            name = re.split(r"[=<>!~ ;\[]", line, maxsplit=1)[0].lower()
            blocks[name] = line
    return blocks


def pip_install_command(python: str, target: Path, requirements: Path,
                        find_links: str | os.PathLike | None = None) -> list[str]:
    """The pip command line: hashes required, wheels only, no dependency resolution."""
    cmd = [python, "-m", "pip", "install", "--disable-pip-version-check", "--no-input",
           "--require-hashes", "--no-deps", "--only-binary=:all:", "--upgrade",
           "--target", str(target), "-r", str(requirements)]
    if find_links is not None:  # a local wheel folder instead of PyPI (tests, offline sites)
        cmd += ["--no-index", "--find-links", str(find_links)]
    return cmd


def install(profile_dir: str | os.PathLike, packages: list[str], *, python: str | None = None,
            find_links: str | os.PathLike | None = None,
            requirements: Path | None = None, timeout: float = 900) -> Path:
    """Install the pinned ``packages`` (PyPI names) into :func:`packages_dir` and activate it.

    Raises :class:`DependencyError` naming a package that is not pinned, a missing pip, or
    pip's own reason (no wheel for this Python/platform, a hash mismatch, no network).
    """
    requirements = Path(requirements or REQUIREMENTS_FILE)
    pinned = pinned_requirements(requirements)
    unknown = [p for p in packages if p.lower() not in pinned]
    if unknown:
        raise DependencyError(
            f"{', '.join(unknown)}: not pinned in {requirements.name}; the plugin installs only "
            f"{', '.join(sorted(pinned))} — install the others with your system's packages")
    python = python or find_python()
    check = subprocess.run([python, "-m", "pip", "--version"], capture_output=True, text=True)
    if check.returncode:
        raise DependencyError(
            f"{python} has no pip: on Debian/Ubuntu run 'sudo apt install python3-pip', then "
            "press Install again")
    target = packages_dir(profile_dir)
    target.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="diphorm-pip-") as tmp:
        req = Path(tmp) / "requirements.txt"
        req.write_text("\n".join(pinned[p.lower()] for p in packages) + "\n", encoding="utf-8")
        try:
            out = subprocess.run(pip_install_command(python, target, req, find_links),
                                 capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            raise DependencyError(f"pip did not finish in {timeout:.0f} s (network?)") from exc
    if out.returncode:
        lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
        reason = " ".join(ln.strip() for ln in lines if ln.startswith("ERROR"))
        raise DependencyError(
            f"pip could not install {', '.join(packages)} into {target}: "
            f"{reason or (lines[-1] if lines else 'exit status %d' % out.returncode)}")
    activate(profile_dir)
    return target
