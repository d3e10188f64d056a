"""Writing core result rows (dicts) to a Processing table sink (no geometry)."""

from __future__ import annotations

from qgis.core import QgsCoordinateReferenceSystem, QgsFeature, QgsField, QgsFields, QgsWkbTypes


def _field(name: str, kind: type) -> QgsField:
    """A QgsField of a Python type, with QMetaType where QGIS takes it (3.38+, Qt 6)."""
    try:
        from qgis.PyQt.QtCore import QMetaType

        t = {str: QMetaType.Type.QString, int: QMetaType.Type.Int,
             float: QMetaType.Type.Double}[kind]
        return QgsField(name, t)
    except TypeError:       # QGIS < 3.38 takes a QVariant type
        from qgis.PyQt.QtCore import QVariant

        return QgsField(name, {str: QVariant.String, int: QVariant.Int,
                               float: QVariant.Double}[kind])


def write_table(alg, parameters, name, context, columns, rows):
    """Create the sink ``name`` with ``columns`` [(field, type)] and add ``rows`` (dicts).

    Returns the destination id (what the algorithm returns for the output).
    """
    from qgis.core import QgsProcessingException

    fields = QgsFields()
    for col, kind in columns:
        fields.append(_field(col, kind))
    sink, dest = alg.parameterAsSink(parameters, name, context, fields,
                                     QgsWkbTypes.NoGeometry, QgsCoordinateReferenceSystem())
    if sink is None:
        raise QgsProcessingException(alg.invalidSinkError(parameters, name))
    for row in rows:
        f = QgsFeature(fields)
        f.setAttributes([None if row.get(col) is None else kind(row[col])
                         for col, kind in columns])
        sink.addFeature(f)
    return dest
