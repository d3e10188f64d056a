"""The ``diphorm`` Processing provider: every algorithm is listed here, one per line."""

from __future__ import annotations

from pathlib import Path

from qgis.core import QgsProcessingProvider
from qgis.PyQt.QtGui import QIcon

from .build_depth_map import BuildDepthMapAlgorithm
from .calibrate_camera import CalibrateCameraAlgorithm
from .compare_targets import CompareTargetsAlgorithm
from .coregister_clouds import CoregisterCloudsAlgorithm
from .export_products import ExportProductsAlgorithm
from .image_displacement import ImageDisplacementAlgorithm
from .import_camera import ImportCameraAlgorithm
from .ingest_photos import IngestPhotosAlgorithm
from .project_displacements import ProjectDisplacementsAlgorithm
from .rate_images import RateImagesAlgorithm
from .run_monitoring import RunMonitoringAlgorithm
from .select_daily_images import SelectDailyImagesAlgorithm
from .stabilise_images import StabiliseImagesAlgorithm
from .undistort_images import UndistortImagesAlgorithm

ICON = str(Path(__file__).resolve().parent.parent / "icon.png")


class DiphormProvider(QgsProcessingProvider):
    def id(self) -> str:
        return "diphorm"

    def name(self) -> str:
        return "DIPHORM"

    def longName(self) -> str:  # noqa: N802
        return "DIPHORM photogrammetric landslide monitoring"

    def icon(self):
        return QIcon(ICON)

    def loadAlgorithms(self):  # noqa: N802
        for alg in (
            ImageDisplacementAlgorithm(),
            StabiliseImagesAlgorithm(),
            CalibrateCameraAlgorithm(),
            ImportCameraAlgorithm(),
            UndistortImagesAlgorithm(),
            BuildDepthMapAlgorithm(),
            ProjectDisplacementsAlgorithm(),
            CoregisterCloudsAlgorithm(),
            IngestPhotosAlgorithm(),
            RateImagesAlgorithm(),
            SelectDailyImagesAlgorithm(),
            RunMonitoringAlgorithm(),
            ExportProductsAlgorithm(),
            CompareTargetsAlgorithm(),
        ):
            self.addAlgorithm(alg)
