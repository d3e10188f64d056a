"""diphorm:undistortimages — undistort a photo or a folder of photos (DESIGN §3)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFile,
    QgsProcessingParameterFolderDestination,
)

from ..diphorm_qgis.compat import FILE_FOLDER
from .algorithm import DiphormAlgorithm

INTERPOLATIONS = ("linear", "cubic", "lanczos")


class UndistortImagesAlgorithm(DiphormAlgorithm):
    NAME = "undistortimages"
    DISPLAY_NAME = "Undistort photos"
    GROUP_ID = "daily"
    HELP = (
        "Removes the lens distortion of a photo, or of every photo of a folder (jpg, png, tif), "
        "with a camera file. The undistorted photos keep the camera's K and size, so their "
        "pixels follow the pinhole model of the same camera; JPEGs keep their EXIF (acquisition "
        "time). The resampling maps are cached per camera in the cache folder (safe to "
        "delete).\n\n"
        "Paper §2.2 (every photo is undistorted before the correlation); the output photos have"
        " the input's size in pixels.\n\n"
        "Command line: diphorm undistort cameras/cam1.json images/cam1 undistorted/cam1 "
        "--cache cache"
    )

    CAMERA = "CAMERA"
    INPUT = "INPUT"
    INPUT_FOLDER = "INPUT_FOLDER"
    INTERPOLATION = "INTERPOLATION"
    CACHE = "CACHE"
    OUTPUT = "OUTPUT"

    def initAlgorithm(self, config=None):
        self.addParameter(QgsProcessingParameterFile(self.CAMERA, self.tr("Camera file")))
        self.addParameter(QgsProcessingParameterFile(
            self.INPUT, self.tr("Photo"), optional=True))
        self.addParameter(QgsProcessingParameterFile(
            self.INPUT_FOLDER, self.tr("…or folder of photos"),
            behavior=FILE_FOLDER, optional=True))
        self.addParameter(QgsProcessingParameterEnum(
            self.INTERPOLATION, self.tr("Interpolation"), options=list(INTERPOLATIONS),
            defaultValue=0))
        self.addParameter(QgsProcessingParameterFile(
            self.CACHE, self.tr("Cache folder for the maps"),
            behavior=FILE_FOLDER, optional=True))
        self.addParameter(QgsProcessingParameterFolderDestination(
            self.OUTPUT, self.tr("Output folder")))
        self.addOutput(QgsProcessingOutputNumber("COUNT", self.tr("Photos undistorted")))

    def process(self, parameters, context, feedback):
        from ..core.camera import import_camera, undistort_images

        photo = self.parameterAsFile(parameters, self.INPUT, context)
        folder = self.parameterAsFile(parameters, self.INPUT_FOLDER, context)
        if bool(photo) == bool(folder):
            raise QgsProcessingException(self.tr("give either a photo or a folder of photos"))
        out = self.parameterAsString(parameters, self.OUTPUT, context)
        from pathlib import Path

        Path(out).mkdir(parents=True, exist_ok=True)
        cam = import_camera(self.parameterAsFile(parameters, self.CAMERA, context))
        written = undistort_images(
            cam, photo or folder, out,
            cache_dir=self.parameterAsFile(parameters, self.CACHE, context) or None,
            interpolation=INTERPOLATIONS[self.parameterAsEnum(parameters, self.INTERPOLATION,
                                                              context)],
            **self.core_callbacks(feedback))
        feedback.pushInfo(self.tr(f"undistorted {len(written)} photo(s) into {out}"))
        return {self.OUTPUT: out, "COUNT": len(written)}
