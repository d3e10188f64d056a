"""A QGIS project of a site's record: the sample project the DIPHORM menu opens.

:func:`build_site_project` puts into one ``.qgz`` (relative paths, site CRS): the reference DEM
as a hillshade, the map-view raster of the latest period (magnitude ramp), its arrows, the node
time series (temporal: the temporal controller plays the record), the node grid of the store,
the ROIs and the RTS targets — each with its DIPHORM style. It needs only a site on which
``diphorm run`` has written its store and products. The node grid and the series are the
store's live layers (:mod:`.store_layers`: the GeoPackage's view ``node_series``, or PostGIS);
a GeoPackage store older than the view has the product file ``node_series_*.gpkg`` instead.
"""

from __future__ import annotations

import os
from pathlib import Path

from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFillSymbol,
    QgsHillshadeRenderer,
    QgsMarkerSymbol,
    QgsProject,
    QgsRasterLayer,
    QgsSingleSymbolRenderer,
    QgsVectorLayer,
)

from .store_layers import SITE_PROPERTY, store_nodes_layer, store_series_layer
from .styles import apply_style, set_temporal_instant

__all__ = ["build_site_project", "latest_products"]


def latest_products(site_dir: Path, camera: str | None = None) -> Path | None:
    """The newest period folder ``products/<camera>/<from>_<to>/`` (the longest record)."""
    root = Path(site_dir) / "products"
    cams = [root / camera] if camera else sorted(p for p in root.glob("*") if p.is_dir())
    periods = [p for c in cams for p in c.glob("*_*") if p.is_dir()]
    if not periods:
        return None
    # the latest end date, then the earliest start: the whole record
    return sorted(periods, key=lambda p: (p.name.split("_")[1], [-ord(c) for c in p.name]))[-1]


def _first(folder: Path, pattern: str) -> Path | None:
    found = sorted(folder.glob(pattern))
    return found[0] if found else None


def build_site_project(site_dir, out_path, camera: str | None = None) -> Path:
    """Write the project of a site's record to ``out_path`` (``.qgz``); returns the path.

    Raises
    ------
    FileNotFoundError
        The site has no store or no products yet (run ``diphorm run`` on it first).
    """
    from ..core.site import load_site

    site_dir = Path(site_dir)
    site = load_site(site_dir, check_files=False)
    has_store = bool(site.store.get("url")) or (site_dir / "diphorm.gpkg").is_file()
    period = latest_products(site_dir, camera)
    if not has_store or period is None:
        raise FileNotFoundError(f"{site_dir} has no store or no products yet: run "
                                f"`diphorm run {site_dir}` first")
    project = QgsProject()
    project.setCrs(QgsCoordinateReferenceSystem(site.crs))
    project.setTitle(f"DIPHORM — {site.name}")
    layers = []
    if site.surfaces and site.surfaces[0].dem is not None:
        dem = QgsRasterLayer(str(site.surfaces[0].dem), f"DEM {site.surfaces[0].id} (hillshade)")
        if dem.isValid():
            dem.setRenderer(QgsHillshadeRenderer(dem.dataProvider(), 1, 315.0, 45.0))
            layers.append(dem)
    raster = _first(period, "map_*.tif")
    if raster is not None:
        lyr = QgsRasterLayer(str(raster), f"displacement {period.name} (mm)")
        lyr.loadDefaultStyle()
        layers.append(lyr)
    arrows = _first(period, "arrows_*.gpkg")
    if arrows is not None:
        lyr = QgsVectorLayer(str(arrows), f"arrows {period.name}", "ogr")
        apply_style(lyr, "arrows")
        layers.append(lyr)
    live = store_series_layer(site, camera)
    series = _first(period, "node_series_*.gpkg")
    if live is not None and live.isValid():
        layers.append(live)
    elif series is not None:
        lyr = QgsVectorLayer(str(series), "node series (temporal)", "ogr")
        apply_style(lyr, "nodes3d")
        set_temporal_instant(lyr, "time_utc")
        layers.append(lyr)
    nodes = store_nodes_layer(site)
    if nodes.isValid():
        layers.append(nodes)
    if site.rois:
        layer = site.rois.get("layer") or "rois"
        rois = QgsVectorLayer(f"{site.rois['file']}|layername={layer}", "ROIs", "ogr")
        if rois.isValid():
            rois.setRenderer(QgsSingleSymbolRenderer(QgsFillSymbol.createSimple(
                {"color": "0,0,0,0", "outline_color": "20,20,20,255", "outline_width": "0.5"})))
            layers.append(rois)
    if site.targets:
        targets = QgsVectorLayer(str(site.targets["points"]), "RTS targets", "ogr")
        if targets.isValid():
            targets.setRenderer(QgsSingleSymbolRenderer(QgsMarkerSymbol.createSimple(
                {"name": "triangle", "color": "255,230,0,255", "outline_color": "0,0,0,255",
                 "size": "3.2"})))
            layers.append(targets)
    # each layer added goes on top of the tree: the hillshade first, at the bottom
    for lyr in layers:
        project.addMapLayer(lyr)
    # the node grid and the series (every date at once until the temporal controller plays
    # them) are there to click and to animate, not drawn at first
    for lyr in layers:
        if lyr.name() in ("node grid (store)", "node series (temporal)"):
            project.layerTreeRoot().findLayer(lyr.id()).setItemVisibilityChecked(False)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    project.writeEntryBool("Paths", "/Absolute", False)     # relative paths
    rel = os.path.relpath(Path(site.root).resolve(), out.resolve().parent)
    for lyr in layers:  # the site folder of the store's layers, relative too (history tool)
        if lyr.customProperty(SITE_PROPERTY) is not None:
            lyr.setCustomProperty(SITE_PROPERTY, rel)
    if not project.write(str(out)):
        raise OSError(f"cannot write the project {out}: {project.error()}")
    project.clear()
    return out
