"""diphorm:coregisterclouds — point-to-plane ICP of a cloud onto a reference scan (paper §2.1)."""

from __future__ import annotations

import json
import os
from pathlib import Path

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingParameterCrs,
    QgsProcessingParameterFile,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
)

from ..diphorm_qgis.compat import NUMBER_DOUBLE, NUMBER_INTEGER
from .algorithm import DiphormAlgorithm


class CoregisterCloudsAlgorithm(DiphormAlgorithm):
    NAME = "coregisterclouds"
    DISPLAY_NAME = "Co-register point clouds (ICP)"
    GROUP_ID = "setup"
    HELP = (
        "Aligns a point cloud (e.g. a photogrammetric one) on a reference scan by "
        "point-to-plane ICP, the paper's co-registration strategy (a). Both LAS/LAZ files must "
        "be in the same metric CRS. Writes a JSON file with the 4×4 rigid transform "
        "(X_reference = T · X_moving), the RMS point-to-plane distance, the overlap fraction and "
        "the number of iterations. ICP converges from a pose close to the truth.\n\n"
        "Paper §2.1 (co-registration of the surfaces); distances in metres of the common CRS.\n\n"
        "Command line: diphorm icp moving.laz reference.laz --out transform.json"
    )

    MOVING = "MOVING"
    REFERENCE = "REFERENCE"
    CRS = "CRS"
    MAX_DISTANCE = "MAX_DISTANCE"
    MAX_POINTS = "MAX_POINTS"
    OUTPUT = "OUTPUT"

    def initAlgorithm(self, config=None):  # noqa: N802
        filt = "Point clouds (*.las *.laz *.LAS *.LAZ)"
        self.addParameter(QgsProcessingParameterFile(
            self.MOVING, self.tr("Cloud to align (LAS/LAZ)"), fileFilter=filt))
        self.addParameter(QgsProcessingParameterFile(
            self.REFERENCE, self.tr("Reference scan (LAS/LAZ)"), fileFilter=filt))
        self.addParameter(QgsProcessingParameterCrs(
            self.CRS, self.tr("CRS for files without one"), optional=True))
        self.addParameter(QgsProcessingParameterNumber(
            self.MAX_DISTANCE, self.tr("Pair rejection distance (m; empty = adaptive)"),
            NUMBER_DOUBLE, optional=True, minValue=0.0))
        self.addParameter(QgsProcessingParameterNumber(
            self.MAX_POINTS, self.tr("Points used per cloud (random subsample)"),
            NUMBER_INTEGER, 200000, minValue=100))
        self.addParameter(QgsProcessingParameterFileDestination(
            self.OUTPUT, self.tr("Transform (JSON)"), fileFilter="JSON (*.json)"))
        for name, label in (("RMSE_M", "RMSE (m)"), ("OVERLAP", "Overlap fraction"),
                            ("ITERATIONS", "Iterations")):
            self.addOutput(QgsProcessingOutputNumber(name, self.tr(label)))

    def process(self, parameters, context, feedback):
        import numpy as np

        from ..core.errors import SurfaceError
        from ..core.surface import LasSurface, icp_point_to_plane, same_crs

        crs_param = self.parameterAsCrs(parameters, self.CRS, context)
        crs = (crs_param.authid() or crs_param.toWkt()) if crs_param.isValid() else None
        moving = LasSurface(self.parameterAsFile(parameters, self.MOVING, context), crs=crs)
        reference = LasSurface(self.parameterAsFile(parameters, self.REFERENCE, context), crs=crs)
        if not same_crs(moving.crs, reference.crs):
            raise SurfaceError(f"{moving.path} and {reference.path} are in different CRSs: "
                               "reproject one of them first")
        n_max = self.parameterAsInt(parameters, self.MAX_POINTS, context)
        rng = np.random.default_rng(0)

        def subsample(xyz):
            return xyz if len(xyz) <= n_max else xyz[rng.choice(len(xyz), n_max, replace=False)]

        max_d = (self.parameterAsDouble(parameters, self.MAX_DISTANCE, context)
                 if parameters.get(self.MAX_DISTANCE) not in (None, "") else None)
        res = icp_point_to_plane(subsample(moving.read()), subsample(reference.read()),
                                 max_distance_m=max_d or None, max_points=n_max,
                                 **self.core_callbacks(feedback))
        out = self.parameterAsFileOutput(parameters, self.OUTPUT, context)
        doc = dict(res.to_dict(), format="diphorm-icp/1", moving=str(moving.path),
                   reference=str(reference.path), crs=reference.crs,
                   convention="X_reference = T @ [X_moving, 1] (world metres)")
        path = Path(out)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(doc, indent=2))
        os.replace(tmp, path)
        feedback.pushInfo(self.tr(f"RMSE {1000 * res.rmse_m:.1f} mm, overlap "
                                  f"{100 * res.overlap_fraction:.1f} %, {res.iterations} "
                                  "iterations"))
        return {self.OUTPUT: out, "RMSE_M": res.rmse_m, "OVERLAP": res.overlap_fraction,
                "ITERATIONS": res.iterations}
