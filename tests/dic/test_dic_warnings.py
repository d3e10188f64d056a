"""Numerical trouble becomes a node status, never a RuntimeWarning printed to the user.

(pyproject's pytest ``filterwarnings`` already turns every warning raised from a ``diphorm``
module into an error; these tests also check it explicitly, whatever the configuration.)
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._synthetic import fractal_texture


@pytest.fixture(scope="module")
def unrelated():
    a = fractal_texture((240, 240), beta=1.0, seed=11).astype(np.float32)
    b = fractal_texture((240, 240), beta=1.5, seed=12).astype(np.float32)
    # A saturated (flat) block in the later image: Δg = 0 there, the IC-GN gain is 0/0.
    b[60:180, 60:180] = 255.0
    return a, b


@pytest.mark.parametrize("kw", [{}, {"coarse_levels": 0}, {"refine": "parabola"},
                                {"shape": "affine"}, {"median_threshold": 2.0}])
def test_unrelated_images_give_statuses_not_warnings(unrelated, kw):
    a, b = unrelated
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = match_grid(a, b, DicParams(patch=31, spacing=30, search=8, **kw))
    # Unrelated texture cannot reach NCC 0.7: every measured node is low_ncc or edge.
    c = r.counts()
    assert c["ok"] + c["percentile"] + c.get("outlier", 0) <= 0.05 * len(r)
    bad = ~r.ok
    assert np.all(np.isin(r.status[bad], ["low_ncc", "edge", "percentile", "outlier"]))


def test_flat_later_image_on_itself():
    """Reference textured, later image constant: every node fails quietly."""
    a = fractal_texture((160, 160), seed=3).astype(np.float32)
    b = np.full_like(a, 17.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = match_grid(a, b, DicParams(patch=31, spacing=30, search=6))
    assert r.ok.sum() == 0


def test_depth_map_rays_of_unmeasured_nodes_are_quiet():
    """``diphorm project`` hands non-finite end points of unmeasured nodes to the depth map."""
    from diphorm.core.camera import Camera
    from diphorm.core.surface._depthmap import DepthMap

    cam = Camera(K=np.array([[500.0, 0, 50], [0, 500.0, 40], [0, 0, 1]]), dist=np.zeros(5),
                 R=np.eye(3), t=np.zeros(3), width=100, height=80)
    depth = np.full((80, 100), 10.0, np.float32)
    dm = DepthMap(camera=cam, depth=depth, normal=np.zeros((80, 100, 3), np.float32),
                  range_m=depth, theta_deg=np.zeros_like(depth), gsd_m=np.zeros_like(depth),
                  valid=np.zeros(depth.shape, np.uint8))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        xyz = dm.sample_xyz(np.array([20.0, np.inf]), np.array([30.0, np.inf]))
    assert np.all(np.isfinite(xyz[0])) and np.all(np.isnan(xyz[1]))
