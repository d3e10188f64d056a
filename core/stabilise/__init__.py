"""Stabilisation: the camera motion measured on stable anchors, and its removal (paper §2.2, §3.3).

A fixed camera still turns a little between photos (wind on the mast, the box warming in the
sun, the ground settling): a hundredth of a degree is already tens of millimetres at 350 m.
The motion is measured by correlating nodes on *stable anchors* (bedrock, walls, building
corners — the site's ``stable`` mask), fitted by a model and removed from the landslide's nodes
position by position:

* ``rotation`` (default) — the homography ``K R K⁻¹`` of a camera that only turns (3
  parameters, degrees), exact whatever the depth of the anchors;
* ``homography``, ``similarity``, ``translation`` — for images without a camera matrix.

Large shakes (tens of px) are first found on reduced images (:func:`coarse_motion`) and every
node is then searched around its predicted position. :func:`drift_warnings` watches the series
of motions for a view direction that drifts over days. Pixel convention (DESIGN §3):
undistorted pixels ``(x, y) = (col, row)``, top-left pixel centre (0, 0); ``u`` along +x
(right), ``v`` along +y (down), px.

Example
-------
>>> from diphorm.core.dic import DicParams
>>> from diphorm.core.stabilise import StabiliseParams, correlate_stabilised, stabilise_pair
>>> motion = stabilise_pair(ref, later, camera, stable, StabiliseParams())  # doctest: +SKIP
>>> motion.params, motion.residual_rms_px                                  # doctest: +SKIP
>>> nodes = correlate_stabilised(ref, later, motion, DicParams(), aoi)     # doctest: +SKIP
"""

from ._coarse import coarse_motion, reduction_factor, stabilised_image, warp_exact
from ._drift import DriftLimits, drift_warnings
from ._models import (
    MODELS,
    CameraMotion,
    describe_motion,
    estimate_motion,
    estimate_translation,
    homography_apply,
    remove_motion,
)
from ._pair import StabiliseParams, correlate_stabilised, motion_gradient, stabilise_pair
from ._series import (
    MotionRecord,
    SeriesResult,
    photo_time_utc,
    plot_motion_series,
    stabilise_series,
    stabilised_match_files,
    write_motion_table,
)

__all__ = [
    "MODELS",
    "MotionRecord",
    "CameraMotion",
    "DriftLimits",
    "SeriesResult",
    "StabiliseParams",
    "coarse_motion",
    "correlate_stabilised",
    "describe_motion",
    "drift_warnings",
    "estimate_motion",
    "estimate_translation",
    "homography_apply",
    "motion_gradient",
    "photo_time_utc",
    "plot_motion_series",
    "reduction_factor",
    "remove_motion",
    "stabilise_pair",
    "stabilise_series",
    "stabilised_image",
    "stabilised_match_files",
    "warp_exact",
    "write_motion_table",
]
