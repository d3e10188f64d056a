"""Base class of every DIPHORM Processing algorithm.

A subclass sets the class attributes

- ``NAME``: the id without the ``diphorm:`` prefix, lowercase (``diphorm:runmonitoring``);
- ``DISPLAY_NAME``: what the toolbox shows;
- ``GROUP_ID``: one of the keys of :data:`GROUPS`, the toolbox group it sits in — the group's
  name and icon follow from it (do not set ``group``/``GROUP`` yourself):

  ==============  ==================  ==================================================
  ``GROUP_ID``    toolbox group       for
  ==============  ==================  ==================================================
  ``"setup"``     Set-up              once per camera or surface epoch: import or calibrate
                                      a camera, reference scans, depth maps
  ``"daily"``     Daily processing    every new photo: ingest, rate, select, undistort,
                                      stabilise, correlate, project, the daily run
  ``"analysis"``  Analysis            reading the record: time series, velocities, ROI
                                      statistics, comparison with the RTS targets
  ``"export"``    Export              handing results on: rasters, arrows, reports
  ==============  ==================  ==================================================

- ``HELP``: the help panel, in a geologist's terms: what it does, the paper section, the units
  of every output, and the matching ``diphorm`` command at its end;

and implements ``initAlgorithm`` and ``process(parameters, context, feedback) -> dict`` (not
``run``: that name belongs to ``QgsProcessingAlgorithm``). The base class supplies ``tr``,
``createInstance``, the group and its icon, the help text, a dependency check and the
translation of core errors into ``QgsProcessingException`` so that batch runs and
``qgis_process`` fail loudly. To load an output styled, call
``diphorm_qgis.styles.style_output(context, path, "nodes3d")`` in ``process``.

Enums are written through ``diphorm_qgis.compat`` (``NUMBER_INTEGER``, ``SOURCE_VECTOR_POINT``,
``FILE_FOLDER``…) so that the same file runs on QGIS 3.22 and on QGIS 4 (Qt 6); the test
``tests/test_qt6_clean.py`` checks every file of the plugin.
"""

from __future__ import annotations

from pathlib import Path

from qgis.core import QgsProcessingAlgorithm, QgsProcessingException
from qgis.PyQt.QtCore import QCoreApplication
from qgis.PyQt.QtGui import QIcon

from ..diphorm_qgis.dependencies import missing_dependencies, missing_message

#: toolbox group id → name, in the order of a site's life
GROUPS = {
    "setup": "Set-up",
    "daily": "Daily processing",
    "analysis": "Analysis",
    "export": "Export",
}
ICONS = Path(__file__).resolve().parent.parent / "diphorm_qgis" / "icons"


class DiphormAlgorithm(QgsProcessingAlgorithm):
    NAME = ""
    DISPLAY_NAME = ""
    GROUP_ID = ""
    HELP = ""

    def tr(self, text: str) -> str:
        return QCoreApplication.translate("diphorm", text)

    def createInstance(self):  # noqa: N802 (QGIS API)
        return type(self)()

    def name(self) -> str:
        return self.NAME

    def displayName(self) -> str:  # noqa: N802
        return self.tr(self.DISPLAY_NAME)

    def group(self) -> str:
        # an id outside GROUPS still loads (named after itself); tests/qgis/test_plugin.py
        # fails on it, so that the toolbox keeps its four groups
        return self.tr(GROUPS.get(self.GROUP_ID, self.GROUP_ID))

    def groupId(self) -> str:  # noqa: N802
        return self.GROUP_ID

    def icon(self):
        return QIcon(str(ICONS / f"{self.GROUP_ID}.svg"))

    def shortHelpString(self) -> str:  # noqa: N802
        return self.tr(self.HELP)

    def canExecute(self):  # noqa: N802
        missing = missing_dependencies()
        if missing:
            return False, self.tr("DIPHORM cannot run: " + missing_message(missing))
        return True, ""

    @staticmethod
    def core_callbacks(feedback) -> dict:
        """``progress``/``is_cancelled`` keyword arguments for a core call."""
        return {"progress": feedback.setProgress, "is_cancelled": feedback.isCanceled}

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        ok, why = self.canExecute()
        if not ok:
            raise QgsProcessingException(why)
        from ..core.errors import CancelledError, DiphormError

        try:
            return self.process(parameters, context, feedback)
        except CancelledError as exc:
            raise QgsProcessingException(self.tr("Cancelled: ") + str(exc)) from exc
        except DiphormError as exc:
            raise QgsProcessingException(str(exc)) from exc

    def process(self, parameters, context, feedback) -> dict:  # pragma: no cover - abstract
        raise NotImplementedError
