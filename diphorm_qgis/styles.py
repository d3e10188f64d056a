"""The styles DIPHORM's layers come with, and how an algorithm attaches one to its output.

The QML files in ``styles/`` are written by ``scripts/make-styles`` (QGIS 3.22, readable by every
newer QGIS); see that script for what each draws:

==============  =====================================================================
``nodes3d``     projected nodes (``diphorm project``): graduated by ``mag_mm``; nodes
                whose status is not ``ok`` are in switched-off legend rules (hidden)
``nodes_px``    pixel-space nodes (``diphorm dic``): graduated by √(u² + v²) in px, same
                status rules
``arrows``      displacement vectors as lines (``mag_mm``), ``QgsArrowSymbolLayer``
==============  =====================================================================

In an algorithm (``process``), for every output layer it writes::

    from ..diphorm_qgis.styles import style_output
    style_output(context, out_path, "nodes3d")            # when the user asked to load it
    style_output(context, arrows_path, "arrows")          # core.products.write_arrows
    style_output(context, series_path, "nodes3d", temporal_field="time_utc")
                                                          # write_node_series: animated by day

``style_output`` does nothing when the output will not be loaded (``qgis_process``, a batch
without "open output"), so it is safe to call always. A layer already in a project is styled
with :func:`apply_style`; a node time series gets its temporal properties with
:func:`set_temporal_instant`.
"""

from __future__ import annotations

from pathlib import Path

from qgis.core import QgsProcessingLayerPostProcessorInterface, QgsVectorLayer

from .compat import TEMPORAL_DAYS, VECTOR_TEMPORAL_INSTANT_FROM_FIELD

STYLES_DIR = Path(__file__).resolve().parent / "styles"

#: post-processors must outlive the algorithm run: QGIS keeps only a C++ pointer to them
_LIVE_POST_PROCESSORS: list = []


def style_path(style: str) -> Path:
    """The QML file of ``style`` (a name from the table above, or a path to a .qml file)."""
    path = Path(style) if str(style).endswith(".qml") else STYLES_DIR / f"{style}.qml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in STYLES_DIR.glob("*.qml")))
        raise ValueError(f"no DIPHORM style '{style}' ({path}); styles: {known}")
    return path


def apply_style(layer, style: str) -> None:
    """Load the QML ``style`` into ``layer`` and repaint it; raises ValueError if QGIS fails."""
    message, ok = layer.loadNamedStyle(str(style_path(style)))
    if not ok:
        raise ValueError(f"style {style} did not load on {layer.name()}: {message}")
    layer.triggerRepaint()


def set_temporal_instant(layer: QgsVectorLayer, field: str, duration_days: float = 0.0) -> None:
    """Make the temporal controller play ``layer`` by the date/time ``field``.

    By default each feature is an instant: it shows in the one controller frame that holds its
    time, so with the controller's step at 1 day the animation shows each day's record in turn
    (a longer ``duration_days`` keeps a feature visible after its time, and would show two
    consecutive daily records at once). ``field`` must be a DateTime or Date field.
    """
    index = layer.fields().indexOf(field)
    if index < 0:
        names = ", ".join(f.name() for f in layer.fields())
        raise ValueError(f"{layer.name()} has no field '{field}' for its time; fields: {names}")
    props = layer.temporalProperties()
    props.setMode(VECTOR_TEMPORAL_INSTANT_FROM_FIELD)
    props.setStartField(field)
    props.setFixedDuration(float(duration_days))
    props.setDurationUnits(TEMPORAL_DAYS)
    props.setAccumulateFeatures(False)
    props.setIsActive(True)


class StylePostProcessor(QgsProcessingLayerPostProcessorInterface):
    """Styles an output layer when Processing loads it into the project."""

    def __init__(self, style: str, temporal_field: str | None = None):
        super().__init__()
        self.style = style
        self.temporal_field = temporal_field

    def postProcessLayer(self, layer, context, feedback):  # noqa: N802 (QGIS API)
        try:
            apply_style(layer, self.style)
            if self.temporal_field:
                set_temporal_instant(layer, self.temporal_field)
        except ValueError as exc:  # a style problem must not fail a finished run
            feedback.reportError(str(exc))


def style_output(context, output: str, style: str, temporal_field: str | None = None) -> bool:
    """Style ``output`` (the layer id or path the algorithm returns) when it is loaded.

    Returns True if the output is to be loaded and now carries the style, False if it is not
    loaded (nothing to do). Raises ValueError for an unknown style, at once rather than after
    the run.
    """
    style_path(style)
    if not context.willLoadLayerOnCompletion(output):
        return False
    post = StylePostProcessor(style, temporal_field)
    _LIVE_POST_PROCESSORS.append(post)
    context.layerToLoadOnCompletionDetails(output).setPostProcessor(post)
    return True
