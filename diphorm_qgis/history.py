"""Click → history: a map tool and a dock that plot a node's or a ROI's displacement record.

Select in the Layers panel either

* the ``nodes`` layer of a site's store (``SITE/diphorm.gpkg``, a DIPHORM product layer in
  ``SITE/products/``, or the site project's "node grid (store)" / "node series (temporal)"
  layer, which may come from a PostGIS store) and click on the map: the nearest node with a
  usable value (within 3 screen pixels or one node spacing, whichever is larger) — or
* a polygon layer (the site's ``rois.gpkg``…) and click inside a polygon: the mean of the nodes
  inside it (the store is then the one of the DIPHORM nodes layer of the project).

The dock plots dE, dN, dZ and the magnitude (mm) against the date, the 1σ band around the
magnitude, hollow markers on the days filled by interpolation, dotted lines where the record
restarts on a new surface; the series of the nearest RTS target (``[targets]`` of the site, at
most :data:`TARGET_RADIUS_M` away) dashed on the same axes. It exports the plot (PNG) and the
series (CSV). The data come from :mod:`diphorm.core.pipeline._history`, read through the
core's :class:`~diphorm.core.store.Store` of either back end: a PostGIS layer names its site
folder in :data:`~diphorm.diphorm_qgis.store_layers.SITE_PROPERTY` (the site's ``[store]``
gives the database and schema; the core connects with the URL's service file and
``~/.pgpass``, never a password of the project).
"""

from __future__ import annotations

import sqlite3
from dataclasses import dataclass
from pathlib import Path

from qgis.core import (
    QgsCoordinateTransform,
    QgsCsException,
    QgsFeatureRequest,
    QgsGeometry,
    QgsPointXY,
    QgsProject,
    QgsProviderRegistry,
    QgsRectangle,
    QgsVectorLayer,
)
from qgis.gui import QgsDockWidget, QgsMapToolEmitPoint, QgsVertexMarker
from qgis.PyQt.QtCore import QCoreApplication, Qt
from qgis.PyQt.QtGui import QColor
from qgis.PyQt.QtWidgets import (
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from ..core.errors import DiphormError
from ..core.pipeline import _history as hist
from .compat import MESSAGE_INFO, MESSAGE_WARNING, qgis_enum
from .store_layers import SITE_PROPERTY

try:  # matplotlib >= 3.5 picks the Qt binding QGIS runs on (Qt 5 or Qt 6)
    from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg
except ImportError:  # Debian 11's matplotlib 3.3
    from matplotlib.backends.backend_qt5agg import FigureCanvasQTAgg
from matplotlib.figure import Figure

POLYGON = qgis_enum("Qgis.GeometryType.Polygon", "QgsWkbTypes.GeometryType.PolygonGeometry")
#: screen pixels around the click searched for a node (at least one node spacing)
CLICK_TOLERANCE_PX = 3
#: an RTS target farther than this from the node (horizontal, m) is not plotted
TARGET_RADIUS_M = 5.0
#: folders above a product layer searched for the site's store (SITE/products/cam/period/)
PRODUCT_DEPTH = 4
#: fields of a ROI layer that name a polygon, in this order
ROI_NAME_FIELDS = ("roi", "name", "id")
COLOURS = {"de_mm": "#1f77b4", "dn_mm": "#2ca02c", "dz_mm": "#9467bd", "mag_mm": "#d62728"}
LABELS = {"de_mm": "dE", "dn_mm": "dN", "dz_mm": "dZ", "mag_mm": "|d|"}


def tr(text: str) -> str:
    return QCoreApplication.translate("diphorm", text)


# ------------------------------------------------------------------------- finding the store
def _layer_file(layer) -> tuple[Path | None, str]:
    """``(file, layer name)`` of an OGR vector layer's source; (None, "") otherwise."""
    if not isinstance(layer, QgsVectorLayer) or layer.providerType() != "ogr":
        return None, ""
    parts = QgsProviderRegistry.instance().decodeUri("ogr", layer.source())
    path = parts.get("path") or ""
    return (Path(path) if path else None), parts.get("layerName") or ""


def _is_store(path: Path) -> bool:
    if not path.is_file() or path.suffix.lower() != ".gpkg":
        return False
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            names = {r[0] for r in con.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
        finally:
            con.close()
    except sqlite3.Error:
        return False
    return {"nodes", "series", "diphorm_meta"} <= names


@dataclass(frozen=True)
class PostgisSiteStore:
    """The PostGIS store of the site in ``site_root`` (its ``site.toml``'s ``[store]``)."""

    site_root: Path

    @property
    def site_file(self) -> Path:
        return self.site_root / "site.toml"

    def open(self):
        from ..core.site import load_site
        from ..core.store import open_site_store

        return open_site_store(load_site(self.site_file, check_files=False), create=False)

    def __str__(self) -> str:
        return f"the PostGIS store of {self.site_root}"


def _site_root(layer) -> Path | None:
    """The site folder a point layer names (:data:`SITE_PROPERTY`; a relative one is relative
    to the folder of the layer's project); None when it names none."""
    value = layer.customProperty(SITE_PROPERTY) if isinstance(layer, QgsVectorLayer) else None
    if not value or layer.geometryType() == POLYGON:
        return None
    root = Path(str(value))
    if not root.is_absolute():
        project = layer.project() or QgsProject.instance()
        if not project.absolutePath():
            return None
        root = Path(project.absolutePath()) / root
    return root.resolve()


def _postgis_site_store(layer) -> PostgisSiteStore | None:
    """The store of a point layer that names its site (:data:`SITE_PROPERTY`) when that
    site's store is in PostGIS."""
    from ..core.errors import ConfigError
    from ..core.site import load_site

    root = _site_root(layer)
    if root is None:
        return None
    ref = PostgisSiteStore(root)
    try:
        site = load_site(ref.site_file, check_files=False)
    except (ConfigError, OSError):
        return None
    return ref if (site.store or {}).get("url") else None


def store_of_layer(layer):
    """The DIPHORM store behind ``layer``: the ``nodes`` layer of a store, or a point layer of
    a site's ``products/`` folder, at most :data:`PRODUCT_DEPTH` folders down (its
    ``SITE/diphorm.gpkg``, a Path); a layer of the site project that names its site
    (:data:`SITE_PROPERTY`) whose store is in PostGIS (a :class:`PostgisSiteStore`); None for
    any other layer."""
    pg = _postgis_site_store(layer)
    if pg is not None:
        return pg
    path, name = _layer_file(layer)
    if path is None or layer.geometryType() == POLYGON:
        return None
    if _is_store(path) and name in ("", "nodes"):
        return path
    # SITE/products/CAMERA/PERIOD/x.gpkg → SITE/diphorm.gpkg
    for folder in list(path.parents)[:PRODUCT_DEPTH]:
        candidate = folder / "diphorm.gpkg"
        if candidate != path and _is_store(candidate):
            return candidate
    return None


def project_store_layer(project=None):
    """The first layer of the project whose store :func:`store_of_layer` finds (or None)."""
    project = project or QgsProject.instance()
    for layer in project.mapLayers().values():
        if store_of_layer(layer) is not None:
            return layer
    return None


def _stamp(ref, store) -> tuple:
    """What changes when a run rewrites the store: the GeoPackage's modification time and
    size; a PostGIS store's runs (their number, last id and last end)."""
    if isinstance(ref, PostgisSiteStore):
        return tuple(store.query("SELECT count(*), max(id), max(ended_utc) FROM runs")[0])
    stat = ref.stat()
    return stat.st_mtime_ns, stat.st_size


class _StoreData:
    """What the tool keeps of one store between clicks: its node index and RTS targets
    (read again when a run changed the store)."""

    def __init__(self, ref):
        self.ref = ref
        self.stamp = None
        self.index = None
        self.targets = None
        self.target_note = ""

    def refresh(self, store) -> None:
        stamp = _stamp(self.ref, store)
        if stamp == self.stamp:
            return
        self.index = hist.node_index(store)
        site_file = (self.ref.site_file if isinstance(self.ref, PostgisSiteStore)
                     else self.ref.parent / "site.toml")
        self.targets, self.target_note = None, ""
        if site_file.is_file():
            try:
                self.targets = hist.load_targets(site_file)
            except (DiphormError, OSError) as exc:  # the nodes still plot without the RTS
                self.target_note = f"RTS targets not read: {exc}"
        self.stamp = stamp


# ----------------------------------------------------------------------------------- the tool
class HistoryMapTool(QgsMapToolEmitPoint):
    """Click a node (a DIPHORM nodes layer active) or a ROI (a polygon layer active) to show
    its displacement history in :class:`HistoryDock`.

    ``say(text, level)`` reports what happened (the message bar in QGIS); the last message is
    kept in :attr:`last_message`.
    """

    def __init__(self, canvas, dock: HistoryDock, iface=None, project=None):
        super().__init__(canvas)
        self.dock = dock
        self.iface = iface
        self.project = project or QgsProject.instance()
        self.last_message = ("", MESSAGE_INFO)
        self.last_history = None
        self.marker = None
        self._stores: dict = {}
        self.setCursor(Qt.CursorShape.CrossCursor)

    def say(self, text: str, level=MESSAGE_INFO) -> None:
        self.last_message = (text, level)
        if self.iface is not None:
            self.iface.messageBar().pushMessage("DIPHORM", text, level=level, duration=6)

    def canvasReleaseEvent(self, event):  # noqa: N802 (QGIS API)
        if event.button() == Qt.MouseButton.LeftButton:
            self.point_clicked(event.mapPoint())

    # -- a click --------------------------------------------------------------------------
    def _to_layer(self, layer, point: QgsPointXY) -> tuple[QgsPointXY, float]:
        """The canvas point in ``layer``'s CRS and the click tolerance in its units."""
        settings = self.canvas().mapSettings()
        tol = CLICK_TOLERANCE_PX * settings.mapUnitsPerPixel()
        xform = QgsCoordinateTransform(settings.destinationCrs(), layer.crs(), self.project)
        p = xform.transform(point)
        q = xform.transform(QgsPointXY(point.x() + tol, point.y()))
        return p, ((p.x() - q.x()) ** 2 + (p.y() - q.y()) ** 2) ** 0.5

    def _data(self, ref, store) -> _StoreData:
        data = self._stores.setdefault(str(ref), _StoreData(ref))
        data.refresh(store)
        return data

    def point_clicked(self, point: QgsPointXY):
        """Show the history at a canvas point; returns the :class:`History` or None (and says
        why in the message bar). The result is also kept in :attr:`last_history`."""
        self.last_history = self._history_at(point)
        return self.last_history

    def _history_at(self, point: QgsPointXY):
        layer = (self.iface.activeLayer() if self.iface is not None
                 else self.canvas().currentLayer())
        if isinstance(layer, QgsVectorLayer) and layer.geometryType() == POLYGON:
            return self._roi_clicked(layer, point)
        ref = store_of_layer(layer) if layer is not None else None
        if ref is None:
            self.say(tr("Select the 'nodes' layer of a site's diphorm.gpkg (Layer › Add Layer › "
                        "Add Vector Layer…, SITE/diphorm.gpkg, layer 'nodes'), the 'node grid "
                        "(store)' layer of the site project (a GeoPackage or PostGIS store) or "
                        "a ROI polygon layer in the Layers panel, then click on the map."),
                     MESSAGE_WARNING)
            return None
        try:
            p, tol = self._to_layer(layer, point)
            with hist_store(ref) as store:
                data = self._data(ref, store)
                spacing = data.index.spacing_m
                tol_m = max(tol, spacing if spacing == spacing else 0.0)  # NaN: one node
                found = hist.nearest_node(store, data.index, p.x(), p.y(), tol_m)
                if found is None:
                    self.say(tr(f"No node with a displacement series within {tol_m:.2f} m of "
                                f"the click ({p.x():.2f}, {p.y():.2f})."), MESSAGE_WARNING)
                    return None
                camera, node_id, _ = found
                history = hist.node_history(store, camera, node_id)
                store_crs = layer.crs()
        except QgsCsException as exc:
            self.say(tr(f"The click is outside the area of {layer.name()}'s CRS "
                        f"({layer.crs().authid()}): {exc}"), MESSAGE_WARNING)
            return None
        except (DiphormError, ValueError, *_DB_ERRORS) as exc:
            self.say(str(exc), MESSAGE_WARNING)
            return None
        return self._show(history, data, store_crs)

    def _roi_clicked(self, layer, point: QgsPointXY):
        nodes_layer = project_store_layer(self.project)
        if nodes_layer is None:
            self.say(tr("A ROI's history needs the site's store: add the 'nodes' layer of "
                        "SITE/diphorm.gpkg (or the site project's 'node grid (store)') to the "
                        "project, select the ROI layer again, then "
                        "click inside a polygon."), MESSAGE_WARNING)
            return None
        try:
            p, tol = self._to_layer(layer, point)
        except QgsCsException as exc:
            self.say(tr(f"The click is outside the area of {layer.name()}'s CRS "
                        f"({layer.crs().authid()}): {exc}"), MESSAGE_WARNING)
            return None
        here = QgsGeometry.fromPointXY(p)
        request = QgsFeatureRequest().setFilterRect(
            QgsRectangle(p.x() - tol, p.y() - tol, p.x() + tol, p.y() + tol))
        hits = [f for f in layer.getFeatures(request) if f.geometry().contains(here)]
        if not hits:
            self.say(tr(f"No polygon of {layer.name()} under the click."), MESSAGE_WARNING)
            return None
        feature = min(hits, key=lambda f: f.geometry().area())  # the innermost of nested ROIs
        names = [n for n in ROI_NAME_FIELDS if layer.fields().indexOf(n) >= 0]
        name = str(feature[names[0]]) if names else f"{layer.name()} {feature.id()}"
        geom = QgsGeometry(feature.geometry())
        geom.transform(QgsCoordinateTransform(layer.crs(), nodes_layer.crs(), self.project))
        ref = store_of_layer(nodes_layer)
        try:
            with hist_store(ref) as store:
                data = self._data(ref, store)
                history = hist.roi_history(store, geom.asWkt(), name=name)
                store_crs = nodes_layer.crs()
        except (DiphormError, ValueError, *_DB_ERRORS) as exc:
            self.say(str(exc), MESSAGE_WARNING)
            return None
        return self._show(history, data, store_crs)

    def _show(self, history, data: _StoreData, store_crs):
        self._mark(history, store_crs)
        if data.targets is not None:
            history.target = hist.target_history(history, *data.targets, TARGET_RADIUS_M)
        if data.target_note:
            history.notes.append(data.target_note)
        self.dock.show_history(history)
        self.dock.show()
        self.dock.raise_()
        self.say(tr(f"{history.label}: {len(history)} dates") + (
            f"; RTS target {history.target.target_id} at {history.target.distance_m:.1f} m"
            if history.target is not None else ""))
        return history


    def _mark(self, history, store_crs) -> None:
        """A cross on the map at the node (the ROI's mean node position)."""
        if self.marker is None:
            self.marker = QgsVertexMarker(self.canvas())
            self.marker.setIconType(QgsVertexMarker.IconType.ICON_CROSS)
            self.marker.setIconSize(14)
            self.marker.setPenWidth(3)
            self.marker.setColor(QColor("#d62728"))
        xform = QgsCoordinateTransform(store_crs, self.canvas().mapSettings().destinationCrs(),
                                       self.project)
        try:
            self.marker.setCenter(xform.transform(QgsPointXY(history.x, history.y)))
            self.marker.show()
        except QgsCsException:
            self.marker.hide()

    def deactivate(self):  # noqa: D102 (QGIS API): the cross goes with the tool
        self.clear_marker()
        super().deactivate()

    def clear_marker(self) -> None:
        if self.marker is not None:
            self.canvas().scene().removeItem(self.marker)
            self.marker = None


def hist_store(ref):
    """The store (a GeoPackage path or a :class:`PostgisSiteStore`), opened as the core opens
    it (fails on a store of a newer DIPHORM)."""
    if isinstance(ref, PostgisSiteStore):
        return ref.open()
    from ..core.store import Store

    return Store.open(ref, create=False)


def _db_errors() -> tuple:
    """The database errors a click reports in the message bar (psycopg2's when installed)."""
    try:
        import psycopg2
    except ImportError:
        return (sqlite3.Error,)
    return sqlite3.Error, psycopg2.Error


_DB_ERRORS = _db_errors()


# ----------------------------------------------------------------------------------- the dock
class HistoryDock(QgsDockWidget):
    """The plot of a :class:`~diphorm.core.pipeline._history.History`, with its exports."""

    def __init__(self, parent=None):
        super().__init__(tr("DIPHORM displacement history"), parent)
        self.setObjectName("diphormHistoryDock")
        self.history = None
        self.lines: dict = {}
        self.band = None
        body = QWidget(self)
        layout = QVBoxLayout(body)
        try:
            self.figure = Figure(figsize=(6.4, 4.0), dpi=100, layout="constrained")
        except TypeError:  # matplotlib < 3.5
            self.figure = Figure(figsize=(6.4, 4.0), dpi=100, constrained_layout=True)
        self.canvas = FigureCanvasQTAgg(self.figure)
        self.canvas.setParent(body)
        layout.addWidget(self.canvas, 1)
        self.info = QLabel(tr("Choose the history tool (DIPHORM menu) and click a node or a "
                              "ROI."), body)
        self.info.setWordWrap(True)
        layout.addWidget(self.info)
        row = QHBoxLayout()
        self.png_button = QPushButton(tr("Export plot (PNG)…"), body)
        self.csv_button = QPushButton(tr("Export series (CSV)…"), body)
        for b, slot in ((self.png_button, self._ask_png), (self.csv_button, self._ask_csv)):
            b.setEnabled(False)
            b.clicked.connect(slot)
            row.addWidget(b)
        row.addStretch(1)
        layout.addLayout(row)
        self.setWidget(body)
        self._empty()

    def _empty(self) -> None:
        self.figure.clear()
        ax = self.figure.add_subplot(111)
        ax.set_axis_off()
        ax.text(0.5, 0.5, tr("no history yet"), ha="center", va="center", color="0.5")
        self.canvas.draw_idle()

    def show_history(self, history) -> None:
        """Plot ``history`` (replacing the previous plot) and enable the exports."""
        import matplotlib.dates as mdates
        import numpy as np

        self.history = history
        self.figure.clear()
        ax = self.figure.add_subplot(111)
        self.axes = ax
        t = np.array(history.dates, dtype=object)
        mag, sig = history.mag_mm, history.sigma_mm
        ok = np.isfinite(mag) & np.isfinite(sig)
        self.band = ax.fill_between(t, np.where(ok, mag - sig, np.nan),
                                    np.where(ok, mag + sig, np.nan), color=COLOURS["mag_mm"],
                                    alpha=0.18, linewidth=0, label="|d| ± 1σ")
        self.lines = {}
        interp = np.asarray(history.interpolated, bool)
        for key in ("de_mm", "dn_mm", "dz_mm", "mag_mm"):
            y = getattr(history, key)
            (line,) = ax.plot(t, y, color=COLOURS[key], marker="o", markersize=3,
                              linewidth=1.6 if key == "mag_mm" else 1.1, label=LABELS[key])
            self.lines[key] = line
            if interp.any():
                ax.plot(t[interp], y[interp], linestyle="none", marker="o", markersize=6,
                        markerfacecolor="white", markeredgecolor=COLOURS[key],
                        label="interpolated day" if key == "mag_mm" else "_nolegend_")
        self.rts_lines = {}
        tg = history.target
        if tg is not None:
            tt = np.array(tg.dates, dtype=object)
            # a break (NaN) where the series restarts: each piece has its own reference
            cut = np.flatnonzero(np.diff(tg.segment) != 0) + 1
            tt = np.insert(tt, cut, tt[cut])
            for key in ("de_mm", "dn_mm", "dz_mm", "mag_mm"):
                y = np.insert(np.asarray(getattr(tg, key), float), cut, np.nan)
                (line,) = ax.plot(tt, y, color=COLOURS[key], linestyle="--",
                                  linewidth=1.0, label=f"RTS {tg.target_id} {LABELS[key]}")
                self.rts_lines[key] = line
        for k in np.flatnonzero(np.asarray(history.restart, bool)):
            ax.axvline(t[k], color="0.4", linestyle=":", linewidth=1.0,
                       label="new surface" if k == np.flatnonzero(history.restart)[0]
                       else "_nolegend_")
        ax.axhline(0.0, color="0.6", linewidth=0.6)
        ax.set_ylabel("displacement (mm)")
        ax.set_xlabel("date (UTC)")
        title = history.label
        if tg is not None:
            title += f"\nRTS {tg.target_id} dashed, {tg.distance_m:.1f} m away"
        ax.set_title(title, fontsize=10)
        loc = mdates.AutoDateLocator()
        ax.xaxis.set_major_locator(loc)
        ax.xaxis.set_major_formatter(mdates.ConciseDateFormatter(loc))
        ax.grid(True, color="0.9")
        ax.legend(fontsize=7, ncol=2, loc="best")
        self.canvas.draw_idle()
        n_int = int(interp.sum())
        text = (f"{history.label}: {len(history)} dates, {n_int} interpolated; "
                f"x {history.x:.2f}, y {history.y:.2f} (site CRS)")
        if history.notes:
            text += " — " + "; ".join(history.notes)
        self.info.setText(text)
        self.png_button.setEnabled(True)
        self.csv_button.setEnabled(True)

    # -- exports --------------------------------------------------------------------------
    def export_png(self, path, dpi: int = 150) -> Path:
        path = Path(path)
        self.figure.savefig(path, dpi=dpi)
        return path

    def export_csv(self, path) -> Path:
        if self.history is None:
            raise ValueError("no history to export: click a node or a ROI first")
        return hist.write_history_csv(self.history, path)

    def _default_name(self, suffix: str) -> str:
        stem = "".join(c if c.isalnum() else "_" for c in self.history.label)[:60]
        return f"diphorm_history_{stem}{suffix}"

    def _ask_png(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, tr("Export the plot"),
                                              self._default_name(".png"), "PNG (*.png)")
        if path:
            self.export_png(path)

    def _ask_csv(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, tr("Export the series"),
                                              self._default_name(".csv"), "CSV (*.csv)")
        if path:
            self.export_csv(path)
