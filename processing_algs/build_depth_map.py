"""diphorm:builddepthmap — per-pixel XYZ, normal, θ, GSD and range of a camera (paper §2.1–2.2)."""

from __future__ import annotations

from pathlib import Path

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingOutputRasterLayer,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterCrs,
    QgsProcessingParameterFile,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
)

from ..diphorm_qgis.compat import NUMBER_DOUBLE
from .algorithm import DiphormAlgorithm


class BuildDepthMapAlgorithm(DiphormAlgorithm):
    NAME = "builddepthmap"
    DISPLAY_NAME = "Build depth map (XYZ, θ, GSD per pixel)"
    GROUP_ID = "setup"
    HELP = (
        "For every pixel of the camera's undistorted image (same K and size), the world XYZ of "
        "the first visible surface of a reference scan (LAS/LAZ) or DEM (GeoTIFF): points "
        "behind a nearer surface never leak through the gaps of a sparse scan; small gaps are "
        "filled smoothly, large ones stay empty.\n\n"
        "The output folder holds image-space rasters that overlay the photo: xyz.tif (3 bands "
        "float64: X, Y, Z in the site CRS), normal.tif, theta_deg.tif (angle between the "
        "surface normal and the line of sight; the paper rejects θ > 70°), gsd_m.tif (ground "
        "sampling distance along the surface, m/px, θ included), range_m.tif, valid.tif (1 "
        "valid, 0 no data or sky, 2 occluded, 3 outside the scan) and depthmap.json.\n\n"
        "A scan without a CRS in its header needs the CRS parameter.\n\n"
        "Paper §2.1–2.2 (depth map of the reference surface, θ and GSD per pixel); lengths in "
        "metres, angles in degrees.\n\n"
        "Command line: diphorm depthmap --camera cam1.json --surface scan.laz --out depth/cam1"
    )

    CAMERA = "CAMERA"
    SURFACE = "SURFACE"
    CRS = "CRS"
    VALID_FROM = "VALID_FROM"
    MAX_GAP = "MAX_GAP"
    FIGURES = "FIGURES"
    OUTPUT_FOLDER = "OUTPUT_FOLDER"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.CAMERA, self.tr("Camera file (DIPHORM JSON)"), extension="json"))
        self.addParameter(QgsProcessingParameterFile(
            self.SURFACE, self.tr("Reference surface (LAS/LAZ scan or GeoTIFF DEM)"),
            fileFilter="Surfaces (*.las *.laz *.LAS *.LAZ *.tif *.tiff)"))
        self.addParameter(QgsProcessingParameterCrs(
            self.CRS, self.tr("CRS of the surface if its file has none"), optional=True))
        self.addParameter(QgsProcessingParameterString(
            self.VALID_FROM, self.tr("Valid from (YYYY-MM-DD)"), optional=True))
        self.addParameter(QgsProcessingParameterNumber(
            self.MAX_GAP, self.tr("Widest gap to fill (px; empty = measured)"),
            NUMBER_DOUBLE, optional=True, minValue=1.0))
        self.addParameter(QgsProcessingParameterBoolean(
            self.FIGURES, self.tr("Also write θ, GSD and range figures (PNG)"), False))
        self.addParameter(QgsProcessingParameterFolderDestination(
            self.OUTPUT_FOLDER, self.tr("Depth-map folder")))
        for name, label in (("XYZ", "XYZ (3 bands)"), ("THETA", "θ (deg)"),
                            ("GSD", "GSD (m/px)"), ("RANGE", "Range (m)"),
                            ("VALID", "Validity code")):
            self.addOutput(QgsProcessingOutputRasterLayer(name, self.tr(label)))
        self.addOutput(QgsProcessingOutputNumber("FRACTION_VALID",
                                                 self.tr("Fraction of valid pixels")))

    def process(self, parameters, context, feedback):
        from ..core.camera import Camera
        from ..core.io.depthmap_io import file_hash, write_depth_map
        from ..core.surface import build_depth_map, open_surface, parse_valid_from

        camera = Camera.load(self.parameterAsFile(parameters, self.CAMERA, context))
        surface_path = self.parameterAsFile(parameters, self.SURFACE, context)
        crs_param = self.parameterAsCrs(parameters, self.CRS, context)
        crs = (crs_param.authid() or crs_param.toWkt()) if crs_param.isValid() else camera.crs
        valid_from = self.parameterAsString(parameters, self.VALID_FROM, context).strip()
        valid_from = parse_valid_from(valid_from).isoformat() if valid_from else None
        max_gap = (self.parameterAsDouble(parameters, self.MAX_GAP, context)
                   if parameters.get(self.MAX_GAP) not in (None, "") else None)
        out = self.parameterAsString(parameters, self.OUTPUT_FOLDER, context)
        feedback.pushInfo(self.tr(f"Depth map of {camera.label} on {Path(surface_path).name}"))
        surface = open_surface(surface_path, crs=crs)
        dm = build_depth_map(camera, surface, max_gap_px=max_gap,
                             **self.core_callbacks(feedback))
        dm.metadata.update(valid_from=valid_from, surface_hash=file_hash(surface_path))
        write_depth_map(dm, out,
                        figures=self.parameterAsBoolean(parameters, self.FIGURES, context))
        frac = dm.fraction_valid()
        feedback.pushInfo(self.tr(f"{100 * frac:.1f} % of the pixels are valid, "
                                  f"{dm.metadata['points_occluded']} points hidden"))
        folder = Path(out)
        return {
            self.OUTPUT_FOLDER: out,
            "XYZ": str(folder / "xyz.tif"),
            "THETA": str(folder / "theta_deg.tif"),
            "GSD": str(folder / "gsd_m.tif"),
            "RANGE": str(folder / "range_m.tif"),
            "VALID": str(folder / "valid.tif"),
            "FRACTION_VALID": frac,
        }
