"""The dependency installer: pip --target into a temporary QGIS profile, from a local wheel folder.

No network: every install here is ``--no-index --find-links`` on a wheel this test builds (a
tiny pure-Python package), pinned by its real sha256 in a requirements file like the one the
plugin ships. The system Python of Debian 12 is marked externally managed (PEP 668); one test
installs with it to show that ``--target`` is allowed there.
"""

from __future__ import annotations

import base64
import hashlib
import importlib
import os
import sys
import zipfile
from pathlib import Path
from unittest import mock

import pytest

from diphorm.core.errors import DependencyError
from diphorm.diphorm_qgis import dependencies

PKG = "diphorm_fakepkg"  # import name
DIST = "diphorm-fakepkg"  # PyPI name
VERSION = "1.2.3"


def _record_line(name: str, data: bytes) -> str:
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{name},sha256={digest},{len(data)}"


def build_wheel(folder: Path, version: str = VERSION) -> Path:
    """A valid py3-none-any wheel of ``diphorm_fakepkg`` whose module holds its version."""
    info = f"{PKG}-{version}.dist-info"
    files = {
        f"{PKG}/__init__.py": f'VERSION = "{version}"\n'.encode(),
        f"{info}/METADATA": (f"Metadata-Version: 2.1\nName: {DIST}\nVersion: {version}\n"
                             ).encode(),
        f"{info}/WHEEL": b"Wheel-Version: 1.0\nGenerator: diphorm-test\nRoot-Is-Purelib: true\n"
                         b"Tag: py3-none-any\n",
    }
    record = [_record_line(n, d) for n, d in files.items()] + [f"{info}/RECORD,,"]
    files[f"{info}/RECORD"] = ("\n".join(record) + "\n").encode()
    folder.mkdir(parents=True, exist_ok=True)
    wheel = folder / f"{PKG}-{version}-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as z:
        for name, data in files.items():
            z.writestr(name, data)
    return wheel


def requirements_for(wheel: Path, path: Path, sha256: str | None = None) -> Path:
    sha256 = sha256 or hashlib.sha256(wheel.read_bytes()).hexdigest()
    path.write_text(f"# test pins\n{DIST}=={VERSION} \\\n    --hash=sha256:{sha256}\n")
    return path


@pytest.fixture
def offline_pip(monkeypatch):
    """No pip configuration of this machine (its find-links, constraints) reaches the test."""
    monkeypatch.setenv("PIP_CONFIG_FILE", os.devnull)
    for key in [k for k in os.environ if k.startswith("PIP_") and k != "PIP_CONFIG_FILE"]:
        monkeypatch.delenv(key)


@pytest.fixture
def clean_import():
    """Forget the fake package and the profile folders on sys.path after the test."""
    before = list(sys.path)
    yield
    sys.path[:] = before
    sys.modules.pop(PKG, None)
    importlib.invalidate_caches()
    # forget the cache; the next check looks again, after monkeypatch restored REQUIRED
    # (monkeypatch is torn down after this fixture)
    dependencies._cache = None


@pytest.fixture
def wheel_folder(tmp_path):
    folder = tmp_path / "wheels"
    build_wheel(folder)
    return folder


def test_install_into_profile_folder_and_import(tmp_path, wheel_folder, offline_pip,
                                                clean_import):
    profile = tmp_path / "profiles" / "default"
    req = requirements_for(next(wheel_folder.glob("*.whl")), tmp_path / "req.txt")
    target = dependencies.install(profile, [DIST], find_links=wheel_folder, requirements=req)
    tag = f"cp{sys.version_info[0]}{sys.version_info[1]}"
    assert target.parent == profile / "python" / "diphorm-packages"
    assert target.name.startswith(tag + "-")
    assert str(target) in sys.path  # activated at once
    mod = importlib.import_module(PKG)
    assert mod.VERSION == VERSION and Path(mod.__file__).is_relative_to(target)
    # a new session (plugin start) finds it through activate()
    sys.path.remove(str(target))
    assert dependencies.activate(profile) == target and str(target) in sys.path


def test_wrong_hash_is_refused_and_nothing_installed(tmp_path, wheel_folder, offline_pip,
                                                     clean_import):
    profile = tmp_path / "profile"
    req = requirements_for(next(wheel_folder.glob("*.whl")), tmp_path / "req.txt",
                           sha256="0" * 64)
    with pytest.raises(DependencyError, match="(?i)hash"):
        dependencies.install(profile, [DIST], find_links=wheel_folder, requirements=req)
    assert not (dependencies.packages_dir(profile) / PKG).exists()


def test_unpinned_package_is_refused_before_pip(tmp_path, wheel_folder, clean_import):
    req = requirements_for(next(wheel_folder.glob("*.whl")), tmp_path / "req.txt")
    with pytest.raises(DependencyError, match="numpy: not pinned"):
        dependencies.install(tmp_path, ["numpy"], find_links=wheel_folder, requirements=req)


@pytest.mark.skipif(not Path("/usr/bin/python3").exists(), reason="no system Python")
def test_externally_managed_system_python_installs_with_target(tmp_path, wheel_folder,
                                                               offline_pip, clean_import):
    import subprocess
    import sysconfig

    stdlib = subprocess.run(["/usr/bin/python3", "-c",
                             "import sysconfig; print(sysconfig.get_path('stdlib'))"],
                            capture_output=True, text=True).stdout.strip()
    if not (Path(stdlib) / "EXTERNALLY-MANAGED").exists():
        pytest.skip("the system Python is not marked externally managed (PEP 668)")
    probe = subprocess.run(["/usr/bin/python3", "-m", "pip", "--version"], capture_output=True)
    if probe.returncode:
        pytest.skip("the system Python has no pip (python3-pip)")
    if sysconfig.get_python_version() != subprocess.run(
            ["/usr/bin/python3", "-c", "import sysconfig; print(sysconfig.get_python_version())"],
            capture_output=True, text=True).stdout.strip():
        pytest.skip("the system Python is not the version of this venv")
    req = requirements_for(next(wheel_folder.glob("*.whl")), tmp_path / "req.txt")
    target = dependencies.install(tmp_path / "profile", [DIST], python="/usr/bin/python3",
                                  find_links=wheel_folder, requirements=req)
    assert (target / PKG / "__init__.py").read_text() == f'VERSION = "{VERSION}"\n'


def test_plugin_button_asks_then_installs(tmp_path, wheel_folder, offline_pip, clean_import,
                                          qgis_app, qgis_processing, monkeypatch):
    from qgis.PyQt.QtWidgets import QMessageBox

    from diphorm.diphorm_qgis import plugin as plugin_mod

    req = requirements_for(next(wheel_folder.glob("*.whl")), tmp_path / "req.txt")
    monkeypatch.setattr(dependencies, "REQUIREMENTS_FILE", req)
    monkeypatch.setitem(dependencies.REQUIRED, PKG,
                        dependencies.Requirement(PKG, DIST, installable=True))
    monkeypatch.setenv(plugin_mod.WHEELS_ENV, str(wheel_folder))
    profile = tmp_path / "profile"
    plugin = plugin_mod.DiphormPlugin(mock.MagicMock())
    plugin.profile_dir = str(profile)

    # the user says No: nothing is installed
    monkeypatch.setattr(QMessageBox, "question",
                        mock.MagicMock(return_value=QMessageBox.StandardButton.No))
    assert plugin.install_missing() is False
    assert not dependencies.packages_dir(profile).exists()

    # the user says Yes: installed, importable, the success message says where
    asked = mock.MagicMock(return_value=QMessageBox.StandardButton.Yes)
    monkeypatch.setattr(QMessageBox, "question", asked)
    assert plugin.install_missing() is True
    question = asked.call_args[0][2]
    assert DIST in question and str(dependencies.packages_dir(profile)) in question
    assert importlib.import_module(PKG).VERSION == VERSION
    assert all(r.module != PKG for r in dependencies.missing_dependencies())
    text = plugin.iface.messageBar().pushMessage.call_args[0][1]
    assert "Installed diphorm-fakepkg" in text and "ready" in text


def test_shipped_pins_cover_every_installable_requirement():
    pinned = dependencies.pinned_requirements()
    installable = {r.pypi for r in dependencies.REQUIRED.values() if r.installable}
    assert installable == set(pinned)
    for name, block in pinned.items():
        assert f"{name}==" in block and "--hash=sha256:" in block, block
        for digest in block.split("--hash=sha256:")[1:]:
            assert len(digest.split()[0]) == 64
    # lazrs is compiled: one hash per (Python, platform) wheel, at least Linux/Windows/macOS
    assert pinned["lazrs"].count("--hash=") >= 15


def test_missing_message_names_each_package_once():
    missing = [dependencies.REQUIRED[m] for m in ("numpy", "laspy", "lazrs", "piexif")]
    text = dependencies.missing_message(missing)
    listed = text.split(": ", 1)[1].split(". The commands", 1)[0].split("; ")
    assert listed == ["laspy, lazrs (Install button)", "numpy (apt: python3-numpy)",
                      "piexif (apt: python3-piexif, or the Install button)"]
