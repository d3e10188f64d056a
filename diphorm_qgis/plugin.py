"""The DIPHORM plugin class: the Processing provider, the DIPHORM menu, the dependency message.

Thin by design: every action calls Processing, the dependency helper or the desktop services.
"""

from __future__ import annotations

import os
from pathlib import Path

from qgis.core import QgsApplication, QgsProject, QgsSettings
from qgis.PyQt.QtCore import QCoreApplication, Qt, QUrl
from qgis.PyQt.QtGui import QDesktopServices, QIcon
from qgis.PyQt.QtWidgets import QApplication, QFileDialog, QMenu, QMessageBox, QPushButton

from ..core.errors import DependencyError
from . import dependencies
from .compat import MESSAGE_CRITICAL, MESSAGE_INFO, MESSAGE_SUCCESS, MESSAGE_WARNING

PLUGIN_DIR = Path(__file__).resolve().parent.parent
SAMPLE_PROJECT = PLUGIN_DIR / "sample_project" / "diphorm_sample.qgz"
USER_GUIDE = PLUGIN_DIR / "docs" / "user_guide.md"
USER_GUIDE_URL = "https://github.com/diphorm/diphorm/blob/main/docs/user_guide.md"
RUN_ALGORITHM = "diphorm:runmonitoring"
#: environment variable naming a folder of wheels to install from instead of PyPI (offline)
WHEELS_ENV = "DIPHORM_WHEELS"
LAST_SITE_KEY = "diphorm/last_site"


class DiphormPlugin:
    """Created by ``classFactory``; QGIS calls ``initGui``/``unload``.

    ``initProcessing`` registers the provider and is also what ``qgis_process`` triggers
    (``hasProcessingProvider=yes`` in metadata.txt). The constructor puts the packages the
    plugin installed into the profile on ``sys.path`` before anything imports them.
    """

    def __init__(self, iface):
        self.iface = iface
        self.provider = None
        self.menu = None
        self.message = None
        self.history_action = None
        self.history_dock = None
        self.history_tool = None
        self.profile_dir = QgsApplication.qgisSettingsDirPath()
        dependencies.activate(self.profile_dir)

    @staticmethod
    def tr(text: str) -> str:
        return QCoreApplication.translate("diphorm", text)

    # -- Processing -------------------------------------------------------------------------

    def initProcessing(self):  # noqa: N802 (QGIS API)
        from ..processing_algs.provider import DiphormProvider

        if self.provider is None:
            self.provider = DiphormProvider()
            QgsApplication.processingRegistry().addProvider(self.provider)

    def initGui(self):  # noqa: N802
        self.initProcessing()
        if self.iface is None:
            return
        self.menu = self._build_menu()
        self.report_missing()

    def unload(self):
        self._unload_history()
        if self.menu is not None and self.iface is not None:
            self.iface.mainWindow().menuBar().removeAction(self.menu.menuAction())
            self.menu.deleteLater()
            self.menu = None
        if self.provider is not None:
            QgsApplication.processingRegistry().removeProvider(self.provider)
            self.provider = None

    # -- the DIPHORM menu -------------------------------------------------------------------

    def _build_menu(self) -> QMenu:
        menu = QMenu(self.tr("&DIPHORM"))
        menu.setObjectName("diphormMenu")
        entries = (
            ("Open the sample project", self.open_sample_project),
            ("Run a site…", self.run_site),
            ("Open the report folder…", self.open_report_folder),
            ("Displacement history: click a node or a ROI", self.show_history_tool),
            (None, None),
            ("Install the missing Python packages…", self.install_missing),
            ("Help: user guide", self.open_help),
        )
        for title, slot in entries:
            if title is None:
                menu.addSeparator()
                continue
            action = menu.addAction(QIcon(str(PLUGIN_DIR / "icon.png")), self.tr(title))
            action.setObjectName("diphorm_" + slot.__name__)
            action.triggered.connect(slot)
            if slot == self.show_history_tool:
                self._history_action(action)
        bar = self.iface.mainWindow().menuBar()
        bar.insertMenu(self.iface.firstRightStandardMenu().menuAction(), menu)
        return menu

    # -- click → history (diphorm_qgis/history.py) -----------------------------------------

    def _history_action(self, action) -> None:
        action.setIcon(QIcon(str(PLUGIN_DIR / "diphorm_qgis" / "icons" / "history.svg")))
        action.setCheckable(True)
        action.setToolTip(self.tr("DIPHORM: click a node (nodes layer selected) or a ROI "
                                  "(polygon layer selected) to plot its displacement history"))
        self.history_action = action
        self.iface.addToolBarIcon(action)

    def show_history_tool(self) -> bool:
        """The history dock and its map tool, made the canvas's current tool."""
        from .history import HistoryDock, HistoryMapTool

        if self.history_dock is None:
            self.history_dock = HistoryDock(self.iface.mainWindow())
            self.iface.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, self.history_dock)
        if self.history_tool is None:
            self.history_tool = HistoryMapTool(self.iface.mapCanvas(), self.history_dock,
                                               self.iface)
            if self.history_action is not None:
                self.history_tool.setAction(self.history_action)
        self.iface.mapCanvas().setMapTool(self.history_tool)
        self.history_dock.show()
        return True

    def _unload_history(self) -> None:
        if self.iface is None:
            return
        if self.history_tool is not None:
            self.iface.mapCanvas().unsetMapTool(self.history_tool)
            self.history_tool = None
        if self.history_dock is not None:
            self.iface.removeDockWidget(self.history_dock)
            self.history_dock.deleteLater()
            self.history_dock = None
        if self.history_action is not None:
            self.iface.removeToolBarIcon(self.history_action)
            self.history_action = None

    def _say(self, text: str, level=MESSAGE_INFO, duration: int = 8) -> None:
        self.iface.messageBar().pushMessage("DIPHORM", text, level=level, duration=duration)

    def open_sample_project(self) -> bool:
        site = SAMPLE_PROJECT.parent / "site"
        if not SAMPLE_PROJECT.is_file() and (site / "diphorm.gpkg").is_file():
            # scripts/demo ran (core environment, no QGIS): build the project of its record now
            from .project import build_site_project

            try:
                build_site_project(site, SAMPLE_PROJECT)
            except (OSError, FileNotFoundError) as exc:
                self._say(str(exc), MESSAGE_WARNING)
                return False
        if not SAMPLE_PROJECT.is_file():
            self._say(self.tr(
                f"The sample project is not in this installation ({SAMPLE_PROJECT}). From a clone "
                "of the repository, scripts/demo generates the sample site and its project."),
                MESSAGE_WARNING)
            return False
        return QgsProject.instance().read(str(SAMPLE_PROJECT))

    def _ask_site(self) -> str:
        settings = QgsSettings()
        start = settings.value(LAST_SITE_KEY, str(Path.home()))
        path, _ = QFileDialog.getOpenFileName(
            self.iface.mainWindow(), self.tr("DIPHORM site file"), str(start),
            self.tr("DIPHORM site (site.toml *.toml)"))
        if path:
            settings.setValue(LAST_SITE_KEY, path)
        return path

    @staticmethod
    def _run_algorithm_available() -> bool:
        return QgsApplication.processingRegistry().algorithmById(RUN_ALGORITHM) is not None

    def run_site(self) -> bool:
        """The daily run of a site in the Processing dialog (progress, cancel, styled layers)."""
        if not self._run_algorithm_available():
            QMessageBox.information(
                self.iface.mainWindow(), self.tr("DIPHORM"), self.tr(
                    f"This version of DIPHORM has no daily-run algorithm ({RUN_ALGORITHM}) yet. "
                    "Run the steps one by one from the Processing toolbox (DIPHORM › Set-up, "
                    "then Daily processing), or with the diphorm command line (README)."))
            return False
        site = self._ask_site()
        if not site:
            return False
        from qgis import processing

        processing.execAlgorithmDialog(RUN_ALGORITHM, {"SITE": site})
        return True

    def open_report_folder(self) -> bool:
        site = self._ask_site()
        if not site:
            return False
        folder = Path(site).parent / "products"
        if not folder.is_dir():
            self._say(self.tr(f"{folder} does not exist yet: run the site first."),
                      MESSAGE_WARNING)
            return False
        return QDesktopServices.openUrl(QUrl.fromLocalFile(str(folder)))

    def open_help(self) -> bool:
        url = QUrl.fromLocalFile(str(USER_GUIDE)) if USER_GUIDE.is_file() else QUrl(USER_GUIDE_URL)
        return QDesktopServices.openUrl(url)

    # -- dependencies -----------------------------------------------------------------------

    def report_missing(self) -> None:
        """One message naming each missing package once, with an Install button if it can."""
        missing = dependencies.missing_dependencies()
        if not missing:
            return
        bar = self.iface.messageBar()
        self.message = bar.createMessage("DIPHORM", dependencies.missing_message(missing))
        installable = [r.pypi for r in missing if r.installable]
        if installable:
            button = QPushButton(self.tr(f"Install {', '.join(installable)}…"))
            button.clicked.connect(self.install_missing)
            self.message.layout().addWidget(button)
        bar.pushWidget(self.message, MESSAGE_WARNING, 0)

    def install_missing(self) -> bool:
        """Ask, then pip-install the pinned packages into the profile (see dependencies)."""
        names = [r.pypi for r in dependencies.missing_dependencies(refresh=True)
                 if r.installable]
        if not names:
            self._say(self.tr("No Python package that DIPHORM can install is missing."))
            return False
        target = dependencies.packages_dir(self.profile_dir)
        wheels = os.environ.get(WHEELS_ENV) or None
        source = f"the wheel folder {wheels}" if wheels else "PyPI"
        answer = QMessageBox.question(
            self.iface.mainWindow(), self.tr("DIPHORM: install Python packages"), self.tr(
                f"Install {', '.join(names)} from {source} into the QGIS profile folder\n"
                f"{target}?\n\nOnly the versions pinned by the plugin, checked by their "
                "sha256, are installed (pip install --target … --require-hashes); nothing "
                "outside this folder changes. To undo, delete the folder."),
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.No)
        if answer != QMessageBox.StandardButton.Yes:
            return False
        QApplication.setOverrideCursor(Qt.CursorShape.WaitCursor)
        try:
            dependencies.install(self.profile_dir, names, find_links=wheels)
        except DependencyError as exc:
            self._say(str(exc), MESSAGE_CRITICAL, 0)
            return False
        finally:
            QApplication.restoreOverrideCursor()
        if self.message is not None:
            self.iface.messageBar().popWidget(self.message)
            self.message = None
        still = dependencies.missing_dependencies(refresh=True)
        text = f"Installed {', '.join(names)} into {target}."
        if still:
            self._say(self.tr(text + " " + dependencies.missing_message(still)),
                      MESSAGE_WARNING, 0)
        else:
            self._say(self.tr(text + " DIPHORM is ready."), MESSAGE_SUCCESS)
        return True
