"""diphorm:comparetargets — DIPHORM against the robotic total-station targets, and the IDW of
the targets' displacements through QGIS's own interpolation (paper §3.2, §4.2, Fig. 9, 14)."""

from __future__ import annotations

import json
import uuid
from pathlib import Path

from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsFeature,
    QgsFields,
    QgsGeometry,
    QgsPointXY,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingOutputRasterLayer,
    QgsProcessingOutputString,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFile,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterDestination,
    QgsProcessingParameterString,
    QgsProcessingUtils,
    QgsVectorLayer,
)

from ..diphorm_qgis.compat import NUMBER_DOUBLE, make_field, qgis_enum
from .algorithm import DiphormAlgorithm

SOURCE_TABLE = qgis_enum("Qgis.ProcessingSourceType.Vector", "QgsProcessing.SourceType.TypeVector")
NO_GEOMETRY = qgis_enum("Qgis.WkbType.NoGeometry", "QgsWkbTypes.Type.NoGeometry")
FAST_INSERT = qgis_enum("QgsFeatureSink.Flag.FastInsert")


class CompareTargetsAlgorithm(DiphormAlgorithm):
    NAME = "comparetargets"
    DISPLAY_NAME = "Compare with the RTS targets (RMSE, bias, r; IDW map)"
    GROUP_ID = "analysis"
    HELP = (
        "Checks DIPHORM against the robotic total station (RTS) of the site (paper §4.2, "
        "Fig. 14): for each target of the site's [targets] (a point layer and its series of "
        "E, N, H positions), its displacement since its first observation, and DIPHORM's mean "
        "displacement of the usable nodes within RADIUS metres of it at every DIPHORM date "
        "(the RTS interpolated in time to those dates); both from their first common date. "
        "They are compared as 3D magnitudes or, with an azimuth and an inclination, along "
        "that direction (azimuth clockwise from north, inclination from the downward "
        "vertical: 90° is horizontal; the paper compares along 43° from the vertical).\n\n"
        "The table gives per target and overall the RMSE and the bias (DIPHORM − RTS) in mm, "
        "the correlation r and the number n of compared dates.\n\n"
        "Maps (Fig. 9): the targets' displacement over the whole record interpolated by "
        "inverse distance weighting (QGIS's own IDW interpolation, distance coefficient "
        "POWER) on the grid of DIPHORM's map raster (the reference DEM's lines, site CRS), "
        "in mm; and DIPHORM's magnitude (or component) minus that IDW, in mm, where DIPHORM "
        "has a value. The statistics of the difference are in the log and the summary. "
        "The IDW spreads a few targets over the whole grid: read the difference near the "
        "targets, not between them.\n\n"
        "The site's store must hold a run ('Run the monitoring').\n\n"
        "The IDW maps have no command of their own; the table's command:\n\n"
        "Command line: diphorm compare SITE --nodes node_series.csv [--radius 5] "
        "[--direction AZ,INC]"
    )

    SITE = "SITE"
    CAMERA = "CAMERA"
    RADIUS = "RADIUS"
    DIRECTION_AZ = "DIRECTION_AZ"
    DIRECTION_INC = "DIRECTION_INC"
    POWER = "POWER"
    OUTPUT_TABLE = "OUTPUT_TABLE"
    OUTPUT_IDW = "OUTPUT_IDW"
    OUTPUT_DIFFERENCE = "OUTPUT_DIFFERENCE"
    OUTPUT_MAP = "OUTPUT_MAP"
    OUTPUT_RMSE = "OUTPUT_RMSE"
    OUTPUT_N = "OUTPUT_N"
    OUTPUT_SUMMARY = "OUTPUT_SUMMARY"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.SITE, self.tr("Site file (site.toml)"), extension="toml"))
        self.addParameter(QgsProcessingParameterString(
            self.CAMERA, self.tr("Camera id (empty = the first camera with a series)"),
            optional=True))
        self.addParameter(QgsProcessingParameterNumber(
            self.RADIUS, self.tr("Region around each target (radius, m)"), type=NUMBER_DOUBLE,
            defaultValue=5.0, minValue=0.001))
        self.addParameter(QgsProcessingParameterNumber(
            self.DIRECTION_AZ, self.tr("Compare along a direction: azimuth (° from north; "
                                       "empty = the magnitude)"),
            type=NUMBER_DOUBLE, optional=True, minValue=-360.0, maxValue=360.0))
        self.addParameter(QgsProcessingParameterNumber(
            self.DIRECTION_INC, self.tr("…and inclination (° from the downward vertical, "
                                        "90 = horizontal)"),
            type=NUMBER_DOUBLE, optional=True, minValue=0.0, maxValue=180.0))
        self.addParameter(QgsProcessingParameterNumber(
            self.POWER, self.tr("IDW distance coefficient"), type=NUMBER_DOUBLE,
            defaultValue=2.0, minValue=0.01, maxValue=99.0))
        self.addParameter(QgsProcessingParameterFeatureSink(
            self.OUTPUT_TABLE, self.tr("Comparison per target (mm)"), type=SOURCE_TABLE))
        self.addParameter(QgsProcessingParameterRasterDestination(
            self.OUTPUT_IDW, self.tr("IDW of the target displacements (mm)")))
        self.addParameter(QgsProcessingParameterRasterDestination(
            self.OUTPUT_DIFFERENCE, self.tr("DIPHORM minus the targets' IDW (mm)")))
        self.addOutput(QgsProcessingOutputRasterLayer(
            self.OUTPUT_MAP, self.tr("DIPHORM map raster the IDW is computed on")))
        self.addOutput(QgsProcessingOutputNumber(self.OUTPUT_RMSE, self.tr("Overall RMSE (mm)")))
        self.addOutput(QgsProcessingOutputNumber(self.OUTPUT_N,
                                                 self.tr("Compared dates (all targets)")))
        self.addOutput(QgsProcessingOutputString(self.OUTPUT_SUMMARY,
                                                 self.tr("Summary (JSON)")))

    def _direction(self, parameters, context):
        def value(key):
            v = parameters.get(key)
            if v is None or (isinstance(v, str) and not v.strip()):
                return None
            return self.parameterAsDouble(parameters, key, context)

        az, inc = value(self.DIRECTION_AZ), value(self.DIRECTION_INC)
        if (az is None) != (inc is None):
            from ..core.errors import InputError

            raise InputError("give both the azimuth and the inclination of the direction "
                             "(DIRECTION_AZ, DIRECTION_INC), or neither to compare magnitudes")
        return None if az is None else (az, inc)

    def process(self, parameters, context, feedback) -> dict:
        from ..core.analysis import target_period_values
        from ..core.errors import InputError

        site_file = self.parameterAsFile(parameters, self.SITE, context)
        radius = self.parameterAsDouble(parameters, self.RADIUS, context)
        power = self.parameterAsDouble(parameters, self.POWER, context)
        direction = self._direction(parameters, context)
        camera = self.parameterAsString(parameters, self.CAMERA, context).strip() or None
        from ..core.site import load_site

        site = load_site(site_file, check_files=False)
        tg = site.targets or {}
        if not tg.get("points") or not tg.get("series"):
            raise InputError(f"{site.file} has no [targets] with points and series: add the "
                             "RTS target layer and its series CSV (docs/site_toml.md) to "
                             "compare with the total station")
        from ..core.store import open_site_store

        with open_site_store(site, create=False) as store:
            cmp, rts, targets, map_path, t_from, t_to, cam = self._compare(
                site, store, camera, radius, direction, feedback)
        feedback.setProgress(40)
        table = self._write_table(parameters, context, cmp)
        tv = target_period_values(rts, targets, t_from, t_to, direction)
        stats, idw_path, diff_path = self._idw(parameters, context, feedback, site, map_path,
                                               tv, (t_from, t_to), direction, power)
        summary = cmp.to_dict() | {"camera": cam, "idw_power": power,
                                   "difference_statistics": stats,
                                   "period": [str(t_from), str(t_to)]}
        o = summary["overall"]
        if o["n"]:
            feedback.pushInfo(f"overall: RMSE {o['rmse_mm']:.2f} mm, bias "
                              f"{o['bias_mm']:+.2f} mm, n {o['n']}")
        else:
            feedback.reportError("no target had DIPHORM nodes within the radius at the RTS's "
                                 "dates: widen RADIUS", fatalError=False)
        if stats["n"]:
            feedback.pushInfo(f"DIPHORM − IDW: mean {stats['mean_mm']:+.2f} mm, RMSE "
                              f"{stats['rmse_mm']:.2f} mm over {stats['n']} cells")
        return {self.OUTPUT_TABLE: table, self.OUTPUT_IDW: idw_path,
                self.OUTPUT_DIFFERENCE: diff_path, self.OUTPUT_MAP: map_path,
                self.OUTPUT_RMSE: o["rmse_mm"], self.OUTPUT_N: o["n"],
                self.OUTPUT_SUMMARY: json.dumps(summary, default=str)}

    def _compare(self, site, store, camera, radius, direction, feedback):
        """The comparison and the map raster of the whole record (in a temporary folder)."""
        from ..core.analysis import compare_with_targets
        from ..core.errors import InputError
        from ..core.io.rts import read_rts_series, read_rts_targets
        from ..core.pipeline import export_site
        from ..core.pipeline._export import _frames
        from ..core.store import _monitoring as ms

        cams = ms.cameras_with_series(store)
        if not cams:
            raise InputError(f"the store of {site.root} has no series yet: run `diphorm run` "
                             "(Run the monitoring) first")
        if camera is not None:
            site.camera(camera)        # a ConfigError naming the site's cameras
            if camera not in cams:
                raise InputError(f"camera {camera} has no series in the store yet: run "
                                 "`diphorm run` first")
        cam = camera or cams[0]
        if len(cams) > 1 and camera is None:
            feedback.pushInfo(f"cameras with a series: {', '.join(cams)}; comparing {cam}")
        series, nodes = _frames(store, cam)
        tg = site.targets
        targets = read_rts_targets(tg["points"], id_field=tg.get("id_field", "id"),
                                   crs=site.crs)
        rts = read_rts_series(tg["series"], timezone=site.timezone)
        cmp = compare_with_targets(series, nodes, targets, rts, radius_m=radius,
                                   direction=direction)
        feedback.setProgress(10)
        tmp = Path(QgsProcessingUtils.tempFolder()) / f"diphorm_compare_{uuid.uuid4().hex}"
        res = export_site(site, store, out_dir=tmp, what=("raster",), camera=cam,
                          progress=lambda p: feedback.setProgress(10 + 0.3 * p))
        map_path = res.get(cam, {}).get("map_raster")
        if not map_path:
            raise InputError(f"{site.file}: the surface epoch of {cam} has no DEM, so there "
                             "is no map raster to put the IDW on: add `dem` to its [[surfaces]]")
        t = series["time_utc"]
        return cmp, rts, targets, map_path, t.min(), t.max(), cam

    def _write_table(self, parameters, context, cmp) -> str:
        """The table per target and overall; returns the sink's destination id."""
        fields = QgsFields()
        for name, kind in (("target", "QString"), ("n", "Int"), ("rmse_mm", "Double"),
                           ("bias_mm", "Double"), ("r", "Double")):
            fields.append(make_field(name, kind))
        sink, dest = self.parameterAsSink(parameters, self.OUTPUT_TABLE, context,
                                                    fields, NO_GEOMETRY,
                                                    QgsCoordinateReferenceSystem())
        if sink is None:
            raise QgsProcessingException(self.invalidSinkError(parameters, self.OUTPUT_TABLE))
        for tid, m in cmp.metrics.items():      # the targets, then "overall"
            f = QgsFeature(fields)
            f.setAttributes([str(tid), int(m["n"]), m["rmse_mm"], m["bias_mm"], m["r"]])
            sink.addFeature(f, FAST_INSERT)
        del sink                                 # flushes a file sink
        return dest

    def _idw(self, parameters, context, feedback, site, map_path, tv, period, direction,
             power):
        """QGIS's IDW of the targets' displacement over ``period`` (``tv``:
        :func:`~diphorm.core.analysis.target_period_values`) on the map raster's grid, and
        DIPHORM − IDW; returns (statistics, idw path, difference path)."""
        import numpy as np
        import processing
        import rasterio

        from ..core.analysis import difference_statistics
        from ..core.errors import InputError
        from ..core.products import diphorm_measure, grid_from_raster
        from ..core.products._maps import write_cog

        t_from, t_to = period
        tv = tv[np.isfinite(tv["value_mm"].to_numpy(float))]
        if len(tv) == 0:
            raise InputError("no target has RTS observations at both ends of the record "
                             f"({t_from} → {t_to}): nothing to interpolate")
        grid = grid_from_raster(map_path)
        rows, cols = grid.shape
        x0, step, _, y0, _, _ = grid.geotransform
        layer = QgsVectorLayer(f"Point?crs={site.crs}&field=target_id:string"
                               "&field=value_mm:double", "rts_targets", "memory")
        feats = []
        for tid, x, y, v in tv[["target_id", "x", "y", "value_mm"]].itertuples(index=False):
            f = QgsFeature(layer.fields())
            f.setAttributes([str(tid), float(v)])
            f.setGeometry(QgsGeometry.fromPointXY(QgsPointXY(float(x), float(y))))
            feats.append(f)
        layer.dataProvider().addFeatures(feats)
        store = context.temporaryLayerStore()
        store.addMapLayer(layer)
        layer_id = layer.id()
        del layer
        # a .tif name: QGIS 3.40/3.44 write the grid through GDAL's Create(), which the ASCII
        # grid driver lacks (an .asc name writes nothing and reports no error); 3.22 writes ASCII
        # grid text whatever the name, and GDAL reads it by content
        raw = QgsProcessingUtils.generateTempFilename("rts_idw.tif")
        try:
            extent = f"{x0!r},{x0 + cols * step!r},{y0 - rows * step!r},{y0!r} [{site.crs}]"
            out = processing.run("qgis:idwinterpolation", {
                "INTERPOLATION_DATA": f"{layer_id}::~::0::~::1::~::0",
                "DISTANCE_COEFFICIENT": power, "EXTENT": extent, "PIXEL_SIZE": step,
                "COLUMNS": cols, "ROWS": rows, "OUTPUT": raw},
                context=context, feedback=feedback, is_child_algorithm=True)
        finally:
            store.removeMapLayer(layer_id)
        feedback.setProgress(80)
        with rasterio.open(out["OUTPUT"]) as src:
            idw = src.read(1, masked=True).astype(np.float64).filled(np.nan)
        if idw.shape != (rows, cols):
            raise InputError(f"QGIS's IDW wrote a {idw.shape} grid for the {rows, cols} map "
                             "raster grid")
        with rasterio.open(map_path) as src:
            bands = src.read(masked=True).astype(np.float64).filled(np.nan)
        ours = diphorm_measure(bands, direction)
        diff = np.where(np.isfinite(ours) & np.isfinite(idw), ours - idw, np.nan)
        what = "magnitude" if direction is None else (
            f"component along azimuth {direction[0]:g}°, inclination {direction[1]:g}°")
        tags = {"quantity": what, "idw": "qgis:idwinterpolation", "idw_power": power,
                "period": f"{t_from} → {t_to}"}
        idw_path = self.parameterAsOutputLayer(parameters, self.OUTPUT_IDW, context)
        diff_path = self.parameterAsOutputLayer(parameters, self.OUTPUT_DIFFERENCE, context)
        write_cog(idw_path, idw, grid.geotransform, site.crs, descriptions=["rts_idw_mm"],
                  tags=tags)
        write_cog(diff_path, diff, grid.geotransform, site.crs,
                  descriptions=["diphorm_minus_rts_idw_mm"], tags=tags)
        feedback.setProgress(100)
        return difference_statistics(ours, idw), idw_path, diff_path
