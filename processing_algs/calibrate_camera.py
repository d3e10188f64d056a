"""diphorm:calibratecamera — pose (and intrinsics) of a fixed camera from GCPs (paper §2.1)."""

from __future__ import annotations

from pathlib import Path

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterCrs,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterField,
    QgsProcessingParameterFile,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
    QgsProcessingParameterVectorDestination,
    QgsWkbTypes,
)

from ..diphorm_qgis.compat import NUMBER_DOUBLE, SOURCE_VECTOR_POINT
from .algorithm import DiphormAlgorithm

#: Intrinsics that can be refined (the order of core.camera.INTRINSIC_NAMES).
REFINABLE = ("f", "cx", "cy", "k1", "k2", "p1", "p2", "k3")


class CalibrateCameraAlgorithm(DiphormAlgorithm):
    NAME = "calibratecamera"
    DISPLAY_NAME = "Calibrate camera from GCPs"
    GROUP_ID = "setup"
    HELP = (
        "Computes the pose of a fixed camera — and, on request, its intrinsics (focal length, "
        "principal point, distortion k1, k2, p1, p2, k3) — from ground control points picked on "
        "one of its photos: PnP with robust outlier rejection, then a least-squares adjustment; "
        "1σ uncertainties from the covariance.\n\n"
        "GCPs: a point layer (x, y from the geometry; z from the geometry's Z or a field; the "
        "pixel u = column and v = row in the original photo, top-left pixel centre 0,0, from "
        "fields) or a CSV file with the header id,x,y,z,u,v ('#' comments). At least 4 GCPs, 6 "
        "when refining intrinsics; refining them needs GCPs at different depths (non-planar).\n\n"
        "Start intrinsics: a camera file (DIPHORM JSON, Metashape XML, OpenCV YAML/JSON, DICe "
        "XML), else focal length and sensor width in mm, else the photo's EXIF, else estimated "
        "from ≥ 6 GCPs.\n\n"
        "Outputs: the camera file (DIPHORM JSON), the GCP residuals (px and m) as a point layer, "
        "the camera position, field of view and view rays as a GeoPackage, optionally a residual "
        "plot PNG.\n\n"
        "Paper §2.1 (camera calibration and orientation on surveyed GCPs); residuals in px and "
        "m, angles in degrees.\n\n"
        "Command line: diphorm calibrate --image IMG --gcps gcps.csv --crs EPSG:32633 "
        "--refine f,k1,k2 --out cameras/cam1.json --layer cam1.gpkg"
    )

    IMAGE = "IMAGE"
    GCPS = "GCPS"
    GCPS_CSV = "GCPS_CSV"
    ID_FIELD = "ID_FIELD"
    Z_FIELD = "Z_FIELD"
    U_FIELD = "U_FIELD"
    V_FIELD = "V_FIELD"
    CRS = "CRS"
    REFINE = "REFINE"
    INTRINSICS = "INTRINSICS"
    FOCAL_MM = "FOCAL_MM"
    SENSOR_WIDTH_MM = "SENSOR_WIDTH_MM"
    OUTLIER_PX = "OUTLIER_PX"
    LABEL = "LABEL"
    OUTPUT_CAMERA = "OUTPUT_CAMERA"
    OUTPUT_RESIDUALS = "OUTPUT_RESIDUALS"
    OUTPUT_CAMERA_LAYER = "OUTPUT_CAMERA_LAYER"
    OUTPUT_REPORT = "OUTPUT_REPORT"

    def initAlgorithm(self, config=None):
        self.addParameter(QgsProcessingParameterFile(
            self.IMAGE, self.tr("Photo the GCPs were picked on")))
        self.addParameter(QgsProcessingParameterFeatureSource(
            self.GCPS, self.tr("GCP point layer"), [SOURCE_VECTOR_POINT],
            optional=True))
        self.addParameter(QgsProcessingParameterFile(
            self.GCPS_CSV, self.tr("…or GCP CSV file (id,x,y,z,u,v)"), extension="csv",
            optional=True))
        for name, label, default in ((self.ID_FIELD, "GCP id field", "id"),
                                     (self.U_FIELD, "Pixel column field (u)", "u"),
                                     (self.V_FIELD, "Pixel row field (v)", "v"),
                                     (self.Z_FIELD, "Height field (if the points have no Z)",
                                      "z")):
            self.addParameter(QgsProcessingParameterField(
                name, self.tr(label), defaultValue=default, parentLayerParameterName=self.GCPS,
                optional=True))
        self.addParameter(QgsProcessingParameterCrs(
            self.CRS, self.tr("CRS of the GCPs (default: the layer's)"), optional=True))
        self.addParameter(QgsProcessingParameterEnum(
            self.REFINE, self.tr("Intrinsics to refine"), options=list(REFINABLE),
            allowMultiple=True, optional=True, defaultValue=[]))
        self.addParameter(QgsProcessingParameterFile(
            self.INTRINSICS, self.tr("Start intrinsics (camera file)"), optional=True))
        self.addParameter(QgsProcessingParameterNumber(
            self.FOCAL_MM, self.tr("…or lens focal length (mm)"),
            NUMBER_DOUBLE, optional=True, minValue=0.1))
        self.addParameter(QgsProcessingParameterNumber(
            self.SENSOR_WIDTH_MM, self.tr("…and sensor width (mm)"),
            NUMBER_DOUBLE, optional=True, minValue=0.1))
        self.addParameter(QgsProcessingParameterNumber(
            self.OUTLIER_PX, self.tr("Smallest outlier residual (px)"),
            NUMBER_DOUBLE, 3.0, minValue=0.1))
        self.addParameter(QgsProcessingParameterString(
            self.LABEL, self.tr("Camera id"), defaultValue="camera"))
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT_CAMERA, self.tr("Camera file"), self.tr("DIPHORM camera (*.json)")))
        res = QgsProcessingParameterVectorDestination(
            self.OUTPUT_RESIDUALS, self.tr("GCP residuals"), SOURCE_VECTOR_POINT)
        res.setSupportsNonFileBasedOutput(False)  # core writes the GeoPackage itself
        self.addParameter(res)
        cam = QgsProcessingParameterVectorDestination(
            self.OUTPUT_CAMERA_LAYER, self.tr("Camera position and field of view"),
            SOURCE_VECTOR_POINT)
        cam.setSupportsNonFileBasedOutput(False)
        self.addParameter(cam)
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT_REPORT, self.tr("Residual plot"), self.tr("PNG (*.png)"), optional=True,
            createByDefault=False))
        for name, label in (("RMSE_PX", "Reprojection RMSE (px)"), ("CENTRE_X", "Centre x"),
                            ("CENTRE_Y", "Centre y"), ("CENTRE_Z", "Centre z"),
                            ("AZIMUTH_DEG", "View azimuth (°, from grid north)"),
                            ("ELEVATION_DEG", "View elevation (°)"),
                            ("OUTLIERS", "Rejected GCPs")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))

    def _gcps_from_layer(self, parameters, context):
        import numpy as np

        from ..core.io.gcps import GcpSet

        source = self.parameterAsSource(parameters, self.GCPS, context)
        if source is None:
            return None, None
        fields = source.fields()
        names = {}
        for key in (self.ID_FIELD, self.U_FIELD, self.V_FIELD, self.Z_FIELD):
            names[key] = self.parameterAsString(parameters, key, context)
        for key in (self.ID_FIELD, self.U_FIELD, self.V_FIELD):
            if fields.indexOf(names[key]) < 0:
                raise QgsProcessingException(self.tr(
                    f"the GCP layer has no field '{names[key]}' ({key}); its fields are "
                    f"{', '.join(f.name() for f in fields)}"))
        has_z = QgsWkbTypes.hasZ(source.wkbType())
        if not has_z and fields.indexOf(names[self.Z_FIELD]) < 0:
            raise QgsProcessingException(self.tr(
                f"the GCP points have no Z and the layer has no field '{names[self.Z_FIELD]}'"))
        ids, xyz, uv, lines = [], [], [], []
        for feat in source.getFeatures():
            geom = feat.geometry()
            if geom.isEmpty():
                raise QgsProcessingException(self.tr(f"GCP feature {feat.id()} has no geometry"))
            pt = geom.constGet()
            z = pt.z() if has_z else feat[names[self.Z_FIELD]]
            try:
                vals = [float(pt.x()), float(pt.y()), float(z),
                        float(feat[names[self.U_FIELD]]), float(feat[names[self.V_FIELD]])]
            except (TypeError, ValueError):
                raise QgsProcessingException(self.tr(
                    f"GCP '{feat[names[self.ID_FIELD]]}' (feature {feat.id()}): z, u or v is "
                    "empty or not a number")) from None
            ids.append(str(feat[names[self.ID_FIELD]]))
            xyz.append(vals[:3])
            uv.append(vals[3:])
            lines.append(int(feat.id()))
        crs = source.sourceCrs()
        layer_crs = crs.authid() or crs.toWkt() if crs.isValid() else None
        return GcpSet(ids, np.array(xyz), np.array(uv), source.sourceName(), lines), layer_crs

    def process(self, parameters, context, feedback):
        from ..core.camera import (
            INTRINSIC_NAMES,
            calibrate_from_gcps,
            photo_size,
            plot_residuals,
            start_intrinsics,
            view_angles_deg,
            write_camera_layer,
            write_residual_layer,
        )
        from ..core.io.gcps import read_gcps
        from ..core.io.images import read_image

        assert tuple(INTRINSIC_NAMES) == REFINABLE  # the enum above mirrors the core names
        image = self.parameterAsFile(parameters, self.IMAGE, context)
        gcps, layer_crs = self._gcps_from_layer(parameters, context)
        csv = self.parameterAsFile(parameters, self.GCPS_CSV, context)
        if gcps is None and not csv:
            raise QgsProcessingException(self.tr("give a GCP point layer or a GCP CSV file"))
        if gcps is not None and csv:
            raise QgsProcessingException(self.tr("give a GCP layer or a CSV file, not both"))
        if gcps is None:
            gcps = read_gcps(csv)
        crs_param = self.parameterAsCrs(parameters, self.CRS, context)
        crs = (crs_param.authid() or crs_param.toWkt()) if crs_param.isValid() else layer_crs
        if not crs:
            raise QgsProcessingException(self.tr(
                "the CRS of the GCPs is unknown: set the CRS parameter (e.g. EPSG:32633)"))
        if layer_crs and crs_param.isValid():
            from ..core.camera import same_crs

            if not same_crs(layer_crs, crs):
                raise QgsProcessingException(self.tr(
                    f"the GCP layer is in {layer_crs}, the CRS parameter says {crs}: reproject "
                    "the layer or leave the CRS parameter empty"))
        refine = [REFINABLE[i] for i in self.parameterAsEnums(parameters, self.REFINE, context)]
        width, height = photo_size(image)
        focal = parameters.get(self.FOCAL_MM)
        sensor = parameters.get(self.SENSOR_WIDTH_MM)
        K, dist, how = start_intrinsics(
            width, height,
            intrinsics=self.parameterAsFile(parameters, self.INTRINSICS, context) or None,
            focal_mm=self.parameterAsDouble(parameters, self.FOCAL_MM, context)
            if focal not in (None, "") else None,
            sensor_width_mm=self.parameterAsDouble(parameters, self.SENSOR_WIDTH_MM, context)
            if sensor not in (None, "") else None,
            image=image, crs=crs)
        feedback.pushInfo(self.tr(f"{len(gcps)} GCPs, {width}×{height} px photo; start: {how}"))
        label = self.parameterAsString(parameters, self.LABEL, context) or "camera"
        result = calibrate_from_gcps(
            gcps, width, height, K=K, dist=dist, refine=refine, crs=crs, label=label,
            outlier_px=self.parameterAsDouble(parameters, self.OUTLIER_PX, context),
            metadata={"image": str(Path(image).resolve()), "start_intrinsics": how},
            progress=feedback.setProgress)
        cam = result.camera
        cam_path = self.parameterAsFileOutput(parameters, self.OUTPUT_CAMERA, context)
        cam.save(cam_path)
        outputs = {self.OUTPUT_CAMERA: cam_path}
        for key, writer in ((self.OUTPUT_RESIDUALS, write_residual_layer),
                            (self.OUTPUT_CAMERA_LAYER, write_camera_layer)):
            path = self.parameterAsOutputLayer(parameters, key, context)
            if Path(path).suffix.lower() != ".gpkg":
                raise QgsProcessingException(self.tr(
                    f"{key} must be written to a GeoPackage (.gpkg), not {path}"))
            writer(path, cam, result.residuals)
            outputs[key] = path
        report = self.parameterAsFileOutput(parameters, self.OUTPUT_REPORT, context)
        if report:
            plot_residuals(report, cam, result.residuals, image=read_image(image, grey=False))
            outputs[self.OUTPUT_REPORT] = report
        for w in result.warnings:
            feedback.pushWarning(self.tr(w))
        az, el, _ = view_angles_deg(cam.R)
        c = cam.centre
        feedback.pushInfo(self.tr(
            f"RMSE {result.rmse_px:.2f} px; centre {c[0]:.3f} {c[1]:.3f} {c[2]:.3f}; "
            f"azimuth {az:.3f}°, elevation {el:.3f}°"))
        outputs.update(RMSE_PX=result.rmse_px, CENTRE_X=float(c[0]), CENTRE_Y=float(c[1]),
                       CENTRE_Z=float(c[2]), AZIMUTH_DEG=az, ELEVATION_DEG=el,
                       OUTLIERS=len(result.outliers))
        return outputs
