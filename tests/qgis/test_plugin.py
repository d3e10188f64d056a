"""The plugin loads in QGIS, registers the ``diphorm`` provider in its four toolbox groups, builds
the DIPHORM menu, and says once what is missing."""

from __future__ import annotations

from pathlib import Path
from unittest import mock

import pytest
from qgis.core import QgsApplication

ROOT = Path(__file__).resolve().parents[2]

#: Every algorithm the provider must list, with its toolbox group (one line per algorithm).
EXPECTED_ALGORITHMS = {
    "diphorm:importcamera": "setup",
    "diphorm:calibratecamera": "setup",
    "diphorm:builddepthmap": "setup",
    "diphorm:coregisterclouds": "setup",
    "diphorm:undistortimages": "daily",
    "diphorm:imagedisplacement": "daily",
    "diphorm:projectdisplacements": "daily",
    "diphorm:stabiliseimages": "daily",
    "diphorm:runmonitoring": "daily",
    "diphorm:ingestphotos": "daily",
    "diphorm:rateimages": "daily",
    "diphorm:selectdailyimages": "daily",
    "diphorm:comparetargets": "analysis",
    "diphorm:exportproducts": "export",
}


def _plugin(iface):
    import diphorm

    return diphorm.classFactory(iface)


@pytest.fixture
def fresh_registry(qgis_app, qgis_processing):
    registry = QgsApplication.processingRegistry()
    existing = registry.providerById("diphorm")
    if existing is not None:  # registered by another test's fixture: start clean
        registry.removeProvider(existing)
    return registry


def test_plugin_registers_provider_in_four_groups_and_unloads(fresh_registry):
    from diphorm.processing_algs.algorithm import GROUPS

    iface = mock.MagicMock()
    plugin = _plugin(iface)
    plugin.initGui()
    provider = fresh_registry.providerById("diphorm")
    assert provider is not None and provider.name() == "DIPHORM"
    groups = {a.id(): a.groupId() for a in provider.algorithms()}
    assert {k: groups.get(k) for k in EXPECTED_ALGORITHMS} == EXPECTED_ALGORITHMS
    names = {"setup": "Set-up", "daily": "Daily processing", "analysis": "Analysis",
             "export": "Export"}
    assert GROUPS == names
    for alg in provider.algorithms():
        assert alg.id() == alg.id().lower(), alg.id()
        assert alg.groupId() in GROUPS and alg.group() == GROUPS[alg.groupId()], alg.id()
        assert not alg.icon().isNull(), alg.id()
        help_text = alg.shortHelpString()
        # a geologist's help: the paper's section, the units, the matching command
        assert "§" in help_text and "Command line: diphorm " in help_text, alg.id()
        assert any(u in help_text for u in ("px", "mm", "metres", "degrees")), alg.id()
        assert alg.createInstance().name() == alg.name()
    iface.messageBar().pushWidget.assert_not_called()  # nothing is missing here
    iface.mainWindow().menuBar().insertMenu.assert_called_once()
    menu = plugin.menu
    titles = [a.text() for a in menu.actions() if not a.isSeparator()]
    assert titles == ["Open the sample project", "Run a site…", "Open the report folder…",
                      "Displacement history: click a node or a ROI",
                      "Install the missing Python packages…", "Help: user guide"]
    plugin.unload()
    assert fresh_registry.providerById("diphorm") is None and plugin.menu is None


def test_missing_dependency_gives_one_message_with_install_button(fresh_registry,
                                                                  monkeypatch):
    from qgis.PyQt.QtWidgets import QPushButton, QWidget

    from diphorm.diphorm_qgis import dependencies

    fake = dependencies.Requirement("diphorm_no_such_module", "no-such-package",
                                    installable=True)
    monkeypatch.setitem(dependencies.REQUIRED, fake.module, fake)
    dependencies.missing_dependencies(refresh=True)
    try:
        iface = mock.MagicMock()
        item = QWidget()
        from qgis.PyQt.QtWidgets import QHBoxLayout

        QHBoxLayout(item)
        iface.messageBar().createMessage.return_value = item
        plugin = _plugin(iface)
        plugin.initGui()  # the plugin stays enabled and registers its provider
        provider = fresh_registry.providerById("diphorm")
        assert provider is not None
        assert iface.messageBar().pushWidget.call_count == 1
        text = iface.messageBar().createMessage.call_args[0][1]
        assert text.count("no-such-package") == 1
        buttons = item.findChildren(QPushButton)
        assert [b.text() for b in buttons] == ["Install no-such-package…"]
        alg = provider.algorithm("imagedisplacement")
        ok, why = alg.canExecute()
        assert not ok and "no-such-package" in why
        plugin.unload()
    finally:
        monkeypatch.undo()
        dependencies.missing_dependencies(refresh=True)


def test_menu_run_site_explains_or_opens_the_dialog(fresh_registry, monkeypatch, tmp_path):
    from qgis.PyQt.QtWidgets import QFileDialog, QMessageBox

    from diphorm.diphorm_qgis import plugin as plugin_mod

    plugin = _plugin(mock.MagicMock())
    info = mock.MagicMock()
    monkeypatch.setattr(QMessageBox, "information", info)
    if not plugin._run_algorithm_available():  # before the monitoring run exists
        assert plugin.run_site() is False
        assert "diphorm:runmonitoring" in info.call_args[0][2]
    site = tmp_path / "site.toml"
    site.write_text("")
    monkeypatch.setattr(plugin_mod.DiphormPlugin, "_run_algorithm_available",
                        staticmethod(lambda: True))
    monkeypatch.setattr(QFileDialog, "getOpenFileName",
                        mock.MagicMock(return_value=(str(site), "")))
    from qgis import processing

    dialog = mock.MagicMock()
    monkeypatch.setattr(processing, "execAlgorithmDialog", dialog)
    assert plugin.run_site() is True
    dialog.assert_called_once_with("diphorm:runmonitoring", {"SITE": str(site)})

    # the report folder of the same site: missing → a warning, present → opened
    opened = mock.MagicMock(return_value=True)
    monkeypatch.setattr(plugin_mod.QDesktopServices, "openUrl", opened)
    assert plugin.open_report_folder() is False
    (tmp_path / "products").mkdir()
    assert plugin.open_report_folder() is True
    assert opened.call_args[0][0].toLocalFile() == str(tmp_path / "products")
    assert plugin.open_help() is True
    assert opened.call_args[0][0].toLocalFile().endswith("docs/user_guide.md")


def test_open_sample_project_without_the_project_says_so(fresh_registry, monkeypatch,
                                                         tmp_path):
    from diphorm.diphorm_qgis import plugin as plugin_mod

    monkeypatch.setattr(plugin_mod, "SAMPLE_PROJECT", tmp_path / "absent.qgz")
    plugin = _plugin(mock.MagicMock())
    assert plugin.open_sample_project() is False
    assert "absent.qgz" in plugin.iface.messageBar().pushMessage.call_args[0][1]


def test_qgis_process_lists_the_algorithms(qp_env, qgis_process):
    out = qgis_process(qp_env, "list")
    assert out.returncode == 0, out.stderr
    for alg in EXPECTED_ALGORITHMS:
        assert alg in out.stdout
    helped = qgis_process(qp_env, "help", "diphorm:imagedisplacement")
    assert "Eulerian" in helped.stdout and "REFERENCE" in helped.stdout
