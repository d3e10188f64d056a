"""Ground-fixed texture: multi-scale rock/debris/soil patterns attached to material points.

The texture is a function of the *material* point ``X0`` (its position at t0), through texture
coordinates ``(a, b) = (x0, S(y0) + z0 − zb(y0))``: ``a`` across the slope and ``b`` the arc
length along the base profile plus the height above it, so that the steep scarp and the
vertical faces of the wall and the building are not smeared. Two band-limited rasters are kept
on a regular (a, b) grid with a cell of about half the median ground sample distance, blurred
to about 0.7 of the median pixel footprint (so the images are hardly aliased):

* ``T1``: octaves of smooth noise (0.2–20 m) plus boulders with a lit top and a dark lower rim,
* ``T2``: an independent octave texture (soil grain, the second state of the vegetation, snow).

Sampling is bilinear with exact float64 weights (``cv2.remap`` would quantise them to 1/32).
"""

from __future__ import annotations

import math

import numpy as np

from ._terrain import MATERIALS, bilinear, fractal_noise

__all__ = ["Texture", "ALBEDO"]

#: Linear RGB albedo of each material.
ALBEDO = np.zeros((9, 3), dtype=np.float64)
for _name, _rgb in {
    "soil": (0.36, 0.33, 0.24), "debris": (0.52, 0.49, 0.45), "bedrock": (0.58, 0.57, 0.55),
    "vegetation": (0.13, 0.20, 0.08), "concrete": (0.74, 0.73, 0.70),
    "gravel": (0.60, 0.58, 0.54), "scar": (0.70, 0.63, 0.52), "water": (0.16, 0.22, 0.24),
}.items():
    ALBEDO[MATERIALS[_name]] = _rgb

#: Contrast of T1 and T2 per material (luminance = 1 + c1·T1 + c2·T2).
CONTRAST = np.zeros((9, 2), dtype=np.float64)
for _name, _c in {
    "soil": (0.12, 0.30), "debris": (0.50, 0.12), "bedrock": (0.55, 0.18),
    "vegetation": (0.0, 0.0), "concrete": (0.04, 0.05), "gravel": (0.35, 0.15),
    "scar": (0.45, 0.15), "water": (0.03, 0.05),
}.items():
    CONTRAST[MATERIALS[_name]] = _c


class Texture:
    """The two texture rasters on the (a, b) grid.

    Parameters
    ----------
    terrain : Terrain
    ab_min, ab_max : (2,) float
        Extent of the grid (metres of a and b).
    gsd_m : float
        Median ground sample distance of the photos, metres (sets the cell and the blur).
    seed : int
    max_cells : int
        Upper bound of the grid size (the cell grows if needed).
    """

    def __init__(self, terrain, ab_min, ab_max, gsd_m: float, seed: int,
                 max_cells: int = 40_000_000) -> None:
        import cv2

        self.terrain = terrain
        span = np.asarray(ab_max, float) - np.asarray(ab_min, float)
        cell = max(gsd_m / 2.0, math.sqrt(span[0] * span[1] / max_cells))
        self.cell = cell
        self.a0, self.b0 = float(ab_min[0]), float(ab_min[1])
        na = int(math.ceil(span[0] / cell)) + 2
        nb = int(math.ceil(span[1] / cell)) + 2
        rng = np.random.default_rng([seed, 2])
        scales = [s for s in (20.0, 7.0, 2.5, 1.0, 0.45, 0.2) if s >= 1.3 * gsd_m]
        weights = [0.6 * (s / 20.0) ** 0.35 for s in scales]
        t1 = fractal_noise(rng, (nb, na), cell, scales, weights)
        t1 /= max(float(t1.std()), 1e-6)
        self._boulders(t1, rng, gsd_m)
        t2 = fractal_noise(rng, (nb, na), cell, scales[-4:] or scales, None)
        t2 /= max(float(t2.std()), 1e-6)
        sigma = max(0.5, 0.7 * gsd_m / cell)  # ≈ 0.7 px: little energy left at Nyquist
        self.T1 = cv2.GaussianBlur(t1, (0, 0), sigma)
        self.T2 = cv2.GaussianBlur(t2, (0, 0), sigma)
        self.shape = (nb, na)

    def _boulders(self, t1: np.ndarray, rng, gsd_m: float) -> None:
        import cv2

        nb, na = t1.shape
        area = nb * na * self.cell ** 2
        count = int(area / 9.0)
        r_min = max(0.25, 0.8 * gsd_m)
        radii = r_min * (1.0 - rng.random(count)) ** (-1.0 / 1.6)
        radii = np.minimum(radii, 3.0)
        ca = rng.random(count) * na
        cb = rng.random(count) * nb
        ang = rng.random(count) * 180.0
        ecc = 0.55 + 0.45 * rng.random(count)
        lit = 0.6 + 1.2 * rng.random(count)
        shift = 4  # fixed-point bits for sub-cell centres
        for k in range(count):
            r = radii[k] / self.cell
            ax = (int(r * (1 << shift)), int(r * ecc[k] * (1 << shift)))
            c = (int(ca[k] * (1 << shift)), int(cb[k] * (1 << shift)))
            c_sh = (c[0], int((cb[k] - 0.35 * r) * (1 << shift)))  # dark rim, downslope
            cv2.ellipse(t1, c_sh, ax, ang[k], 0, 360, -1.6, -1, cv2.LINE_AA, shift)
            cv2.ellipse(t1, c, ax, ang[k], 0, 360, float(lit[k]), -1, cv2.LINE_AA, shift)

    # ------------------------------------------------------------------ lookup
    def coords(self, X0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Material points (N, 3) local → texture coordinates (a, b), metres."""
        t = self.terrain
        return X0[:, 0], t.arc(X0[:, 1]) + X0[:, 2] - t.zb(X0[:, 1])

    def sample(self, X0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """T1 and T2 at material points (N, 3)."""
        a, b = self.coords(X0)
        return (bilinear(self.T1, self.a0, self.b0, self.cell, a, b),
                bilinear(self.T2, self.a0, self.b0, self.cell, a, b))
