"""Assembly of a synthetic site's model (terrain, true camera, scene) from its settings."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ._geometry import PinholeCamera, look_at
from ._terrain import Terrain

__all__ = ["SiteModel", "site_model", "ORIGIN_LATLON"]

#: Latitude, longitude (degrees, WGS 84) of the default origin (296180 E, 5140760 N, UTM 33N),
#: computed once with pyproj (a test checks it): the Boite valley at Perarolo di Cadore.
ORIGIN_LATLON = (46.389677, 12.349050)

# True camera in the local frame: on the opposite valley side, ~350 m from the slope centre.
CAMERA_CENTRE_LOCAL = (150.0, -250.0, 55.0)
CAMERA_TARGET_LOCAL = (156.0, 92.0, 56.0)
CAMERA_ROLL_DEG = 0.4


class SiteModel:
    """Terrain, true camera and scene of one :class:`SiteParams`."""

    def __init__(self, params) -> None:
        from ._render import Scene

        self.params = params
        self.terrain = Terrain(params)
        W, H = params.width, params.height
        f = params.focal_px
        # principal point a little off the image centre, as in a real body
        K = np.array([[f, 0.0, (W - 1) / 2.0 + 0.004 * W], [0.0, f, (H - 1) / 2.0 - 0.003 * H],
                      [0.0, 0.0, 1.0]])
        C = np.array(CAMERA_CENTRE_LOCAL)
        R = look_at(C, CAMERA_TARGET_LOCAL, CAMERA_ROLL_DEG)
        self.camera = PinholeCamera(K=K, dist=np.array(params.dist, dtype=np.float64), R=R, C=C,
                                    width=W, height=H)
        lat, lon = self.latlon()
        gamma = math.degrees(math.atan(math.tan(math.radians(lon - 15.0))
                                       * math.sin(math.radians(lat))))
        self.grid_convergence_deg = gamma
        self.scene = Scene(params, self.terrain, self.camera, (lat, lon), gamma)

    def latlon(self) -> tuple[float, float]:
        """Approximate latitude/longitude of the origin (exact for the default origin)."""
        lat0, lon0 = ORIGIN_LATLON
        dE = self.params.origin[0] - 296180.0
        dN = self.params.origin[1] - 5140760.0
        lat = lat0 + dN / 111_132.0
        lon = lon0 + dE / (111_320.0 * math.cos(math.radians(lat0)))
        return lat, lon

    # ------------------------------------------------------------------ world camera
    def world_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World→camera rotation and camera centre in the site CRS (float64)."""
        M = self.terrain.M
        R_world = self.camera.R @ M.T
        C_world = self.terrain.to_world(self.camera.C[None])[0]
        return R_world, C_world


def site_model(params) -> SiteModel:
    """The (cached) model of ``params``.

    ``SiteParams.extra`` (the generator's optional settings) takes no part in the params'
    equality and hash, so the cache key carries it too: two sites that differ only there (one
    without its collapse, say) must not share a model — they did, and a site generated after
    the other in the same process came out different from a fresh generation.
    """
    extra = tuple(sorted((k, repr(v)) for k, v in params.extra.items()))
    return _site_model(params, extra)


@lru_cache(maxsize=2)
def _site_model(params, extra) -> SiteModel:
    return SiteModel(params)
