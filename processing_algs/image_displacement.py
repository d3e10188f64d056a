"""diphorm:imagedisplacement — the displacement field between two photos (paper §2.2, §3.3)."""

from __future__ import annotations

from pathlib import Path

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFile,
    QgsProcessingParameterNumber,
    QgsProcessingParameterRasterDestination,
    QgsProcessingParameterRasterLayer,
    QgsProcessingParameterVectorDestination,
)

from ..diphorm_qgis.compat import NUMBER_DOUBLE, NUMBER_INTEGER, SOURCE_VECTOR_POINT
from ..diphorm_qgis.styles import style_output
from .algorithm import DiphormAlgorithm

# The choices of core.dic (DicParams), spelled here so that loading the plugin imports no numpy;
# tests/qgis checks that they are the core's.
REFINE_METHODS = ("icgn", "parabola")
SHAPES = ("translation", "affine")
SIMILARITIES = ("ncc", "gradient")
MOTION_MODELS = ("rotation", "homography", "similarity", "translation")


def layer_path(alg, parameters, name, context):
    """File path of a raster-layer parameter (a layer or a path), or None if optional and unset."""
    layer = alg.parameterAsRasterLayer(parameters, name, context)
    if layer is None:
        return None
    path = layer.source().split("|")[0]
    if not Path(path).is_file():
        raise QgsProcessingException(
            alg.tr(f"{name}: the layer is not a file on disk ({layer.source()})")
        )
    return path


class ImageDisplacementAlgorithm(DiphormAlgorithm):
    NAME = "imagedisplacement"
    DISPLAY_NAME = "Image displacement (correlation of two photos)"
    GROUP_ID = "daily"
    HELP = (
        "Measures the displacement of every node of a regular (Eulerian) grid between a reference "
        "photo and a later photo of the same fixed camera, by zero-normalised cross-correlation "
        "of square patches and a sub-pixel refinement (inverse-compositional Gauss–Newton, free "
        "of pixel locking; the 3-point parabola is kept for comparison).\n\n"
        "Displacements are in pixels: u along +x (right), v along +y (down). A node whose best "
        "NCC is below the threshold gets status 'low_ncc'; one that disagrees with its 8 grid "
        "neighbours (normalised median test, Westerweel & Scarano 2005: its difference from "
        "their median is more than the threshold times their spread) gets 'outlier'; nodes "
        "outside the mask are 'masked', too close to the border 'edge', on texture-less ground "
        "'no_texture'. Rows are never removed. The paper's global filter (status "
        "'percentile': modulus above the 99th percentile of the valid nodes) is off by default, "
        "as in the command line: it removes the fastest real motion; set the percentile to 99 "
        "to apply it.\n\n"
        "Options: the shape function 'affine' lets the displacement change linearly across a "
        "patch (slide rims, scarps; only nodes whose neighbours show strain are refined that "
        "way); the similarity 'gradient' correlates the band-passed Laplacian of the "
        "log-intensity instead of the grey levels, for photos taken at other hours, under "
        "moving shadows or on wet rock.\n\n"
        "With a stable-anchor mask (bedrock, walls), the camera's own motion is measured there "
        "and removed from every node, position by position: with the camera file, as the "
        "camera turning by three small angles (rotation model, exact whatever the distance of "
        "the anchors); without it, as a translation (or the model chosen). Large shakes are "
        "found on reduced photos first. The photos must then be undistorted with that "
        "camera.\n\n"
        "Outputs: a point layer in pixel coordinates (y flipped, so it overlays the reference "
        "photo opened as a raster) with x, y, u, v, ncc, sigma (1σ, px) and status, and a raster "
        "of the displacement magnitude (px) on the node grid, NoData where the status is not "
        "ok. The node layer is loaded graduated by the modulus; rejected nodes are hidden "
        "(legend rules switched off).\n\n"
        "Paper §2.2 (image correlation) and §3.3 (filters); displacements and σ in pixels.\n\n"
        "Command line: diphorm dic REF DEF --patch 40 --spacing 40 --search 16 --out nodes.gpkg"
    )

    REFERENCE = "REFERENCE"
    DEFORMED = "DEFORMED"
    MASK = "MASK"
    STABLE_MASK = "STABLE_MASK"
    CAMERA = "CAMERA"
    MOTION_MODEL = "MOTION_MODEL"
    PATCH = "PATCH"
    SPACING = "SPACING"
    SEARCH = "SEARCH"
    NCC_MIN = "NCC_MIN"
    PERCENTILE = "PERCENTILE"
    REFINE = "REFINE"
    SHAPE = "SHAPE"
    SIMILARITY = "SIMILARITY"
    MEDIAN_THRESHOLD = "MEDIAN_THRESHOLD"
    OUTPUT_NODES = "OUTPUT_NODES"
    OUTPUT_MAGNITUDE = "OUTPUT_MAGNITUDE"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterRasterLayer(
            self.REFERENCE, self.tr("Reference photo")))
        self.addParameter(QgsProcessingParameterRasterLayer(
            self.DEFORMED, self.tr("Later photo (same camera)")))
        self.addParameter(QgsProcessingParameterRasterLayer(
            self.MASK, self.tr("Area-of-interest mask (non-zero = measure)"), optional=True))
        self.addParameter(QgsProcessingParameterRasterLayer(
            self.STABLE_MASK, self.tr("Stable-anchor mask (non-zero = stable ground): camera "
                                      "motion measured there is removed"), optional=True))
        self.addParameter(QgsProcessingParameterFile(
            self.CAMERA, self.tr("Camera file of the undistorted photos (for the rotation "
                                 "model of the camera motion)"), optional=True))
        self.addParameter(QgsProcessingParameterEnum(
            self.MOTION_MODEL, self.tr("Camera-motion model (auto: rotation with a camera "
                                       "file, translation without)"),
            options=["auto", *MOTION_MODELS], defaultValue=0))
        self.addParameter(QgsProcessingParameterNumber(
            self.PATCH, self.tr("Patch size (px)"), NUMBER_INTEGER,
            40, minValue=5))
        self.addParameter(QgsProcessingParameterNumber(
            self.SPACING, self.tr("Grid spacing (px)"), NUMBER_INTEGER,
            40, minValue=1))
        self.addParameter(QgsProcessingParameterNumber(
            self.SEARCH, self.tr("Search radius (px)"), NUMBER_INTEGER,
            16, minValue=1))
        self.addParameter(QgsProcessingParameterNumber(
            self.NCC_MIN, self.tr("Minimum NCC"), NUMBER_DOUBLE,
            0.70, minValue=-1.0, maxValue=1.0))
        self.addParameter(QgsProcessingParameterNumber(
            self.MEDIAN_THRESHOLD, self.tr("Median test threshold: a node further from the "
                                           "median of its 8 neighbours than this many times "
                                           "their spread is an 'outlier' (0 = off)"),
            NUMBER_DOUBLE, 2.0, minValue=0.0))
        self.addParameter(QgsProcessingParameterNumber(
            self.PERCENTILE, self.tr("The paper's percentile filter on the modulus (paper: 99; "
                                     "100 = off)"),
            NUMBER_DOUBLE, 100.0, minValue=0.0, maxValue=100.0))
        self.addParameter(QgsProcessingParameterEnum(
            self.REFINE, self.tr("Sub-pixel refinement"), options=list(REFINE_METHODS),
            defaultValue=0))
        self.addParameter(QgsProcessingParameterEnum(
            self.SHAPE, self.tr("Shape function (affine: the displacement may change across "
                                "a patch, for slide rims and scarps)"),
            options=list(SHAPES), defaultValue=0))
        self.addParameter(QgsProcessingParameterEnum(
            self.SIMILARITY, self.tr("Similarity (gradient: for photos of other hours, moving "
                                     "shadows, wet rock)"),
            options=list(SIMILARITIES), defaultValue=0))
        nodes = QgsProcessingParameterVectorDestination(
            self.OUTPUT_NODES, self.tr("Displacement nodes"), SOURCE_VECTOR_POINT)
        nodes.setSupportsNonFileBasedOutput(False)  # core writes the GeoPackage itself
        self.addParameter(nodes)
        mag = QgsProcessingParameterRasterDestination(
            self.OUTPUT_MAGNITUDE, self.tr("Displacement magnitude (px)"))
        mag.setSupportsNonFileBasedOutput(False)
        self.addParameter(mag)
        self.addOutput(QgsProcessingOutputNumber("NODES", self.tr("Number of nodes")))
        self.addOutput(QgsProcessingOutputNumber("OK", self.tr("Nodes with status ok")))
        self.addOutput(QgsProcessingOutputNumber("MEDIAN_NCC", self.tr("Median NCC of ok nodes")))

    def process(self, parameters, context, feedback):
        from ..core.dic import DicParams, match_files
        from ..core.io.nodes import write_nodes_gpkg
        from ..core.io.rasters import image_space_transform, write_raster

        ref = layer_path(self, parameters, self.REFERENCE, context)
        dfm = layer_path(self, parameters, self.DEFORMED, context)
        mask = layer_path(self, parameters, self.MASK, context)
        stable = layer_path(self, parameters, self.STABLE_MASK, context)
        params = DicParams(
            patch=self.parameterAsInt(parameters, self.PATCH, context),
            spacing=self.parameterAsInt(parameters, self.SPACING, context),
            search=self.parameterAsInt(parameters, self.SEARCH, context),
            ncc_min=self.parameterAsDouble(parameters, self.NCC_MIN, context),
            percentile=self.parameterAsDouble(parameters, self.PERCENTILE, context),
            refine=REFINE_METHODS[self.parameterAsEnum(parameters, self.REFINE, context)],
            shape=SHAPES[self.parameterAsEnum(parameters, self.SHAPE, context)],
            similarity=SIMILARITIES[self.parameterAsEnum(parameters, self.SIMILARITY, context)],
            median_threshold=self.parameterAsDouble(parameters, self.MEDIAN_THRESHOLD, context),
        )
        nodes_path = self.parameterAsOutputLayer(parameters, self.OUTPUT_NODES, context)
        if Path(nodes_path).suffix.lower() != ".gpkg":
            raise QgsProcessingException(self.tr(
                f"Displacement nodes must be written to a GeoPackage (.gpkg), not {nodes_path}"))
        mag_path = self.parameterAsOutputLayer(parameters, self.OUTPUT_MAGNITUDE, context)
        feedback.pushInfo(self.tr(f"Correlating {Path(ref).name} → {Path(dfm).name}"))
        if stable is None:
            result = match_files(ref, dfm, params, mask_path=mask,
                                 **self.core_callbacks(feedback))
        else:
            from ..core.camera import import_camera
            from ..core.stabilise import StabiliseParams, describe_motion, stabilised_match_files

            cam_path = self.parameterAsFile(parameters, self.CAMERA, context)
            choice = self.parameterAsEnum(parameters, self.MOTION_MODEL, context)
            model = MOTION_MODELS[choice - 1] if choice else (
                "rotation" if cam_path else "translation")
            if model == "rotation" and not cam_path:
                raise QgsProcessingException(self.tr(
                    "The rotation model needs the camera file of the undistorted photos"))
            result, motion = stabilised_match_files(
                ref, dfm, params, stable, mask, import_camera(cam_path) if cam_path else None,
                StabiliseParams(model=model), **self.core_callbacks(feedback))
            feedback.pushInfo(self.tr("Camera motion removed: " + describe_motion(motion)))
            for warning in motion.warnings:
                feedback.reportError(self.tr(warning), fatalError=False)
        write_nodes_gpkg(nodes_path, result)
        style_output(context, nodes_path, "nodes_px")
        x0, y0 = float(result.x.min()), float(result.y.min())
        write_raster(mag_path, result.magnitude_grid(fill=-9999.0).astype("float32"),
                     image_space_transform(x0, y0, params.spacing), nodata=-9999.0,
                     descriptions=["displacement magnitude (px)"])
        summary = result.summary()
        feedback.pushInfo(self.tr(
            f"{summary['nodes']} nodes, {summary['ok']} ok, "
            f"median NCC {summary['median_ncc']:.3f}"))
        return {
            self.OUTPUT_NODES: nodes_path,
            self.OUTPUT_MAGNITUDE: mag_path,
            "NODES": summary["nodes"],
            "OK": summary["ok"],
            "MEDIAN_NCC": summary["median_ncc"],
        }
