"""diphorm:exportproducts — the products of a site's record for a period (paper §4, §5)."""

from __future__ import annotations

import json
from pathlib import Path

from qgis.core import (
    QgsProcessingContext,
    QgsProcessingOutputFile,
    QgsProcessingOutputRasterLayer,
    QgsProcessingOutputString,
    QgsProcessingOutputVectorLayer,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFile,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterString,
)

from ..diphorm_qgis.styles import style_output
from .algorithm import DiphormAlgorithm

#: the products, in the order of diphorm.core.pipeline.EXPORTS (checked by the tests)
WHAT = ("raster", "arrows", "series", "rois", "compare", "report")
WHAT_LABELS = (
    "raster: map-view GeoTIFF (dE, dN, dZ, horizontal, magnitude mm; velocity mm/day) "
    "and image-view raster and contours",
    "arrows: displacement arrows of the period (GeoPackage)",
    "series: node time series for the temporal controller (GeoPackage)",
    "rois: ROI statistics, cumulative curves with phase velocities, monthly violins",
    "compare: comparison with the RTS targets (RMSE, bias, r)",
    "report: report for the authorities (HTML + PDF)",
)


def site_and_store(site_file: str):
    """The site of ``site_file`` and its store (open it with ``with``); errors name the fix."""
    from ..core.site import load_site
    from ..core.store import open_site_store

    site = load_site(site_file, check_files=False)
    return site, open_site_store(site, create=False)


def day_parameter(text: str):
    """``YYYY-MM-DD`` → date, empty → None (a ConfigError names a bad date)."""
    from ..core.cli.run import _day

    text = (text or "").strip()
    return _day(text) if text else None


class ExportProductsAlgorithm(DiphormAlgorithm):
    NAME = "exportproducts"
    DISPLAY_NAME = "Export the products (maps, arrows, series, ROIs, report)"
    GROUP_ID = "export"
    HELP = (
        "Writes what a geologist hands on from the monitoring record of a site (its store, "
        "diphorm.gpkg, filled by 'Run the monitoring'), for a period — the whole record by "
        "default — and for each camera:\n\n"
        "• raster: the map-view GeoTIFF of the period's displacement (paper §4, Fig. 9): bands "
        "dE, dN, dZ (east, north, up), horizontal and magnitude in mm and the mean velocity in "
        "mm/day, in the site CRS on the grid of the reference DEM (so it stacks with it), with "
        "values only near measured nodes (never extrapolated); and the displacement over the "
        "last photo of the period as an image-view raster and contours (Fig. 12);\n"
        "• arrows: one line per node from its position along its displacement (exaggerated "
        "to be visible, the factor in the log), attributes in mm, mm/day, degrees;\n"
        "• series: the cumulative displacement of every node at every date (field time_utc), "
        "for QGIS's temporal controller;\n"
        "• rois: per region of interest the mean vector and direction, median, 1st/99th "
        "percentiles, standard deviation and velocity, the cumulative curve with its "
        "piecewise-linear phases and their velocities (mm/day, Fig. 17) and monthly violin "
        "plots (Fig. 18);\n"
        "• compare: DIPHORM against the robotic total-station targets of the site (§4.2, "
        "Fig. 14; see 'Compare with the RTS targets' for the IDW map);\n"
        "• report: one HTML + PDF report for the authorities (§5) with the maps, tables, "
        "curves, data gaps and their reasons, method and uncertainties.\n\n"
        "Files go to OUTPUT_FOLDER/<camera>/<first day>_<last day>/ (default: the site's "
        "products folder). Run from the QGIS window, the map raster, the arrows (graduated by "
        "magnitude) and the node series (animated by day in the temporal controller) are "
        "added to the project.\n\n"
        "Command line: diphorm export SITE [--from DATE] [--to DATE] "
        "[--what raster,arrows,series,rois,compare,report] [--camera ID] [--out DIR]"
    )

    SITE = "SITE"
    DATE_FROM = "DATE_FROM"
    DATE_TO = "DATE_TO"
    WHAT = "WHAT"
    CAMERA = "CAMERA"
    OUTPUT_FOLDER = "OUTPUT_FOLDER"
    OUTPUT_MAP = "OUTPUT_MAP"
    OUTPUT_ARROWS = "OUTPUT_ARROWS"
    OUTPUT_SERIES = "OUTPUT_SERIES"
    OUTPUT_REPORT = "OUTPUT_REPORT"
    OUTPUT_PRODUCTS = "OUTPUT_PRODUCTS"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.SITE, self.tr("Site file (site.toml)"), extension="toml"))
        self.addParameter(QgsProcessingParameterString(
            self.DATE_FROM, self.tr("First day (YYYY-MM-DD; empty = the start of the record)"),
            optional=True))
        self.addParameter(QgsProcessingParameterString(
            self.DATE_TO, self.tr("Last day (YYYY-MM-DD; empty = the end of the record)"),
            optional=True))
        self.addParameter(QgsProcessingParameterEnum(
            self.WHAT, self.tr("Products"), options=[self.tr(t) for t in WHAT_LABELS],
            allowMultiple=True, defaultValue=list(range(len(WHAT)))))
        self.addParameter(QgsProcessingParameterString(
            self.CAMERA, self.tr("Camera id (empty = every camera with a series)"),
            optional=True))
        self.addParameter(QgsProcessingParameterFolderDestination(
            self.OUTPUT_FOLDER, self.tr("Products folder (empty = the site's products/)"),
            optional=True, createByDefault=False))
        self.addOutput(QgsProcessingOutputRasterLayer(
            self.OUTPUT_MAP, self.tr("Map-view displacement raster (mm, mm/day)")))
        self.addOutput(QgsProcessingOutputVectorLayer(
            self.OUTPUT_ARROWS, self.tr("Displacement arrows")))
        self.addOutput(QgsProcessingOutputVectorLayer(
            self.OUTPUT_SERIES, self.tr("Node time series")))
        self.addOutput(QgsProcessingOutputFile(self.OUTPUT_REPORT, self.tr("Report (PDF)")))
        self.addOutput(QgsProcessingOutputString(
            self.OUTPUT_PRODUCTS, self.tr("Every product written (JSON: camera → product → "
                                          "path)")))

    def process(self, parameters, context, feedback) -> dict:
        from ..core.pipeline import export_site

        site_file = self.parameterAsFile(parameters, self.SITE, context)
        date_from = day_parameter(self.parameterAsString(parameters, self.DATE_FROM, context))
        date_to = day_parameter(self.parameterAsString(parameters, self.DATE_TO, context))
        what = [WHAT[i] for i in self.parameterAsEnums(parameters, self.WHAT, context)] \
            or list(WHAT)
        camera = self.parameterAsString(parameters, self.CAMERA, context).strip() or None
        out = self.parameterAsString(parameters, self.OUTPUT_FOLDER, context).strip() or None
        site, store = site_and_store(site_file)
        with store:
            if camera is not None:
                site.camera(camera)         # a ConfigError naming the site's cameras
            products = export_site(site, store, out_dir=out, what=what, date_from=date_from,
                                   date_to=date_to, camera=camera,
                                   progress=feedback.setProgress)
        folder = str(Path(out) if out else Path(site.root) / "products")
        for cam, files in products.items():
            for key, value in files.items():
                feedback.pushInfo(f"{cam} {key}: {value}")
        if not products:
            feedback.reportError("no camera had a series in the period: nothing written",
                                 fatalError=False)
        first = next(iter(products.values()), {})
        result = {self.OUTPUT_FOLDER: folder,
                  self.OUTPUT_MAP: first.get("map_raster"),
                  self.OUTPUT_ARROWS: first.get("arrows"),
                  self.OUTPUT_SERIES: first.get("series"),
                  self.OUTPUT_REPORT: first.get("report_pdf"),
                  self.OUTPUT_PRODUCTS: json.dumps(products, default=str)}
        self._load(context, products)
        return result

    def _load(self, context, products: dict) -> None:
        """Add the map raster, arrows and node series of every camera to the project when the
        algorithm runs with one (the QGIS window), styled."""
        project = context.project()
        if project is None:         # qgis_process, processing.run without a project
            return
        several = len(products) > 1
        for cam, files in products.items():
            tag = f"{cam} " if several else ""
            for key, name, style, temporal in (
                    ("map_raster", "displacement map", None, None),
                    ("arrows", "arrows", "arrows", None),
                    ("series", "node series", "node_series", "time_utc")):
                path = files.get(key)
                if not path:
                    continue
                period = Path(path).parent.name
                context.addLayerToLoadOnCompletion(path, QgsProcessingContext.LayerDetails(
                    f"{tag}{name} {period}", project, key))
                if style:
                    style_output(context, path, style, temporal_field=temporal)
