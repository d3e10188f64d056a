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

**Footprint filter** (texture anti-aliasing, issue 10). That blur is right for a pixel of the
median footprint only: where a pixel sees more ground (far, or at grazing incidence, where its
footprint is long along the slope) a point sample of the texture aliases. Every pixel is given
the same image-space Gaussian point-spread function of σ :data:`PSF_PX` = 0.7 px (the texture's
own blur at the median footprint), mapped to the ground by the pixel's Jacobian
``J = ∂(a, b)/∂(x, y)`` (:func:`texture_jacobian`): covariance ``C = PSF_PX² J Jᵀ`` (m²).
Where ``C`` exceeds the stored blur ``σ0² I`` the texture is sampled as its integral over that
Gaussian (:meth:`Texture.footprints`), from a pyramid of the rasters blurred to variances
``σ0² 2^l`` (one level in two subsampled by 2): the footprint's minor axis as a blend of two
levels whose variance is the minor axis's (left at σ0 up to :data:`MINOR_SLACK` σ0), the rest
along the major axis by 3 to 2·:data:`MAX_TAPS` + 1 taps (Gauss–Hermite, or a sampled Gaussian
to ±3 σ). The texture's Gaussian integral is then right to ≲ 1 % of its amplitude
(tests/synthetic/test_texture_footprint.py). Pixels whose footprint is within the stored blur
(``C ≤ σ0² I``) are sampled exactly as before, bit for bit. The filter belongs to the pixel and
the texture to the ground: a moving pixel sees the ground-fixed texture through its fixed
footprint, so the truth is unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from ._terrain import MATERIALS, bilinear, fractal_noise

__all__ = ["Texture", "Footprints", "texture_jacobian", "ALBEDO", "PSF_PX"]

#: σ of every pixel's Gaussian point-spread function, px: the texture's blur at the median
#: pixel footprint (:class:`Texture`), so a pixel of that footprint sees the stored texture.
PSF_PX = 0.7
#: Most taps along a footprint's major axis, per side (2·MAX_TAPS + 1 in all).
MAX_TAPS = 7
#: Largest spacing of the major axis's taps, in σ of the pyramid level they sample.
TAP_SPACING = 2.5
#: The minor axis is filtered beyond MINOR_SLACK·σ0 only (a PSF ≥ 0.56 px across below).
MINOR_SLACK = 1.25
#: Pyramid levels (variance σ0²·2^l, l = 0 … LEVELS − 1: σ up to 16 σ0).
LEVELS = 9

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
        self.sigma_m = sigma * cell
        base = (cv2.GaussianBlur(t1, (0, 0), sigma), cv2.GaussianBlur(t2, (0, 0), sigma))
        del t1, t2
        self.shape = (nb, na)
        self.levels = self._pyramid(base)

    @property
    def T1(self) -> np.ndarray:  # noqa: N802 (the rasters keep their names)
        """The first texture raster (nb, na), blurred by ``sigma_m`` (level 0's)."""
        return self.levels[0][0][0]

    @property
    def T2(self) -> np.ndarray:  # noqa: N802
        """The second texture raster (nb, na) (level 0's)."""
        return self.levels[0][0][1]

    def _pyramid(self, base: tuple) -> list:
        """Levels ``((T1, T2) (rows, cols) float32, cell m)`` of variance ``σ0² 2^l`` from
        level 0's rasters ``base``.

        Level ``l`` is level ``l − 1`` blurred by its own σ (variances add: ``σ0² 2^(l−1)``
        more) and, for even ``l``, subsampled by 2 from the same origin, so that σ stays at
        ≥ 1.4 cells, as at level 0, and the bilinear lookup stays accurate.
        """
        import cv2

        levels = [(base, self.cell)]
        for lev in range(1, LEVELS):
            prev, cell = levels[-1]
            if min(prev[0].shape) < 8:
                break
            sigma_prev = self.sigma_m * 2.0 ** ((lev - 1) / 2.0)
            grids = [cv2.GaussianBlur(g, (0, 0), sigma_prev / cell) for g in prev]
            if lev % 2 == 0:
                grids, cell = [np.ascontiguousarray(g[::2, ::2]) for g in grids], 2.0 * cell
            levels.append((tuple(grids), cell))
        return levels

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

    def sample(self, X0: np.ndarray, footprints: Footprints | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """T1 and T2 (float64) at material points (N, 3), local.

        Without ``footprints``, point samples (bilinear); with them (:meth:`footprints` of the
        N pixels that see the points), each pixel's integral of the texture over its footprint.
        """
        a, b = self.coords(X0)
        if footprints is None:
            return self._point(a, b)
        if footprints.n != len(a):
            raise ValueError(f"Texture.sample: {len(a)} points but footprints of "
                             f"{footprints.n} pixels")
        out = np.empty((len(a), 2))
        p = footprints.point
        out[p, 0], out[p, 1] = self._point(a[p], b[p])
        for lev, pix, start, da, db, w0, w1 in footprints.groups:
            aa, bb = a[pix] + da.astype(np.float64), b[pix] + db.astype(np.float64)
            v = self._lookup(lev, aa, bb) * w0[:, None]
            blend = np.flatnonzero(w1)
            if blend.size:
                v[blend] += self._lookup(lev + 1, aa[blend], bb[blend]) * w1[blend, None]
            out[pix[start]] = np.add.reduceat(v, start, axis=0)
        return out[:, 0], out[:, 1]

    def _point(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """T1 and T2 at (a, b), bilinear (the point sample)."""
        return (bilinear(self.T1, self.a0, self.b0, self.cell, a, b),
                bilinear(self.T2, self.a0, self.b0, self.cell, a, b))

    def _lookup(self, lev: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Both rasters of pyramid level ``lev`` at (a, b): (N, 2) float64, bilinear with
        exact float64 weights and clamped borders (``scipy.ndimage.map_coordinates``, ~3× as
        fast as :func:`._terrain.bilinear`): the filtered taps' lookup."""
        from scipy.ndimage import map_coordinates

        grids, cell = self.levels[min(lev, len(self.levels) - 1)]
        rc = np.stack([(b - self.b0) / cell, (a - self.a0) / cell])
        out = np.empty((len(a), 2))
        for ch in (0, 1):
            out[:, ch] = map_coordinates(grids[ch], rc, order=1, mode="nearest",
                                         output=np.float64)
        return out

    def footprints(self, jac: np.ndarray, psf_px: float = PSF_PX) -> Footprints:
        """The sampling plan of pixels with texture Jacobians ``jac`` (N, 2, 2).

        ``jac[n]`` = ``[[∂a/∂x, ∂a/∂y], [∂b/∂x, ∂b/∂y]]`` of pixel ``n``, metres per pixel
        (zeros: a point sample). The footprint's covariance is ``psf_px² J Jᵀ``; the plan
        integrates the texture over ``max(C, σ0² I)`` (eigen-wise; the texture holds σ0 already).
        """
        jac = np.asarray(jac, dtype=np.float64)
        if jac.ndim != 3 or jac.shape[1:] != (2, 2):
            raise ValueError(f"Texture.footprints: jac must be (N, 2, 2), got {jac.shape}")
        if not np.isfinite(jac).all():
            raise ValueError("Texture.footprints: jac holds NaN or inf (zeros for a point "
                             "sample)")
        n = len(jac)
        C = psf_px ** 2 * np.einsum("nik,njk->nij", jac, jac)
        c00, c01, c11 = C[:, 0, 0], C[:, 0, 1], C[:, 1, 1]
        half = 0.5 * (c00 + c11)
        disc = np.sqrt((0.5 * (c00 - c11)) ** 2 + c01 ** 2)
        lam_major, lam_minor = half + disc, np.maximum(half - disc, 0.0)
        ang = 0.5 * np.arctan2(2.0 * c01, c00 - c11)
        ea, eb = np.cos(ang), np.sin(ang)
        v0 = self.sigma_m ** 2
        top = len(self.levels) - 1
        # the isotropic part: a blend of levels L and L + 1 of variance v (variances mix
        # linearly), v = the minor axis's, at least the texture's own; between σ0 and
        # MINOR_SLACK·σ0 the minor axis is left at σ0, then v climbs linearly to 2 σ0² (so
        # that level 1 is reached continuously): this spares the two-level blend at most
        # pixels of a photo (their minor axis is within 1.25 σ0)
        vt = MINOR_SLACK ** 2 * v0
        v = np.clip(lam_minor, v0, v0 * 2.0 ** top)
        v = np.where(v < 2.0 * v0, v0 + np.maximum(v - vt, 0.0) * v0 / (2.0 * v0 - vt), v)
        # a footprint too long for MAX_TAPS taps at its level takes a coarser level (over-
        # filtered across rather than aliased along: pixels near the horizon)
        v = np.clip(np.maximum(v, lam_major * (3.0 / (MAX_TAPS * TAP_SPACING)) ** 2), None,
                    v0 * 2.0 ** top)
        lev = np.minimum(np.floor(np.log2(v / v0) + 1e-12).astype(np.int64), top)
        frac = np.where(lev < top, v / (v0 * 2.0 ** lev) - 1.0, 0.0)
        frac = np.clip(frac, 0.0, 1.0)
        frac[frac < 1e-9] = 0.0
        # the rest along the major axis, a 1-D Gaussian of variance `rest`: taps at most
        # TAP_SPACING σ of the level they sample apart (the taps' sum of Gaussians then leaks
        # exp(−2π²/TAP_SPACING²) ≤ 4 % at the spacing's frequency, above the Nyquist frequency
        # along the axis); see _taps
        rest = np.maximum(lam_major - v, 0.0)
        s_rest = np.sqrt(rest)
        h_max = TAP_SPACING * self.sigma_m * 2.0 ** (lev / 2.0)
        m = np.where(math.sqrt(3.0) * s_rest <= h_max, 1,
                     np.ceil(3.0 * s_rest / h_max - 1e-9)).astype(np.int64)
        m = np.clip(m, 1, MAX_TAPS)
        m[s_rest < 0.05 * h_max / TAP_SPACING] = 0     # < 0.25 % of the variance: one tap
        point = (lev == 0) & (frac == 0.0) & (m == 0)
        groups = []
        for L in np.unique(lev[~point]):
            sel = np.flatnonzero((lev == L) & ~point)
            taps = 2 * m[sel] + 1
            pix = np.repeat(sel, taps)
            start = np.concatenate([[0], np.cumsum(taps)[:-1]])
            k = np.arange(len(pix)) - np.repeat(start, taps) - np.repeat(m[sel], taps)
            w, off = np.empty(len(pix)), np.empty(len(pix))
            for mm in np.unique(m[sel]):
                at = np.repeat(m[sel] == mm, taps)
                unit, weight = _taps(int(mm))
                w[at], off[at] = weight[k[at] + mm], unit[k[at] + mm] * s_rest[pix[at]]
            f = frac[pix]
            f32 = np.float32                      # offsets ≤ metres: float32 is sub-µm
            groups.append((int(L), pix.astype(np.int32), start, (off * ea[pix]).astype(f32),
                           (off * eb[pix]).astype(f32), (w * (1.0 - f)).astype(f32),
                           (w * f).astype(f32)))
        return Footprints(n=n, point=np.flatnonzero(point), groups=groups,
                          major_m=np.sqrt(lam_major), minor_m=np.sqrt(lam_minor))


def texture_jacobian(ab: np.ndarray) -> np.ndarray:
    """Per pixel, ``∂(a, b)/∂(x, y)`` from the texture coordinates of its neighbours.

    Parameters
    ----------
    ab : (H, W, 2) float
        Texture coordinates (a, b) of each pixel's surface point, metres; NaN where the pixel
        sees no surface. Pixel ``[row, col]`` is at ``(x, y) = (col, row)``.

    Returns
    -------
    (H, W, 2, 2) float32: ``[[∂a/∂x, ∂a/∂y], [∂b/∂x, ∂b/∂y]]``, metres per pixel. Per axis:
    the central difference where both neighbours see a surface and their steps agree within a
    factor 2; else the smaller step (at an occlusion edge the neighbour on the other surface
    jumps); no neighbour with a surface on that axis: 0 (no footprint along it).
    """
    ab = np.asarray(ab, dtype=np.float64)
    if ab.ndim != 3 or ab.shape[2] != 2:
        raise ValueError(f"texture_jacobian: ab must be (H, W, 2), got {ab.shape}")
    jac = np.zeros(ab.shape[:2] + (2, 2), np.float32)
    for col, axis in ((0, 1), (1, 0)):            # ∂/∂x along a row, ∂/∂y along a column
        step = np.diff(ab, axis=axis)
        fwd = np.pad(step, [(0, 1) if i == axis else (0, 0) for i in range(3)],
                     constant_values=np.nan)
        bwd = np.pad(step, [(1, 0) if i == axis else (0, 0) for i in range(3)],
                     constant_values=np.nan)
        nf = np.hypot(fwd[..., 0], fwd[..., 1])
        nb = np.hypot(bwd[..., 0], bwd[..., 1])
        nf[~np.isfinite(nf)] = np.inf
        nb[~np.isfinite(nb)] = np.inf
        lo, hi = np.minimum(nf, nb), np.maximum(nf, nb)
        d = np.where((nf <= nb)[..., None], fwd, bwd)
        central = np.isfinite(hi) & (hi <= 2.0 * lo)
        d[central] = 0.5 * (fwd[central] + bwd[central])
        d[~np.isfinite(lo)] = 0.0
        jac[..., col] = d
    return jac


class Footprints:
    """A texture sampling plan for N pixels (see :meth:`Texture.footprints`).

    ``point``: the pixels within the texture's own blur (one bilinear sample, as without a
    plan). ``groups``: per pyramid level ``L``, the taps of the other pixels that sample it,
    contiguous per pixel: ``(L, pixel index, start of each pixel's taps, Δa, Δb, weight at L,
    weight at L + 1)``. ``major_m``, ``minor_m``: the footprint's σ along its axes, metres.
    """

    def __init__(self, n: int, point: np.ndarray, groups: list, major_m: np.ndarray,
                 minor_m: np.ndarray) -> None:
        self.n, self.point, self.groups = n, point, groups
        self.major_m, self.minor_m = major_m, minor_m

    @property
    def taps(self) -> int:
        """Number of texture lookups of one :meth:`Texture.sample` (blends count twice)."""
        return len(self.point) + sum(len(g[1]) + int(np.count_nonzero(g[6]))
                                     for g in self.groups)


_TAPS: dict = {}


def _taps(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (in σ) and weights of 2m + 1 taps integrating a 1-D unit Gaussian.

    m = 1: the 3-point Gauss–Hermite rule (±√3, weights 1/6, 2/3, 1/6: exact to the fifth
    moment, so the kurtosis of the footprint is the Gaussian's). m ≥ 2: the Gaussian sampled
    every 3/m σ out to ±3 σ, the offsets scaled so that the variance is 1 exactly.
    """
    if m not in _TAPS:
        if m == 0:
            _TAPS[m] = (np.zeros(1), np.ones(1))
        elif m == 1:
            _TAPS[m] = (np.array([-math.sqrt(3.0), 0.0, math.sqrt(3.0)]),
                        np.array([1.0, 4.0, 1.0]) / 6.0)
        else:
            u = 3.0 * np.arange(-m, m + 1, dtype=np.float64) / m
            w = np.exp(-0.5 * u * u)
            w /= w.sum()
            _TAPS[m] = (u / math.sqrt((w * u * u).sum()), w)
    return _TAPS[m]
