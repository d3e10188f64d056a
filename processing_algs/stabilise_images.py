"""diphorm:stabiliseimages — the camera motion of a series of photos, on stable anchors (§2.2)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingOutputString,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFile,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
)

from ..diphorm_qgis.compat import FILE_FOLDER, NUMBER_DOUBLE, NUMBER_INTEGER
from .algorithm import DiphormAlgorithm

MODELS = ("rotation", "homography", "similarity", "translation")
PHOTO_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff")


class StabiliseImagesAlgorithm(DiphormAlgorithm):
    NAME = "stabiliseimages"
    DISPLAY_NAME = "Stabilise photos (camera motion on stable anchors)"
    GROUP_ID = "daily"
    HELP = (
        "Measures how the fixed camera turned between a reference photo and each later photo "
        "of a folder (paper §2.2, §3.3): wind on the mast, the box warming in the sun, the "
        "ground settling. Image correlation on the stable anchors (bedrock, walls, building "
        "corners: the stable mask) measures the motion; a model fitted on them, robustly and "
        "weighted by each anchor's uncertainty, describes it:\n"
        "• rotation (default; needs the camera file): the camera turned by three small angles "
        "(tilt about the image x axis, pan about y, roll about the optical axis, degrees) — "
        "exact for a camera that only turns, whatever the distance of the anchors;\n"
        "• homography, similarity, translation: for photos without a camera file.\n"
        "Large shakes (tens of pixels) are first found on reduced photos, so no wide search is "
        "needed.\n\n"
        "The photos must be undistorted with the camera given (Undistort photos). For each "
        "later photo the motion table has the model's parameters and their 1σ, the anchors "
        "used and rejected, the residual RMS (px) and the largest image motion (px). "
        "Warnings ask for a recalibration when the motion exceeds the limit, when the residual "
        "says the anchors or the camera position moved, or when the view direction drifts "
        "steadily over the days (Theil–Sen slope beyond the limit in °/day). A plot shows the "
        "motion over time; optionally every later photo is written remapped into the "
        "reference geometry, for viewing and animation.\n\n"
        "Command line: diphorm stabilise ref.jpg later/ --camera cam1.json --stable-mask "
        "stable.png --out motion.csv --plot motion.png --stabilised-dir stabilised"
    )

    REFERENCE = "REFERENCE"
    FOLDER = "FOLDER"
    CAMERA = "CAMERA"
    STABLE_MASK = "STABLE_MASK"
    MODEL = "MODEL"
    PATCH = "PATCH"
    SPACING = "SPACING"
    SEARCH = "SEARCH"
    MAX_SHIFT = "MAX_SHIFT"
    DRIFT = "DRIFT"
    TIMEZONE = "TIMEZONE"
    OUTPUT_TABLE = "OUTPUT_TABLE"
    OUTPUT_PLOT = "OUTPUT_PLOT"
    OUTPUT_STABILISED = "OUTPUT_STABILISED"

    def initAlgorithm(self, config=None):
        self.addParameter(QgsProcessingParameterFile(
            self.REFERENCE, self.tr("Reference photo (undistorted)")))
        self.addParameter(QgsProcessingParameterFile(
            self.FOLDER, self.tr("Folder of later photos (undistorted, same camera)"),
            behavior=FILE_FOLDER))
        self.addParameter(QgsProcessingParameterFile(
            self.STABLE_MASK, self.tr("Stable-anchor mask image (non-zero = stable ground)")))
        self.addParameter(QgsProcessingParameterFile(
            self.CAMERA, self.tr("Camera file (needed by the rotation model)"), optional=True))
        self.addParameter(QgsProcessingParameterEnum(
            self.MODEL, self.tr("Motion model"), options=list(MODELS), defaultValue=0))
        self.addParameter(QgsProcessingParameterNumber(
            self.PATCH, self.tr("Anchor patch size (px)"), NUMBER_INTEGER,
            40, minValue=5))
        self.addParameter(QgsProcessingParameterNumber(
            self.SPACING, self.tr("Anchor grid spacing (px)"),
            NUMBER_INTEGER, 40, minValue=1))
        self.addParameter(QgsProcessingParameterNumber(
            self.SEARCH, self.tr("Search radius around the coarse estimate (px)"),
            NUMBER_INTEGER, 16, minValue=1))
        self.addParameter(QgsProcessingParameterNumber(
            self.MAX_SHIFT, self.tr("Recalibrate beyond this image motion (px)"),
            NUMBER_DOUBLE, 10.0, minValue=0.01))
        self.addParameter(QgsProcessingParameterNumber(
            self.DRIFT, self.tr("Drift warning beyond this steady turn (°/day)"),
            NUMBER_DOUBLE, 0.005, minValue=1e-6))
        self.addParameter(QgsProcessingParameterString(
            self.TIMEZONE, self.tr("Time zone of the photos' EXIF times"), defaultValue="UTC"))
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT_TABLE, self.tr("Motion table"), self.tr("CSV files (*.csv)")))
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT_PLOT, self.tr("Plot of the motion over time"),
            self.tr("PNG files (*.png)"), optional=True))
        self.addParameter(QgsProcessingParameterFolderDestination(
            self.OUTPUT_STABILISED, self.tr("Stabilised photos (remapped into the reference)"),
            optional=True, createByDefault=False))
        self.addOutput(QgsProcessingOutputNumber("PHOTOS", self.tr("Later photos")))
        self.addOutput(QgsProcessingOutputNumber("STABILISED", self.tr("Photos stabilised")))
        self.addOutput(QgsProcessingOutputNumber(
            "MEDIAN_RESIDUAL_PX", self.tr("Median anchor residual RMS (px)")))
        self.addOutput(QgsProcessingOutputNumber(
            "MAX_SHIFT_PX", self.tr("Largest image motion (px)")))
        self.addOutput(QgsProcessingOutputString(
            "WARNINGS", self.tr("Recalibrate and drift warnings (one per line)")))

    def process(self, parameters, context, feedback):
        from pathlib import Path

        from ..core.camera import import_camera
        from ..core.dic import DicParams
        from ..core.stabilise import (
            DriftLimits,
            StabiliseParams,
            plot_motion_series,
            stabilise_series,
            write_motion_table,
        )

        ref = self.parameterAsFile(parameters, self.REFERENCE, context)
        folder = Path(self.parameterAsFile(parameters, self.FOLDER, context))
        photos = sorted(p for p in folder.iterdir() if p.suffix.lower() in PHOTO_SUFFIXES
                        and p.resolve() != Path(ref).resolve()) if folder.is_dir() else []
        if not photos:
            raise QgsProcessingException(self.tr(
                f"{folder}: no photos ({', '.join(PHOTO_SUFFIXES)}) in this folder"))
        cam_path = self.parameterAsFile(parameters, self.CAMERA, context)
        model = MODELS[self.parameterAsEnum(parameters, self.MODEL, context)]
        if model == "rotation" and not cam_path:
            raise QgsProcessingException(self.tr(
                "The rotation model needs the camera file (the K of the undistorted photos); "
                "give it, or choose homography, similarity or translation"))
        sp = StabiliseParams(model=model,
                             max_shift_px=self.parameterAsDouble(parameters, self.MAX_SHIFT,
                                                                 context))
        dp = DicParams(patch=self.parameterAsInt(parameters, self.PATCH, context),
                       spacing=self.parameterAsInt(parameters, self.SPACING, context),
                       search=self.parameterAsInt(parameters, self.SEARCH, context))
        limits = DriftLimits(drift_deg_per_day=self.parameterAsDouble(parameters, self.DRIFT,
                                                                      context))
        table = self.parameterAsFileOutput(parameters, self.OUTPUT_TABLE, context)
        plot = self.parameterAsFileOutput(parameters, self.OUTPUT_PLOT, context)
        stab_dir = self.parameterAsString(parameters, self.OUTPUT_STABILISED, context) or None
        feedback.pushInfo(self.tr(f"Stabilising {len(photos)} photo(s) on {Path(ref).name} "
                                  f"({model} model)"))
        series = stabilise_series(
            ref, photos, import_camera(cam_path) if cam_path else None,
            self.parameterAsFile(parameters, self.STABLE_MASK, context), sp, dp, limits,
            timezone=self.parameterAsString(parameters, self.TIMEZONE, context) or "UTC",
            stabilised_dir=stab_dir, **self.core_callbacks(feedback))
        write_motion_table(table, series.records, extra={"drift_warnings": series.drift_warnings})
        if plot and series.stabilised:
            plot_motion_series(plot, series.records)
        warnings = []
        for r in series.records:
            if r.error:
                warnings.append(f"{r.photo}: not stabilised: {r.error}")
            for w in (r.motion or {}).get("warnings", []):
                warnings.append(f"{r.photo}: {w}")
        warnings += series.drift_warnings
        for w in warnings:
            feedback.reportError(self.tr(w), fatalError=False)
        s = series.summary()
        feedback.pushInfo(self.tr(
            f"{s['stabilised']} of {s['photos']} photos stabilised; largest image motion "
            f"{s['max_shift_px'] if s['max_shift_px'] is not None else float('nan'):.2f} px"))
        out = {self.OUTPUT_TABLE: table, "PHOTOS": s["photos"], "STABILISED": s["stabilised"],
               "MEDIAN_RESIDUAL_PX": s["median_residual_rms_px"],
               "MAX_SHIFT_PX": s["max_shift_px"], "WARNINGS": "\n".join(warnings)}
        if plot and series.stabilised:
            out[self.OUTPUT_PLOT] = plot
        if stab_dir:
            out[self.OUTPUT_STABILISED] = stab_dir
        return out
