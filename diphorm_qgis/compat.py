"""The QGIS 3.22 → 4.x (Qt 5 → Qt 6) differences the plugin meets, resolved in one place.

Every enum is written scoped (``Enum.Member``), which PyQt5 and PyQt6 both accept. QGIS moved
many enums from their classes into ``Qgis`` (3.36 and later, e.g.
``Qgis.ProcessingNumberParameterType``); :func:`qgis_enum` takes the new spelling when this QGIS
has it and the 3.22 one otherwise, so the plugin never relies on the deprecated aliases that
QGIS 4 may drop. Field types are ``QMetaType.Type`` from QGIS 3.38 on (Qt 6 has no
``QVariant.Type``); :func:`field_type` is the only place that still names the Qt 5 type for the
older QGIS versions. ``tests/test_qt6_clean.py`` keeps the rest of the plugin free of the Qt 5
spellings.

Algorithm files import the constants below instead of writing ``QgsProcessing.TypeVectorPoint``
or ``QgsProcessingParameterNumber.Integer``.
"""

from __future__ import annotations

import qgis.core as _core
from qgis.core import Qgis, QgsField
from qgis.PyQt.QtCore import QMetaType


def qgis_enum(*paths: str):
    """The first of ``paths`` (dotted names in ``qgis.core``) that this QGIS defines."""
    for path in paths:
        obj = _core
        try:
            for part in path.split("."):
                obj = getattr(obj, part)
        except AttributeError:
            continue
        return obj
    raise AttributeError(f"none of {', '.join(paths)} exists in this QGIS {Qgis.QGIS_VERSION}")


QGIS_VERSION_INT = Qgis.QGIS_VERSION_INT

# Processing parameters
NUMBER_INTEGER = qgis_enum("Qgis.ProcessingNumberParameterType.Integer",
                           "QgsProcessingParameterNumber.Type.Integer")
NUMBER_DOUBLE = qgis_enum("Qgis.ProcessingNumberParameterType.Double",
                          "QgsProcessingParameterNumber.Type.Double")
FILE_FILE = qgis_enum("Qgis.ProcessingFileParameterBehavior.File",
                      "QgsProcessingParameterFile.Behavior.File")
FILE_FOLDER = qgis_enum("Qgis.ProcessingFileParameterBehavior.Folder",
                        "QgsProcessingParameterFile.Behavior.Folder")
SOURCE_VECTOR_POINT = qgis_enum("Qgis.ProcessingSourceType.VectorPoint",
                                "QgsProcessing.SourceType.TypeVectorPoint")
SOURCE_VECTOR_LINE = qgis_enum("Qgis.ProcessingSourceType.VectorLine",
                               "QgsProcessing.SourceType.TypeVectorLine")
SOURCE_VECTOR_POLYGON = qgis_enum("Qgis.ProcessingSourceType.VectorPolygon",
                                  "QgsProcessing.SourceType.TypeVectorPolygon")
SOURCE_VECTOR_ANY = qgis_enum("Qgis.ProcessingSourceType.VectorAnyGeometry",
                              "QgsProcessing.SourceType.TypeVectorAnyGeometry")

# Messages (Qgis.MessageLevel is scoped-accessible from 3.22 on)
MESSAGE_INFO = Qgis.MessageLevel.Info
MESSAGE_WARNING = Qgis.MessageLevel.Warning
MESSAGE_CRITICAL = Qgis.MessageLevel.Critical
MESSAGE_SUCCESS = Qgis.MessageLevel.Success

# Temporal properties
VECTOR_TEMPORAL_INSTANT_FROM_FIELD = qgis_enum(
    "Qgis.VectorTemporalMode.FeatureDateTimeInstantFromField",
    "QgsVectorLayerTemporalProperties.TemporalMode.ModeFeatureDateTimeInstantFromField")
TEMPORAL_DAYS = qgis_enum("Qgis.TemporalUnit.Days", "QgsUnitTypes.TemporalUnit.TemporalDays")

# Data sources (the PostGIS store's layers)
WKB_POINT_Z = qgis_enum("Qgis.WkbType.PointZ", "QgsWkbTypes.Type.PointZ")
SSL_PREFER = qgis_enum("QgsDataSourceUri.SslMode.SslPrefer", "QgsDataSourceUri.SslPrefer")


def field_type(name: str):
    """The field type called ``name`` ("Double", "Int", "LongLong", "QString", "QDateTime"…)
    in the form this QGIS's ``QgsField`` takes: ``QMetaType.Type`` from 3.38, else Qt 5's
    ``QVariant.Type``."""
    if QGIS_VERSION_INT >= 33800:
        return getattr(QMetaType.Type, name)
    from qgis.PyQt.QtCore import QVariant  # Qt 5 only: QGIS < 3.38 never runs on Qt 6

    return getattr(QVariant, {"QString": "String", "QDateTime": "DateTime",
                              "QDate": "Date"}.get(name, name))


def make_field(name: str, type_name: str) -> QgsField:
    """A ``QgsField`` of the given type (see :func:`field_type`)."""
    return QgsField(name, field_type(type_name))
