"""Terrain of the synthetic site: a heightfield in a local frame, its materials and epochs.

Local frame
-----------
All modelling happens in a local, right-handed frame (metres): ``x`` across the slope (to the
right when looking up the slope), ``y`` up the slope (horizontal), ``z`` up. The slope toe is at
``y ≈ 0``, the landslide occupies about ``x ∈ [0, 300]``, ``y ∈ [0, 200]``. The world (site CRS)
point of a local point is ``W = origin + M @ L`` with ``M`` a rotation about the vertical
(:meth:`Terrain.to_world`); world coordinates are only formed at the edges (files), so the
numerics stay in small numbers while every file carries real UTM-size coordinates.

Surface epochs
--------------
Epoch 0 is the surface at the first photo; epoch 1 (after the collapse) is epoch 0 minus a
bowl-shaped volume. Both heightfields are in *material* coordinates (positions at the first
photo); the surface at time ``t`` is ``{X0 + D(X0, t)}`` (see :mod:`._motion`).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Terrain", "MATERIALS", "smoothstep", "fractal_noise", "bilinear"]

#: Material classes of the surface (uint8 ids).
MATERIALS = {
    "sky": 0, "soil": 1, "debris": 2, "bedrock": 3, "vegetation": 4, "concrete": 5,
    "gravel": 6, "scar": 7, "water": 8,
}

# Grid of the heightfield (local metres).
X_MIN, X_MAX, Y_MIN, Y_MAX = -160.0, 460.0, -140.0, 320.0
CELL_M = 0.3
LIP_TILES_M = (3.0, 24.0)  # tiles of the local slope bounds used by the ray caster

# Collapse bowl (local metres): centre, semi-axes, depth.
SCAR = {"cx": 150.0, "cy": 112.0, "ax": 22.0, "ay": 13.0, "depth": 5.0}
# Concrete wall along the toe and a building on the valley floor (stabilisation anchors).
WALL = {"x0": 25.0, "x1": 125.0, "y0": -7.5, "y1": -5.5, "h": 3.0}
BUILDING = {"cx": 232.0, "cy": -22.0, "hx": 9.0, "hy": 6.0, "h": 8.0}


def smoothstep(e0: float, e1: float, x):
    """Cubic Hermite step: 0 below ``e0``, 1 above ``e1``."""
    t = np.clip((np.asarray(x, dtype=np.float64) - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def fractal_noise(rng: np.random.Generator, shape, cell_m: float, scales_m, weights=None,
                  dtype=np.float32) -> np.ndarray:
    """Multi-scale smooth noise on a grid: octaves of random grids upsampled (bicubic).

    Parameters
    ----------
    shape : (rows, cols)
    cell_m : float
        Grid spacing, metres.
    scales_m : sequence of float
        Correlation lengths of the octaves, metres.
    weights : sequence of float, optional
        Amplitude of each octave (default 1).

    Returns
    -------
    ndarray (rows, cols), roughly zero-mean, unit-ish amplitude.
    """
    import cv2

    rows, cols = shape
    out = np.zeros(shape, dtype=np.float32)
    weights = weights if weights is not None else [1.0] * len(scales_m)
    for scale, w in zip(scales_m, weights):
        n = max(2.0, scale / cell_m)
        r_small = int(math.ceil(rows / n)) + 3
        c_small = int(math.ceil(cols / n)) + 3
        small = rng.standard_normal((r_small, c_small)).astype(np.float32)
        big = cv2.resize(small, (int(c_small * n), int(r_small * n)), interpolation=cv2.INTER_CUBIC)
        out += np.float32(w) * big[:rows, :cols]
    return out.astype(dtype, copy=False)


def bilinear(grid: np.ndarray, x0: float, y0: float, cell: float, x, y,
             gradient: bool = False):
    """Bilinear interpolation of ``grid[row, col]`` (row along y, col along x) at (x, y).

    ``grid[i, j]`` holds the value at ``(x0 + j·cell, y0 + i·cell)``. Points outside are clamped
    to the border cells. With ``gradient=True`` also returns the exact derivatives of the
    bilinear surface, ``(f, df/dx, df/dy)``.
    """
    ny, nx = grid.shape
    fx = (np.asarray(x, dtype=np.float64) - x0) / cell
    fy = (np.asarray(y, dtype=np.float64) - y0) / cell
    j = np.clip(np.floor(fx).astype(np.int64), 0, nx - 2)
    i = np.clip(np.floor(fy).astype(np.int64), 0, ny - 2)
    tx = np.clip(fx - j, 0.0, 1.0)
    ty = np.clip(fy - i, 0.0, 1.0)
    flat = grid.reshape(-1)
    k = i * nx + j
    g00 = flat[k].astype(np.float64)
    g01 = flat[k + 1].astype(np.float64)
    g10 = flat[k + nx].astype(np.float64)
    g11 = flat[k + nx + 1].astype(np.float64)
    a = g00 + (g01 - g00) * tx
    b = g10 + (g11 - g10) * tx
    f = a + (b - a) * ty
    if not gradient:
        return f
    dfx = ((g01 - g00) * (1 - ty) + (g11 - g10) * ty) / cell
    dfy = (b - a) / cell
    return f, dfx, dfy


class Terrain:
    """Heightfields (epochs 0 and 1), materials and the local↔world frame of a site.

    Parameters
    ----------
    params : SiteParams
    """

    def __init__(self, params) -> None:
        self.params = params
        rng = np.random.default_rng([params.seed, 1])
        self.x0, self.y0, self.cell = X_MIN, Y_MIN, CELL_M
        self.nx = int(round((X_MAX - X_MIN) / CELL_M)) + 1
        self.ny = int(round((Y_MAX - Y_MIN) / CELL_M)) + 1
        xs = self.x0 + self.cell * np.arange(self.nx)
        ys = self.y0 + self.cell * np.arange(self.ny)
        self.xs, self.ys = xs, ys
        self._build_profile()
        X, Y = np.meshgrid(xs, ys)
        h = self.zb(Y)
        h += self._ridges(X, Y)
        noise = fractal_noise(rng, X.shape, self.cell, [40.0, 14.0, 5.0, 1.8, 0.8],
                              [0.45, 0.35, 0.22, 0.10, 0.05])
        h += noise * smoothstep(-30.0, -5.0, Y)  # the valley floor stays flat
        h += self._river(Y)
        h = np.maximum(h, self._wall_building(X, Y, h))
        self.h0 = h.astype(np.float32)
        self.scar_depth = self._scar(X, Y).astype(np.float32)
        self.h1 = (self.h0 - self.scar_depth).astype(np.float32)
        self.mat0 = self._materials(X, Y, rng)
        self.mat1 = self.mat0.copy()
        self.mat1[self.scar_depth > 0.15] = MATERIALS["scar"]
        self._lip = {e: self._lipschitz(g) for e, g in ((0, self.h0), (1, self.h1))}
        self._lipmap = {(e, k): self._lipschitz_map(g, k) for e, g in ((0, self.h0), (1, self.h1))
                        for k in LIP_TILES_M}
        self.scar_volume_m3 = float(self.scar_depth.sum(dtype=np.float64) * self.cell ** 2)
        az = math.radians(params.upslope_azimuth_deg)
        ey = np.array([math.sin(az), math.cos(az)])          # local +y in (E, N)
        ex = np.array([ey[1], -ey[0]])                       # local +x: right of +y
        self.M = np.array([[ex[0], ey[0], 0.0], [ex[1], ey[1], 0.0], [0.0, 0.0, 1.0]])
        self.origin = np.array(params.origin, dtype=np.float64)

    # ------------------------------------------------------------------ shape
    def _build_profile(self) -> None:
        # Slope angle (deg) along y: valley floor, 36° body, 58° scarp, 30°, then a gentle top.
        knots_y = [-200, -15, 5, 95, 104, 124, 133, 165, 182, 400]
        knots_b = [0, 0, 36, 36, 58, 58, 30, 30, 14, 14]
        yy = np.arange(-200.0, 400.0, 0.1)
        beta = np.interp(yy, knots_y, knots_b)
        k = np.ones(41) / 41.0
        beta = np.convolve(np.pad(beta, 20, mode="edge"), k, mode="valid")
        slope = np.tan(np.radians(beta))
        z = np.concatenate([[0.0], np.cumsum(0.5 * (slope[1:] + slope[:-1]) * 0.1)])
        z -= np.interp(0.0, yy, z)
        s = np.concatenate([[0.0], np.cumsum(np.sqrt(1 + (0.5 * (slope[1:] + slope[:-1])) ** 2)
                                             * 0.1)])
        self._py, self._pz, self._ps, self._pbeta = yy, z - 1.0, s - np.interp(0.0, yy, s), beta

    def zb(self, y):
        """Base profile height (local m) at ``y``."""
        return np.interp(y, self._py, self._pz)

    def arc(self, y):
        """Arc length along the base profile from ``y = 0``, metres."""
        return np.interp(y, self._py, self._ps)

    def beta_deg(self, y):
        """Slope angle of the base profile at ``y``, degrees."""
        return np.interp(y, self._py, self._pbeta)

    @staticmethod
    def _ridges(X, Y):
        env = smoothstep(-12.0, 20.0, Y) * (1.0 - 0.6 * smoothstep(190.0, 260.0, Y))
        out = np.zeros_like(X)
        for xc, amp, sig, bend in ((-30.0, 11.0, 22.0, 0.10), (38.0, 5.0, 11.0, -0.05),
                                   (108.0, -4.5, 9.0, 0.04), (188.0, 4.0, 12.0, 0.06),
                                   (262.0, -3.5, 10.0, -0.03), (335.0, 12.0, 24.0, -0.08)):
            xi = xc + bend * Y
            out += amp * np.exp(-0.5 * ((X - xi) / sig) ** 2)
        out *= env
        out += 4.0 * np.exp(-(((X - 150.0) / 75.0) ** 2) - ((Y - 22.0) / 16.0) ** 2)
        return out

    @staticmethod
    def _river(Y):
        return -1.8 * np.exp(-0.5 * ((Y + 43.0) / 4.0) ** 2)

    @staticmethod
    def _box(X, Y, x0, x1, y0, y1, ramp):
        dx = np.minimum(X - x0, x1 - X)
        dy = np.minimum(Y - y0, y1 - Y)
        return np.clip(np.minimum(dx, dy) / ramp + 1.0, 0.0, 1.0)

    def _wall_building(self, X, Y, h):
        w = WALL
        wall = self._box(X, Y, w["x0"], w["x1"], w["y0"], w["y1"], 1.0)
        # the wall stands on the ground in front of it: base = profile height at its front
        base_w = self.zb(np.full(1, w["y0"]))[0]
        top = np.where(wall > 0, base_w + w["h"] * wall, -1e9)
        b = BUILDING
        bld = self._box(X, Y, b["cx"] - b["hx"], b["cx"] + b["hx"], b["cy"] - b["hy"],
                        b["cy"] + b["hy"], 2.0)
        base_b = self.zb(np.full(1, b["cy"]))[0]
        top = np.maximum(top, np.where(bld > 0, base_b + b["h"] * bld, -1e9))
        return top

    @staticmethod
    def _scar(X, Y):
        s = SCAR
        rho2 = ((X - s["cx"]) / s["ax"]) ** 2 + ((Y - s["cy"]) / s["ay"]) ** 2
        return s["depth"] * np.clip(1.0 - rho2, 0.0, None) ** 1.5

    def _materials(self, X, Y, rng) -> np.ndarray:
        from ._motion import landslide_weight

        m = np.full(X.shape, MATERIALS["soil"], dtype=np.uint8)
        veg_noise = fractal_noise(rng, X.shape, self.cell, [25.0, 8.0, 3.0], [1.0, 0.5, 0.25])
        forest = (Y > 175.0) & (veg_noise > -0.2)
        shrubs = (veg_noise > 0.75)
        m[forest | shrubs] = MATERIALS["vegetation"]
        beta = self.beta_deg(Y)
        rock_noise = fractal_noise(rng, X.shape, self.cell, [12.0, 4.0], [1.0, 0.4])
        bedrock = (X < 14.0) | (X > 286.0)
        bedrock &= (Y > -8.0) & (Y < 230.0)
        bedrock |= (beta > 45.0) & (rock_noise > -0.3)
        m[bedrock & ~(forest & (Y > 185))] = MATERIALS["bedrock"]
        slide = landslide_weight(X, Y) > 0.02
        m[slide] = MATERIALS["debris"]
        m[slide & (veg_noise > 1.05)] = MATERIALS["vegetation"]
        m[Y < -10.0] = MATERIALS["gravel"]
        m[np.abs(Y + 43.0) < 4.5] = MATERIALS["water"]
        w, b = WALL, BUILDING
        m[self._box(X, Y, w["x0"], w["x1"], w["y0"], w["y1"], 1.0) > 0] = MATERIALS["concrete"]
        m[self._box(X, Y, b["cx"] - b["hx"], b["cx"] + b["hx"], b["cy"] - b["hy"],
                    b["cy"] + b["hy"], 2.0) > 0] = MATERIALS["concrete"]
        return m

    def _lipschitz(self, h) -> float:
        gx = np.abs(np.diff(h, axis=1)).max() / self.cell
        gy = np.abs(np.diff(h, axis=0)).max() / self.cell
        return float(math.hypot(gx, gy)) * 1.01

    def _lipschitz_map(self, h, tile_m: float) -> np.ndarray:
        """Slope bound per tile of ``tile_m``, dilated to the 8 neighbours (float32)."""
        from scipy.ndimage import maximum_filter

        k = int(round(tile_m / self.cell))
        key = id(h)
        if getattr(self, "_grad_key", None) != key:
            gx = np.abs(np.diff(h, axis=1)) / np.float32(self.cell)
            gy = np.abs(np.diff(h, axis=0)) / np.float32(self.cell)
            self._grad = (np.pad(gx, ((0, 0), (0, 1)), mode="edge"),
                          np.pad(gy, ((0, 1), (0, 0)), mode="edge"))
            self._grad_key = key
        gx, gy = self._grad
        ny, nx = -(-gx.shape[0] // k), -(-gx.shape[1] // k)

        def tile_max(a):
            a = np.pad(a, ((0, ny * k - a.shape[0]), (0, nx * k - a.shape[1])), mode="edge")
            return a.reshape(ny, k, nx, k).max(axis=(1, 3))

        # |∇h| of a bilinear cell ≤ hypot(max |∂x|, max |∂y|) over its edges
        tiles = np.hypot(tile_max(gx), tile_max(gy)).astype(np.float64)
        return (maximum_filter(tiles, size=3, mode="nearest") * 1.01 + 0.01).astype(np.float32)

    def lipschitz_at(self, x, y, epoch: int, tile_m: float) -> np.ndarray:
        """Slope bound valid within ``tile_m`` (in x and y) of each point (x, y)."""
        lm = self._lipmap[(epoch, tile_m)]
        k = int(round(tile_m / self.cell)) * self.cell
        j = np.clip(((np.asarray(x) - self.x0) // k).astype(np.int64), 0, lm.shape[1] - 1)
        i = np.clip(((np.asarray(y) - self.y0) // k).astype(np.int64), 0, lm.shape[0] - 1)
        return lm[i, j]

    # ------------------------------------------------------------------ queries
    def in_scar_cells(self, x, y) -> np.ndarray:
        """True where (x, y) lies in a heightfield cell with a corner lowered by the
        collapse (elsewhere epochs 0 and 1 are the same bilinear surface)."""
        if not hasattr(self, "_scar_cells"):
            s = self.scar_depth > 0
            c = s[:-1, :-1] | s[1:, :-1] | s[:-1, 1:] | s[1:, 1:]
            self._scar_cells = c
        c = self._scar_cells
        j = np.clip(np.floor((np.asarray(x) - self.x0) / self.cell).astype(np.int64), 0,
                    c.shape[1] - 1)
        i = np.clip(np.floor((np.asarray(y) - self.y0) / self.cell).astype(np.int64), 0,
                    c.shape[0] - 1)
        return c[i, j]

    def grid(self, epoch: int) -> np.ndarray:
        return self.h0 if epoch == 0 else self.h1

    def lipschitz(self, epoch: int) -> float:
        """Upper bound of |∇h| of the bilinear heightfield of ``epoch`` (dimensionless)."""
        return self._lip[epoch]

    def height(self, x, y, epoch: int = 0, gradient: bool = False):
        """Height (local m) of the material heightfield of ``epoch`` at local (x, y)."""
        return bilinear(self.grid(epoch), self.x0, self.y0, self.cell, x, y, gradient=gradient)

    def inside(self, x, y):
        return (x >= X_MIN) & (x <= X_MAX) & (y >= Y_MIN) & (y <= Y_MAX)

    def material(self, x, y, epoch: int = 0) -> np.ndarray:
        """Material id (nearest cell) at local (x, y)."""
        m = self.mat0 if epoch == 0 else self.mat1
        j = np.clip(np.rint((np.asarray(x) - self.x0) / self.cell).astype(np.int64), 0,
                    self.nx - 1)
        i = np.clip(np.rint((np.asarray(y) - self.y0) / self.cell).astype(np.int64), 0,
                    self.ny - 1)
        return m[i, j]

    def normal(self, x, y, epoch: int = 0) -> np.ndarray:
        """Unit upward surface normals (N, 3), local frame, of the bilinear heightfield."""
        _, gx, gy = self.height(x, y, epoch, gradient=True)
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    # ------------------------------------------------------------------ frames
    def to_world(self, local) -> np.ndarray:
        """Local points (N, 3) → world (E, N, H) in the site CRS, float64."""
        L = np.asarray(local, dtype=np.float64)
        return L @ self.M.T + self.origin

    def to_local(self, world) -> np.ndarray:
        """World points (N, 3) in the site CRS → local frame."""
        W = np.asarray(world, dtype=np.float64)
        return (W - self.origin) @ self.M

    def rotation_to_world(self) -> np.ndarray:
        """Rotation matrix ``M`` (local → world axes)."""
        return self.M.copy()
