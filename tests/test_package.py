"""scripts/package builds a clean plugin zip."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_package_zip_is_clean(tmp_path):
    out = subprocess.run([sys.executable, str(ROOT / "scripts" / "package"), "--out",
                          str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    (zpath,) = tmp_path.glob("diphorm-*.zip")
    names = zipfile.ZipFile(zpath).namelist()
    assert all(n.startswith("diphorm/") for n in names)
    for required in ("diphorm/metadata.txt", "diphorm/__init__.py", "diphorm/LICENSE",
                     "diphorm/icon.png", "diphorm/processing_algs/provider.py",
                     "diphorm/core/errors.py", "diphorm/diphorm_qgis/plugin.py",
                     "diphorm/diphorm_qgis/requirements.txt", "diphorm/diphorm_qgis/styles.py",
                     "diphorm/diphorm_qgis/styles/nodes3d.qml",
                     "diphorm/diphorm_qgis/styles/arrows.qml",
                     "diphorm/diphorm_qgis/icons/setup.svg", "diphorm/docs/user_guide.md"):
        assert required in names
    for n in names:
        parts = Path(n).parts
        assert parts[1] not in ("tests", "benchmarks", "scripts", ".ci", ".git"), n
        assert "__pycache__" not in parts and not n.endswith(".pyc"), n
        assert not n.startswith("diphorm/sample_project/site/"), n
        assert Path(n).suffix not in (".so", ".pyd", ".dll", ".whl", ".exe"), n
    with zipfile.ZipFile(zpath) as z:  # no compiled file under another name either
        for n in names:
            assert not z.read(n)[:4].startswith((b"\x7fELF", b"MZ")), n
    assert zpath.stat().st_size <= 25 * 1024 * 1024


def _package_module():
    import importlib.machinery
    import importlib.util

    loader = importlib.machinery.SourceFileLoader("diphorm_package", str(ROOT / "scripts/package"))
    spec = importlib.util.spec_from_loader("diphorm_package", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def test_package_refuses_a_binary(tmp_path, monkeypatch):
    import pytest

    mod = _package_module()
    monkeypatch.setattr(mod, "ROOT", tmp_path)
    (tmp_path / "fast.py").write_bytes(b"\x7fELF\x02\x01")  # an ELF header, whatever the name
    (tmp_path / "ok.py").write_text("x = 1\n")
    mod.refuse_binaries([Path("ok.py")])
    with pytest.raises(SystemExit, match="fast.py is a compiled binary"):
        mod.refuse_binaries([Path("ok.py"), Path("fast.py")])


def test_package_refuses_incomplete_metadata(tmp_path):
    # Run the checker on a copy whose metadata lacks "email": exit 1 and the field named.
    mod = _package_module()
    meta = tmp_path / "metadata.txt"
    meta.write_text("\n".join(line for line in (ROOT / "metadata.txt").read_text().splitlines()
                              if not line.startswith("email=")))
    import pytest

    with pytest.raises(SystemExit, match="email"):
        mod.check_metadata(meta)
