"""Writing core result rows (dicts) to a Processing table sink (no geometry)."""

from __future__ import annotations

from qgis.core import QgsCoordinateReferenceSystem, QgsFeature, QgsFields

from ..diphorm_qgis.compat import make_field, qgis_enum

#: A table output (features without geometry), in the spelling this QGIS takes.
SOURCE_TABLE = qgis_enum("Qgis.ProcessingSourceType.Vector", "QgsProcessing.SourceType.TypeVector")
NO_GEOMETRY = qgis_enum("Qgis.WkbType.NoGeometry", "QgsWkbTypes.Type.NoGeometry")
_TYPE_NAMES = {str: "QString", int: "Int", float: "Double"}


def write_table(alg, parameters, name, context, columns, rows):
    """Create the sink ``name`` with ``columns`` [(field, type)] and add ``rows`` (dicts).

    Returns the destination id (what the algorithm returns for the output).
    """
    from qgis.core import QgsProcessingException

    fields = QgsFields()
    for col, kind in columns:
        fields.append(make_field(col, _TYPE_NAMES[kind]))
    sink, dest = alg.parameterAsSink(parameters, name, context, fields, NO_GEOMETRY,
                                     QgsCoordinateReferenceSystem())
    if sink is None:
        raise QgsProcessingException(alg.invalidSinkError(parameters, name))
    for row in rows:
        f = QgsFeature(fields)
        f.setAttributes([None if row.get(col) is None else kind(row[col])
                         for col, kind in columns])
        sink.addFeature(f)
    return dest
