"""diphorm:importcamera — a Metashape / OpenCV / DICe camera file → DIPHORM camera JSON."""

from __future__ import annotations

from pathlib import Path

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterCrs,
    QgsProcessingParameterFile,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterString,
    QgsProcessingParameterVectorDestination,
)

from ..diphorm_qgis.compat import SOURCE_VECTOR_POINT
from .algorithm import DiphormAlgorithm


class ImportCameraAlgorithm(DiphormAlgorithm):
    NAME = "importcamera"
    DISPLAY_NAME = "Import camera file"
    GROUP_ID = "setup"
    HELP = (
        "Converts a camera calibration to a DIPHORM camera file (JSON, OpenCV convention): an "
        "Agisoft Metashape cameras XML (File › Export › Cameras; its calibration, camera "
        "transform, chunk transform and reference CRS; cx, cy offsets, swapped P1/P2, B1/B2 "
        "affinity and the half-pixel origin are converted), an OpenCV FileStorage file "
        "(YAML/JSON/XML), a DICe camera XML, or a DIPHORM JSON. XML files with a DTD or entities "
        "are refused.\n\n"
        "Camera label: the photo to take from a Metashape file with several aligned cameras. "
        "CRS: for files without one (Metashape local coordinates, OpenCV); it must agree with "
        "the file's CRS when it has one. Optionally writes the camera position and field of "
        "view as a GeoPackage (needs a CRS and a pose).\n\n"
        "Paper §2.1 (the camera model: focal length and principal point in px, Brown–Conrady "
        "distortion, pose in the site CRS in metres).\n\n"
        "Command line: diphorm camera import cameras.xml --label IMG_0001 --out cam1.json"
    )

    INPUT = "INPUT"
    CAMERA_LABEL = "CAMERA_LABEL"
    CAMERA_ID = "CAMERA_ID"
    CRS = "CRS"
    OUTPUT = "OUTPUT"
    OUTPUT_LAYER = "OUTPUT_LAYER"

    def initAlgorithm(self, config=None):
        self.addParameter(QgsProcessingParameterFile(self.INPUT, self.tr("Camera file")))
        self.addParameter(QgsProcessingParameterString(
            self.CAMERA_LABEL, self.tr("Camera (photo) label in a Metashape file"),
            optional=True))
        self.addParameter(QgsProcessingParameterString(
            self.CAMERA_ID, self.tr("Camera id in the site (default: output file name)"),
            optional=True))
        self.addParameter(QgsProcessingParameterCrs(
            self.CRS, self.tr("CRS (for files without one)"), optional=True))
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT, self.tr("DIPHORM camera file"), self.tr("DIPHORM camera (*.json)")))
        layer = QgsProcessingParameterVectorDestination(
            self.OUTPUT_LAYER, self.tr("Camera position and field of view"),
            SOURCE_VECTOR_POINT, optional=True, createByDefault=False)
        layer.setSupportsNonFileBasedOutput(False)
        self.addParameter(layer)
        for name, label in (("WIDTH", "Image width (px)"), ("HEIGHT", "Image height (px)"),
                            ("FOCAL_PX", "Focal length fx (px)")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))

    def process(self, parameters, context, feedback):
        from ..core.camera import import_camera, same_crs, write_camera_layer

        src = self.parameterAsFile(parameters, self.INPUT, context)
        cam = import_camera(src, label=self.parameterAsString(parameters, self.CAMERA_LABEL,
                                                              context) or None)
        crs_param = self.parameterAsCrs(parameters, self.CRS, context)
        if crs_param.isValid():
            crs = crs_param.authid() or crs_param.toWkt()
            if cam.crs and not same_crs(cam.crs, crs):
                raise QgsProcessingException(self.tr(
                    f"{Path(src).name} is in CRS {cam.crs}, the CRS parameter says {crs}: leave "
                    "the parameter empty or export the camera in the site CRS"))
            cam.crs = cam.crs or crs
        out = self.parameterAsFileOutput(parameters, self.OUTPUT, context)
        cam.label = self.parameterAsString(parameters, self.CAMERA_ID, context) or Path(out).stem
        cam.save(out)
        feedback.pushInfo(self.tr(
            f"{cam.width}×{cam.height} px, fx {cam.K[0, 0]:.2f} px, CRS {cam.crs or 'none'}"))
        if "crs_fit_px" in cam.metadata:
            feedback.pushInfo(self.tr(
                f"rotation fitted to the CRS within {cam.metadata['crs_fit_px']:.3f} px"))
        result = {self.OUTPUT: out, "WIDTH": cam.width, "HEIGHT": cam.height,
                  "FOCAL_PX": float(cam.K[0, 0])}
        layer = self.parameterAsOutputLayer(parameters, self.OUTPUT_LAYER, context)
        if layer:
            if cam.metadata.get("intrinsics_only"):
                raise QgsProcessingException(self.tr(
                    "the file has intrinsics only (no pose): no camera position to map"))
            write_camera_layer(layer, cam)
            result[self.OUTPUT_LAYER] = layer
        return result
