"""diphorm:projectdisplacements — 2D pixel displacements → 3D vectors in mm (paper §2.2, §3.3)."""

from __future__ import annotations

from pathlib import Path

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFile,
    QgsProcessingParameterNumber,
    QgsProcessingParameterVectorDestination,
)

from ..diphorm_qgis.compat import FILE_FOLDER, NUMBER_DOUBLE, SOURCE_VECTOR_POINT
from ..diphorm_qgis.styles import style_output
from .algorithm import DiphormAlgorithm

NODE_FIELDS = ("x", "y", "u", "v", "ncc", "sigma", "status")


class ProjectDisplacementsAlgorithm(DiphormAlgorithm):
    NAME = "projectdisplacements"
    DISPLAY_NAME = "Project displacements to 3D"
    GROUP_ID = "daily"
    HELP = (
        "Turns the pixel displacements of a correlation (the node layer of 'Image "
        "displacement': fields x, y, u, v, ncc, sigma, status) into 3D displacements on the "
        "camera's depth map: X(x+u, y+v) − X(x, y), in millimetres (de_mm, dn_mm, dz_mm, "
        "dh_mm, mag_mm, azimuth_deg, plunge_deg).\n\n"
        "Nodes seen at θ above the threshold (paper: 70°) get status 'theta', nodes without "
        "a surface 'no_depth'; other statuses are kept and no row is removed. sigma_mm = "
        "sigma (px) × GSD (m/px) × 1000.\n\n"
        "Output: a PointZ GeoPackage in the site CRS, loaded graduated by mag_mm; nodes whose "
        "status is not ok are in legend rules switched off (tick them to see them).\n\n"
        "Paper §2.2 (2D → 3D on the depth map) and §3.3 (θ filter); displacements and σ in "
        "millimetres, angles in degrees.\n\n"
        "Command line: diphorm project --nodes nodes.csv --depth depth/cam1 --out nodes3d.gpkg"
    )

    NODES = "NODES"
    DEPTH = "DEPTH"
    THETA_MAX = "THETA_MAX"
    OUTPUT = "OUTPUT"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFeatureSource(
            self.NODES, self.tr("Displacement nodes (pixel space)"),
            [SOURCE_VECTOR_POINT]))
        self.addParameter(QgsProcessingParameterFile(
            self.DEPTH, self.tr("Depth-map folder"),
            behavior=FILE_FOLDER))
        self.addParameter(QgsProcessingParameterNumber(
            self.THETA_MAX, self.tr("Maximum θ (deg)"), NUMBER_DOUBLE,
            70.0, minValue=1.0, maxValue=90.0))
        out = QgsProcessingParameterVectorDestination(
            self.OUTPUT, self.tr("3D displacements"), SOURCE_VECTOR_POINT)
        out.setSupportsNonFileBasedOutput(False)  # core writes the GeoPackage itself
        self.addParameter(out)
        self.addOutput(QgsProcessingOutputNumber("NODES", self.tr("Nodes")))
        self.addOutput(QgsProcessingOutputNumber("OK", self.tr("Nodes with status ok")))

    def process(self, parameters, context, feedback):
        import numpy as np

        from ..core.io.depthmap_io import read_depth_map
        from ..core.io.layers import write_nodes3d_gpkg
        from ..core.projection import project_nodes

        source = self.parameterAsSource(parameters, self.NODES, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.NODES))
        names = [f.name() for f in source.fields()]
        missing = [k for k in ("x", "y", "u", "v") if k not in names]
        if missing:
            raise QgsProcessingException(self.tr(
                f"the node layer lacks the field(s) {', '.join(missing)}; its fields are "
                f"{', '.join(names)}"))
        cols = {k: [] for k in NODE_FIELDS if k in names}
        for feat in source.getFeatures():
            for k in cols:
                cols[k].append(feat[k])
        nodes = {k: (np.array([str(v) for v in vals]) if k == "status" else
                     np.array([np.nan if v is None else float(v) for v in vals]))
                 for k, vals in cols.items()}
        out = self.parameterAsOutputLayer(parameters, self.OUTPUT, context)
        if Path(out).suffix.lower() != ".gpkg":
            raise QgsProcessingException(self.tr(
                f"3D displacements must be written to a GeoPackage (.gpkg), not {out}"))
        dm = read_depth_map(self.parameterAsFile(parameters, self.DEPTH, context))
        res = project_nodes(nodes, dm,
                            theta_max_deg=self.parameterAsDouble(parameters, self.THETA_MAX,
                                                                 context))
        write_nodes3d_gpkg(out, res, crs=dm.crs)
        style_output(context, out, "nodes3d")
        summary = res.summary()
        feedback.pushInfo(self.tr(f"{summary['nodes']} nodes, {summary['ok']} ok, statuses "
                                  f"{summary['statuses']}"))
        return {self.OUTPUT: out, "NODES": summary["nodes"], "OK": summary["ok"]}
