"""Rendering of the synthetic photos: geometry at time t, radiance, weather, lens, sensor.

Per surface epoch and pixel grid (the photo's distorted pixels, or the undistorted image's), the
ray of every pixel is intersected once with the epoch's material heightfield
(:func:`._geometry.cast_rays`): hit ``X``, unit ray ``r``, normal ``n``. At time ``t`` the
surface is ``{X0 + D(X0, t)}``; locally it is the tangent plane at ``X`` moved by
``d = D(X0, t)``, so the ray meets it at ``Xt = X + (n·d / n·r) r`` and the material point seen
is ``X0 = Xt − d``. ``d`` is evaluated at the material point by a fixed-point iteration
(``d ← D(X0)``, two evaluations); with ``|∇D| ≲ 0.03`` and ``|d| ≤ 1 m`` the error of ``X0``
is below 1 mm (and the tangent-plane step adds curvature·|d|² ≲ 0.5 mm on this terrain).
The pixel then shows the texture, albedo and normal of ``X0`` (ground-fixed), lit by the sun
with cast shadows (a shadow map of the heightfield toward the sun) and the sky.
"""

from __future__ import annotations

import math

import numpy as np

from ._geometry import cast_rays, warm_start
from ._motion import displacement_local
from ._sun import sun_position
from ._terrain import MATERIALS, bilinear, smoothstep
from ._texture import ALBEDO, CONTRAST

__all__ = ["Scene", "Conditions"]

FOG_RGB = np.array([0.80, 0.82, 0.84])
SNOW_RGB = np.array([0.93, 0.94, 0.96])


class Conditions(dict):
    """Weather and disturbances of one photo (a dict with defaults, see :meth:`Scene.render`)."""

    DEFAULTS = dict(weather="clear", fog_m=None, rain=0.0, snow_cover=0.0, obstruction=None,
                    shake=(0.0, 0.0, 0.0), veg_phase=0.0, noise=True, glare=True)

    def __init__(self, **kw):
        d = dict(self.DEFAULTS)
        d.update(kw)
        super().__init__(d)


class Scene:
    """Geometry, texture and camera of a synthetic site, and the renderer of its photos.

    Parameters
    ----------
    params : SiteParams
    terrain : Terrain
    camera : PinholeCamera
        The true camera (local frame).
    latlon : (float, float)
        Site latitude and longitude, degrees (for the sun).
    grid_convergence_deg : float
        Angle from true north to grid north at the site, degrees (sun azimuths are true).
    """

    def __init__(self, params, terrain, camera, latlon, grid_convergence_deg: float) -> None:
        self.params = params
        self.terrain = terrain
        self.camera = camera
        self.latlon = latlon
        self.gamma_deg = grid_convergence_deg
        self._refs: dict = {}
        self._shadow_cache: dict = {}
        self.texture = None
        self.t_collapse = (params.days_since_t0(params.collapse_time)
                           if params.collapse_time is not None else None)

    # ------------------------------------------------------------------ geometry
    def reference(self, epoch: int, distorted: bool) -> dict:
        """Ray hits of every pixel on the material heightfield of ``epoch`` (cached).

        Epoch 1 is epoch 0 lowered inside the collapse bowl only (``h1 ≤ h0``, equal outside
        the bowl's cells), so a ray of epoch 0 that hits outside the bowl hits epoch 1 at the
        same point and only the rays that hit in the bowl are cast again (from their epoch 0
        hit, a safe start since ``h1 ≤ h0``). The undistorted grid starts its rays from the
        ranges of the photo's grid around the same ray (see :meth:`_warm_from_photo`).
        """
        key = (epoch, distorted)
        if key in self._refs:
            return self._refs[key]
        cam, T = self.camera, self.terrain
        if epoch == 1:
            base = self.reference(0, distorted)
            r = base["r"]
            lam, hit = base["lam"].copy(), base["hit"].copy()
            X, n = base["X"].copy(), base["n"].copy()
            redo = np.zeros(hit.size, bool)
            redo[hit] = T.in_scar_cells(X[hit, 0], X[hit, 1])
            idx = np.flatnonzero(redo)
            if idx.size:
                lam_i, hit_i = cast_rays(T, 1, cam.C, r[idx], base["lam"][idx])
                lam[idx], hit[idx] = lam_i, hit_i
                X[idx] = cam.C + lam_i[:, None] * r[idx]
                n[idx] = 0.0
                ok = idx[hit_i]
                n[ok] = T.normal(X[ok, 0], X[ok, 1], 1)
        else:
            xy = cam.pixel_grid()
            r = cam.rays(xy, distorted)
            if distorted:
                lam, hit = cast_rays(T, epoch, cam.C, r, warm_start(T, epoch, cam, distorted))
            else:
                lam, hit = self._cast_from_photo(epoch, r)
            X = cam.C + lam[:, None] * r
            n = np.zeros_like(X)
            n[hit] = T.normal(X[hit, 0], X[hit, 1], epoch)
        self._refs[key] = dict(r=r, lam=lam, hit=hit, X=X, n=n, epoch=epoch,
                               distorted=distorted)
        return self._refs[key]

    def _cast_from_photo(self, epoch: int, rays: np.ndarray):
        """Hits of ``rays`` (the undistorted grid's) from the photo grid's ray casting.

        Each ray is projected into the photo (with the lens). Where the photo pixels within
        ±2 px all hit the surface within 2 m of range of each other (one continuous surface,
        no occlusion edge), Newton's method on ``z − h(x, y)`` along the exact ray starts from
        the photo's range interpolated there and must converge within 0.5 m of it. Rays whose
        photo neighbourhood is all sky are sky. Every other ray (occlusion edges, outside the
        photo, no convergence) is ray cast in full from a safe start (:func:`warm_start`).

        Returns ``lam, hit`` as :func:`._geometry.cast_rays`.
        """
        import cv2
        from scipy.ndimage import maximum_filter, minimum_filter

        cam, T = self.camera, self.terrain
        ph = self.reference(epoch, True)
        H, W = cam.height, cam.width
        lam_ph = np.where(ph["hit"], ph["lam"], np.inf).reshape(H, W)
        lo = minimum_filter(lam_ph, size=5, mode="nearest")
        hi = maximum_filter(lam_ph, size=5, mode="nearest")
        dirs = rays @ cam.R.T
        with np.errstate(divide="ignore", invalid="ignore"):
            q = dirs / dirs[:, 2:3]
        uv, _ = cv2.projectPoints(q.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), cam.K,
                                  cam.dist)
        uv = uv.reshape(-1, 2)
        inside = (dirs[:, 2] > 0) & (uv[:, 0] >= 0) & (uv[:, 0] <= W - 1)
        inside &= (uv[:, 1] >= 0) & (uv[:, 1] <= H - 1)
        idx = np.flatnonzero(inside)
        j = np.rint(uv[idx, 0]).astype(np.int64)
        i = np.rint(uv[idx, 1]).astype(np.int64)
        lo_i, hi_i = lo[i, j], hi[i, j]
        sky = np.zeros(len(rays), bool)
        sky[idx[np.isinf(lo_i)]] = True          # the photo sees only sky around it
        smooth = np.isfinite(hi_i)
        smooth[smooth] = hi_i[smooth] - lo_i[smooth] < 2.0
        idx, lo_i, hi_i = idx[smooth], lo_i[smooth], hi_i[smooth]
        lam_f = np.where(np.isfinite(lam_ph), lam_ph, 0.0)
        li = est = bilinear(lam_f, 0.0, 0.0, 1.0, uv[idx, 0], uv[idx, 1])
        o, d = cam.C, rays[idx]
        for _ in range(6):
            p = o + li[:, None] * d
            h, hx, hy = T.height(p[:, 0], p[:, 1], epoch, gradient=True)
            dg = d[:, 2] - hx * d[:, 0] - hy * d[:, 1]
            with np.errstate(divide="ignore", invalid="ignore"):
                delta = np.where(np.abs(dg) > 1e-6, -(p[:, 2] - h) / dg, 0.0)
            li = li + np.clip(delta, -2.0, 2.0)
        p = o + li[:, None] * d
        g = p[:, 2] - T.height(p[:, 0], p[:, 1], epoch)
        good = (np.abs(g) < 1e-6) & (np.abs(li - est) < 0.5)
        lam = np.full(len(rays), np.nan)
        hit = np.zeros(len(rays), bool)
        lam[idx[good]] = li[good]
        hit[idx[good]] = True
        rest = np.flatnonzero(~hit & ~sky)
        if rest.size:
            lam0 = warm_start(T, epoch, cam, False)[rest]
            lam[rest], hit[rest] = cast_rays(T, epoch, cam.C, rays[rest], lam0)
        return lam, hit

    def epoch_at(self, t_days: float) -> int:
        return 1 if (self.t_collapse is not None and t_days >= self.t_collapse) else 0

    def surface_state(self, ref: dict, t_days: float):
        """Material points seen, their positions at ``t`` and ranges, for the hit pixels.

        Only pixels whose surface point is within 2 m of a landslide zone move (``D = 0``
        elsewhere, exactly), so only those are iterated. What does not depend on ``t`` (the
        moving pixels' points, normals, rays and the first evaluation's zone weights) is
        computed once per pixel grid.

        Returns
        -------
        X0 : (M, 3) material (t0) points, local; Xt : (M, 3) positions at t; rng : (M,) metres;
        moving : (M,) bool, the pixels where ``D`` may be non-zero.
        """
        X0m, Xtm, rngm, mv = self.moving_state(ref, t_days)
        X = ref["X"][ref["hit"]]
        X0 = X.copy()
        Xt = X.copy()
        rng = ref["lam"][ref["hit"]].copy()
        if X0m is not None:
            X0[mv], Xt[mv], rng[mv] = X0m, Xtm, rngm
        return X0, Xt, rng, mv

    def moving_state(self, ref: dict, t_days: float):
        """As :meth:`surface_state`, for the moving pixels only: ``(X0[mv], Xt[mv], rng[mv],
        mv)``, or ``(None, None, None, mv)`` when nothing moves at ``t_days``."""
        from ._motion import apply_basis, motion_basis, support_mask

        hit = ref["hit"]
        if "moving" not in ref:
            Xh = ref["X"][hit]
            mv = support_mask(Xh[:, 0], Xh[:, 1], 2.0)
            ref["moving"] = mv
            Xm = Xh[mv]
            n, r = ref["n"][hit][mv], ref["r"][hit][mv]
            nr = np.einsum("ij,ij->i", n, r)
            ref["mv_state"] = dict(X=Xm, n=n, r=r, nr=np.where(np.abs(nr) < 1e-3, -1e-3, nr),
                                   lam=ref["lam"][hit][mv],
                                   basis=motion_basis(self.terrain, Xm[:, 0], Xm[:, 1]))
        mv = ref["moving"]
        if t_days <= 0 or not mv.any():
            return None, None, None, mv
        ms = ref["mv_state"]
        Xm, n, r, nr = ms["X"], ms["n"], ms["r"], ms["nr"]
        T, tc = self.terrain, self.t_collapse
        d = apply_basis(ms["basis"], t_days, tc)
        # two evaluations of D: at X, then at the material point found with it (the error
        # of the second is |∇D|²·|d| ≲ 1 mm for |d| ≤ 1 m; see the module docstring)
        dl = np.einsum("ij,ij->i", n, d) / nr
        X0m = Xm + dl[:, None] * r - d
        d = displacement_local(T, X0m[:, 0], X0m[:, 1], t_days, tc)
        dl = np.einsum("ij,ij->i", n, d) / nr
        Xtm = Xm + dl[:, None] * r
        return Xtm - d, Xtm, ms["lam"] + dl, mv

    # ------------------------------------------------------------------ texture
    def ensure_texture(self) -> None:
        """Build the texture rasters over the region the photos see (both epochs)."""
        from ._texture import Texture

        if self.texture is not None:
            return
        a, b, gsd = [], [], []
        for epoch in (0, 1):
            ref = self.reference(epoch, True)
            X = ref["X"][ref["hit"]]
            tex = Texture.__new__(Texture)
            tex.terrain = self.terrain
            aa, bb = Texture.coords(tex, X)
            a.append(aa)
            b.append(bb)
            gsd.append(ref["lam"][ref["hit"]] / self.camera.K[0, 0])
        a = np.concatenate(a)
        b = np.concatenate(b)
        gsd_m = float(np.median(np.concatenate(gsd)))
        self.gsd_median_m = gsd_m
        m = 4.0
        self.texture = Texture(self.terrain, (a.min() - m, b.min() - m),
                               (a.max() + m, b.max() + m), gsd_m, self.params.seed)

    # ------------------------------------------------------------------ light
    def sun(self, t_utc) -> tuple[float, float, np.ndarray]:
        """Sun azimuth (true, deg), elevation (deg) and unit direction to the sun (local)."""
        az, el = sun_position(t_utc, *self.latlon)
        azg = math.radians(az - self.gamma_deg)
        e = math.radians(el)
        s_world = np.array([math.sin(azg) * math.cos(e), math.cos(azg) * math.cos(e), math.sin(e)])
        return az, el, self.terrain.M.T @ s_world

    def shadow_grid(self, epoch: int) -> tuple:
        """Origin and shape of the shadow-map grid of ``epoch`` (2.5 m over what the photos
        see, with a 10 m margin): ``(x0, y0, step, xs, ys)``."""
        key = ("shadow_grid", epoch)
        if key not in self._refs:
            ref = self.reference(epoch, True)
            X = ref["X"][ref["hit"]]
            step = 2.5
            x0, y0 = X[:, 0].min() - 10, X[:, 1].min() - 10
            xs = np.arange(x0, X[:, 0].max() + 10, step)
            ys = np.arange(y0, X[:, 1].max() + 10, step)
            self._refs[key] = (float(x0), float(y0), step, xs, ys)
        return self._refs[key]

    def shadow_map(self, epoch: int, s_local: np.ndarray) -> tuple:
        """Cast-shadow fraction (0 lit … 1 shadowed) on a 2.5 m grid, for sun direction s
        (local frame, unit vector).

        Maps are cached per 1.5° of azimuth and 1° of elevation, and each is computed for the
        centre of its bin, not for the sun of the first photo that asked: otherwise a photo's
        shadows depended on which photos its process had rendered before (with several
        workers the generated site changed from one generation to the next).
        """
        el = math.degrees(math.asin(max(min(s_local[2], 1.0), -1.0)))
        az = math.degrees(math.atan2(s_local[0], s_local[1]))
        key = (epoch, round(az / 1.5), round(el / 1.0))
        if key in self._shadow_cache:
            return self._shadow_cache[key]
        az_c, el_c = math.radians(key[1] * 1.5), math.radians(key[2] * 1.0)
        s_local = np.array([math.sin(az_c) * math.cos(el_c), math.cos(az_c) * math.cos(el_c),
                            math.sin(el_c)])
        T = self.terrain
        x0, y0, step, xs, ys = self.shadow_grid(epoch)
        GX, GY = np.meshgrid(xs, ys)
        gx, gy = GX.ravel(), GY.ravel()
        gz = T.height(gx, gy, epoch) + 0.6
        shadow = np.zeros(gx.size, dtype=bool)
        if s_local[2] <= 0.005:
            shadow[:] = True
        else:
            horiz = math.hypot(s_local[0], s_local[1])
            ux, uy = s_local[0] / horiz, s_local[1] / horiz
            rise = s_local[2] / horiz
            zmax = float(T.grid(epoch).max())
            active = np.arange(gx.size)
            for k in range(1, 200):
                dist = k * step
                px = gx[active] + ux * dist
                py = gy[active] + uy * dist
                pz = gz[active] + rise * dist
                inside = T.inside(px, py)
                blocked = inside & (T.height(px, py, epoch) > pz)
                shadow[active[blocked]] = True
                keep = ~blocked & inside & (pz < zmax)
                active = active[keep]
                if active.size == 0:
                    break
        grid = shadow.reshape(GX.shape).astype(np.float32)
        out = (grid, float(x0), float(y0), step)
        self._shadow_cache[key] = out
        return out

    def prepare(self, ref: dict) -> None:
        """Compute what every photo of pixel grid ``ref`` shares (before forking workers)."""
        self.ensure_texture()
        self._static_surface(ref)

    def _static_surface(self, ref: dict) -> dict:
        """Per pixel grid, the surface terms of every hit pixel at rest (float32, cached):
        texture, albedo, contrasts, vegetation, the concrete pattern, normals, the sky term of
        the ambient light and the shadow-map coordinates of the points."""
        if "static" in ref:
            return ref["static"]
        epoch, hit = ref["epoch"], ref["hit"]
        Xs = ref["X"][hit]
        st = self._surface_terms(Xs, epoch)
        st["veg_idx"] = np.flatnonzero(st["veg"] > 0)
        x0, y0, step, _, _ = self.shadow_grid(epoch)
        H, W = self.camera.height, self.camera.width
        mx = np.full(H * W, -1.0, np.float32)
        my = np.full(H * W, -1.0, np.float32)
        mx[hit] = (Xs[:, 0] - x0) / step
        my[hit] = (Xs[:, 1] - y0) / step
        st["shadow_maps"] = (mx, my)
        st["hit_idx"] = np.flatnonzero(hit)
        ref["static"] = st
        return st

    def _surface_terms(self, X0: np.ndarray, epoch: int) -> dict:
        """Surface terms (float32) of material points ``X0`` (N, 3): see _static_surface."""
        T = self.terrain
        t1, t2 = self.texture.sample(X0)
        props = self.surface_props(X0, epoch)
        n = T.normal(X0[:, 0], X0[:, 1], epoch)
        f32 = np.float32
        c1, c2, veg, conc = props[:, 3], props[:, 4], props[:, 5], props[:, 6]
        concf = np.ones(len(X0))
        cm = conc > 0
        if cm.any():
            concf[cm] = 1.0 - conc[cm] + conc[cm] * self._concrete_pattern(X0[cm])
        # luminance factor without the vegetation term, and the vegetation weight
        lum_nv = (1.0 + c1 * t1 + c2 * t2) * (1 - veg)
        return dict(t1=t1.astype(f32), t2=t2.astype(f32), rgb0=props[:, :3].astype(f32),
                    veg=veg.astype(f32), concf=concf.astype(f32), lum_nv=lum_nv.astype(f32),
                    n=n.astype(f32), amb=(0.55 + 0.45 * n[:, 2]).astype(f32))

    @staticmethod
    def _lum(st: dict, ph: float, idx=None) -> np.ndarray:
        """Luminance factor of the albedo (vegetation state ``ph``), clipped to 0.05–3."""
        if idx is None:
            lum = st["lum_nv"].copy()
            v = st["veg_idx"]
            if v.size:
                lum[v] += (1.0 + 0.55 * (math.cos(ph) * st["t1"][v] + math.sin(ph)
                                         * st["t2"][v])) * st["veg"][v]
        else:
            lum = st["lum_nv"] + (1.0 + 0.55 * (math.cos(ph) * st["t1"]
                                                + math.sin(ph) * st["t2"])) * st["veg"]
        lum *= st["concf"]
        return np.clip(lum, 0.05, 3.0, out=lum)

    def radiance(self, ref: dict, t_days: float, t_utc, cond: Conditions):
        """Linear RGB of every pixel (H·W, 3) before fog, lens effects and the sensor.

        float32 throughout (the photos are 8-bit); the terms of the pixels that do not move
        are computed once per pixel grid, the moving ones at their material point.
        """
        import cv2

        self.ensure_texture()
        epoch = ref["epoch"]
        hit = ref["hit"]
        st = self._static_surface(ref)
        X0m, Xtm, rngm, mv = self.moving_state(ref, t_days)
        ph = cond["veg_phase"]
        lum = self._lum(st, ph)
        rgb0, n, amb = st["rgb0"], st["n"], st["amb"]
        mx, my = st["shadow_maps"]
        moved = X0m is not None
        if moved:
            sm = self._surface_terms(X0m, epoch)
            lum[mv] = self._lum(sm, ph, idx=True)
            rgb0, n, amb = rgb0.copy(), n.copy(), amb.copy()
            rgb0[mv], n[mv], amb[mv] = sm["rgb0"], sm["n"], sm["amb"]
        albedo = rgb0 * lum[:, None]
        snow = cond["snow_cover"]
        if snow > 0:
            t2 = st["t2"]
            veg = st["veg"]
            if moved:
                t2, veg = t2.copy(), veg.copy()
                t2[mv], veg[mv] = sm["t2"], sm["veg"]
            slope = np.degrees(np.arccos(np.clip(n[:, 2], -1, 1)))
            patch = smoothstep(-0.6, 0.6, t2 * 0.5 + (snow - 0.5) * 3.0)
            cover = (snow * smoothstep(55.0, 30.0, slope) * (1.0 - 0.4 * veg) * patch).astype(
                np.float32)
            snow_rgb = SNOW_RGB.astype(np.float32) * (1.0 + 0.04 * t2)[:, None]
            albedo = albedo * (1 - cover[:, None]) + snow_rgb * cover[:, None]
        az, el, s = self.sun(t_utc)
        day = float(smoothstep(-3.0, 12.0, el)) ** 2
        weather = cond["weather"]
        direct_k = {"clear": 1.0, "overcast": 0.12, "rain": 0.0, "snow": 0.05,
                    "fog": 0.25}.get(weather, 1.0)
        ambient_k = {"clear": 0.32, "overcast": 0.75, "rain": 0.55, "snow": 0.7,
                     "fog": 0.7}.get(weather, 0.3)
        if cond.get("lighting") == "diffuse":
            direct_k, ambient_k, day = 0.0, 1.0, 1.0
        ndots = np.clip(n @ s.astype(np.float32), 0.0, None)
        if direct_k > 0 and el > 0:
            grid, sx0, sy0, sst = self.shadow_map(epoch, s)
            if moved:
                mx, my = mx.copy(), my.copy()
                pix = st["hit_idx"][mv]
                mx[pix] = (Xtm[:, 0] - sx0) / sst
                my[pix] = (Xtm[:, 1] - sy0) / sst
            H, W = self.camera.height, self.camera.width
            sh = cv2.remap(grid, mx.reshape(H, W), my.reshape(H, W), cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_REPLICATE).reshape(-1)[hit]
        else:
            sh = np.ones(len(lum), np.float32)
        light = ambient_k * amb + np.float32(direct_k * 1.4) * ndots * (1.0 - sh)
        rgb = np.empty((hit.size, 3), np.float32)
        rgb[hit] = albedo * (light * np.float32(day))[:, None]
        rgb[~hit] = self._sky(ref["r"][~hit], s, weather) * max(day, 0.02)
        if "ranges" not in ref:
            ranges = np.full(hit.size, np.inf, np.float32)
            ranges[hit] = ref["lam"][hit]
            ref["ranges"] = ranges
        ranges = ref["ranges"]
        if moved:
            ranges = ranges.copy()
            ranges[st["hit_idx"][mv]] = rngm
        info = dict(sun_az=az, sun_el=el, sun_dir=s, day=day, shadow=sh, ndots=ndots, hit=hit)
        return rgb, ranges, info

    def surface_props(self, X0: np.ndarray, epoch: int) -> np.ndarray:
        """Bilinear surface properties (N, 7) at material points: albedo RGB, c1, c2,
        vegetation fraction, concrete fraction."""
        key = ("props", epoch)
        if key not in self._refs:
            m = self.terrain.mat0 if epoch == 0 else self.terrain.mat1
            table = np.zeros((len(ALBEDO), 7), dtype=np.float32)
            table[:, :3] = ALBEDO
            table[:, 3:5] = CONTRAST
            table[MATERIALS["vegetation"], 5] = 1.0
            table[MATERIALS["concrete"], 6] = 1.0
            self._refs[key] = table[m]            # (ny, nx, 7) float32
        grid = self._refs[key]
        T = self.terrain
        ny, nx, nc = grid.shape
        fx = (X0[:, 0] - T.x0) / T.cell
        fy = (X0[:, 1] - T.y0) / T.cell
        j = np.clip(np.floor(fx).astype(np.int64), 0, nx - 2)
        i = np.clip(np.floor(fy).astype(np.int64), 0, ny - 2)
        tx = np.clip(fx - j, 0.0, 1.0).astype(np.float32)[:, None]
        ty = np.clip(fy - i, 0.0, 1.0).astype(np.float32)[:, None]
        flat = grid.reshape(-1, nc)
        k = i * nx + j
        a = flat[k] + (flat[k + 1] - flat[k]) * tx
        b = flat[k + nx] + (flat[k + nx + 1] - flat[k + nx]) * tx
        return a + (b - a) * ty

    @staticmethod
    def _concrete_pattern(X0: np.ndarray) -> np.ndarray:
        # joints every 2.5 m along x and a dark line every 1.2 m in height: crisp corners for
        # the stabilisation anchors; σ of the lines ≈ 6 cm
        jx = np.abs(((X0[:, 0] + 1.25) % 2.5) - 1.25)
        jz = np.abs(((X0[:, 2] + 0.6) % 1.2) - 0.6)
        return 1.0 - 0.6 * np.exp(-0.5 * (jx / 0.08) ** 2) - 0.35 * np.exp(-0.5 * (jz / 0.06) ** 2)

    def _sky(self, r_local: np.ndarray, s: np.ndarray, weather: str) -> np.ndarray:
        elev = np.clip(r_local[:, 2], -0.2, 1.0)
        top = np.array([0.25, 0.42, 0.80]) if weather == "clear" else np.array([0.62, 0.64, 0.67])
        horizon = np.array([0.75, 0.82, 0.92]) if weather == "clear" else np.array(
            [0.75, 0.76, 0.78])
        k = np.clip(elev * 3.0, 0, 1)[:, None]
        sky = horizon * (1 - k) + top * k
        return sky * 1.6

    # ------------------------------------------------------------------ photo
    def render(self, t_utc, cond: Conditions | None = None, distorted: bool = True,
               seed: int = 0, return_info: bool = False):
        """Render one photo.

        Parameters
        ----------
        t_utc : datetime (aware)
        cond : Conditions
            ``weather`` (clear, overcast, rain, snow, fog), ``fog_m`` (visibility length, m),
            ``rain`` (0–1), ``snow_cover`` (0–1), ``obstruction`` (None or a seed),
            ``shake`` (camera rotation vector, radians, applied to the photo), ``veg_phase``
            (radians), ``noise`` (sensor noise on/off), ``lighting`` (``"diffuse"`` for a
            constant, sun-free light: clean test renders).
        distorted : bool
            Photo pixels (with the lens) or the undistorted image's pixels.

        Returns
        -------
        img : ndarray (H, W, 3) uint8, BGR (OpenCV order)
        info : dict (with ``return_info``): sun, exposure, fractions used by the labels.
        """
        import cv2

        cond = cond or Conditions()
        P, cam = self.params, self.camera
        t_days = P.days_since_t0(t_utc)
        epoch = self.epoch_at(t_days)
        ref = self.reference(epoch, distorted)
        rgb, ranges, info = self.radiance(ref, t_days, t_utc, cond)
        H, W = cam.height, cam.width
        if cond["fog_m"]:
            tau = np.exp(ranges * np.float32(-1.0 / float(cond["fog_m"])))[:, None]
            fog = (FOG_RGB * (max(info["day"], 0.05) * 0.9)).astype(np.float32)
            rgb = rgb * tau + fog * (1 - tau)
        img = rgb.reshape(H, W, 3)
        glare = 0.0
        if cond.get("glare", True) and cond["weather"] == "clear" and info["sun_el"] > -1:
            img, glare = self._glare(img, ref, info)
        info["glare"] = glare
        if cond["rain"] > 0:
            img = self._rain(img, cond["rain"], seed)
        # auto exposure on the median of the scene (every 7th pixel), limited gain
        # (darkness stays dark)
        lum = img.reshape(-1, 3)[::7] @ np.array([0.3, 0.59, 0.11], np.float32)
        med = float(np.median(lum))
        gain = min(0.22 / max(med, 1e-6), 6.0)
        info["exposure_gain"] = gain
        info["scene_median"] = med
        img = img * np.float32(gain)
        if cond["obstruction"] is not None:
            img = self._obstruction(img, int(cond["obstruction"]))
        shake = np.asarray(cond["shake"], dtype=np.float64)
        if distorted and np.any(shake != 0):
            img = self._shake(img, shake)
        out = cv2.pow(np.clip(img, 0, 1).astype(np.float32, copy=False), 1 / 2.2)
        if cond["noise"]:
            rng = np.random.default_rng([P.seed, 3, seed])
            sigma = np.float32((1.2 + 3.0 * min(gain / 6.0, 1.0) ** 2) / 255.0)
            noise = rng.standard_normal(out.shape, dtype=np.float32)
            out = out + noise * (sigma * (0.6 + 0.8 * out))
        img8 = np.clip(out * 255.0 + 0.5, 0, 255).astype(np.uint8)
        bgr = cv2.cvtColor(img8, cv2.COLOR_RGB2BGR)
        return (bgr, info) if return_info else bgr

    def render_grey(self, t_utc, distorted: bool = True, lighting: str = "diffuse",
                    sun_time=None) -> np.ndarray:
        """A clean float32 grey render (no weather, no noise, no shake), for tests.

        ``lighting="diffuse"``: constant sun-free light; ``"sun"``: a clear sky with the sun
        (direct light and cast shadows) at ``sun_time`` (default ``t_utc``), so that the
        ground's motion and the light can be varied separately.
        """
        cond = Conditions(noise=False, glare=False, lighting=lighting)
        t_days = self.params.days_since_t0(t_utc)
        ref = self.reference(self.epoch_at(t_days), distorted)
        rgb, _, _ = self.radiance(ref, t_days, sun_time or t_utc, cond)
        g = rgb @ np.array([0.299, 0.587, 0.114])
        return g.reshape(self.camera.height, self.camera.width).astype(np.float32)

    # ------------------------------------------------------------------ disturbances
    def _glare(self, img, ref, info):
        s = info["sun_dir"]
        H, W = img.shape[:2]
        r = ref["r"]
        # strength from the smallest angle between the sun and a pixel's ray (coarse grid)
        coarse = r.reshape(H, W, 3)[::8, ::8].reshape(-1, 3)
        min_ang = float(np.degrees(np.arccos(np.clip((coarse @ s).max(), -1, 1))))
        strength = float(smoothstep(45.0, 10.0, min_ang)) * float(
            smoothstep(-1.0, 4.0, info["sun_el"]))
        if strength <= 0.02:
            return img, 0.0
        import cv2

        # the veil is smooth: compute it on a 4× coarser grid
        rc = r.reshape(H, W, 3)[::4, ::4]
        ang_c = np.degrees(np.arccos(np.clip(rc @ s, -1, 1))).astype(np.float32)
        veil_c = strength * (1.6 * np.exp(-ang_c / 6.0) + 0.5 * np.exp(-ang_c / 25.0))
        veil = cv2.resize(veil_c, (W, H), interpolation=cv2.INTER_LINEAR)
        ang = cv2.resize(ang_c, (W, H), interpolation=cv2.INTER_LINEAR)
        img = img + veil[..., None] * np.array([1.0, 0.95, 0.85], np.float32)
        # ghosts along the line through the image centre, opposite to the sun's image (smooth
        # discs: computed on the 4× coarser grid too)
        sy, sx = np.unravel_index(np.argmin(ang), ang.shape)
        cx, cy = W / 2.0, H / 2.0
        yy, xx = np.mgrid[0:H:4, 0:W:4].astype(np.float32)
        ghosts = np.zeros(yy.shape + (3,), np.float32)
        for k, rad, a in ((0.6, 0.05, 0.25), (1.1, 0.09, 0.18), (1.6, 0.03, 0.3)):
            gx, gy = cx + (cx - sx) * k, cy + (cy - sy) * k
            rr = np.hypot(xx - np.float32(gx), yy - np.float32(gy)) / np.float32(rad * W)
            ghosts += (strength * a * np.exp(-rr ** 4))[..., None] * np.array(
                [0.7, 0.9, 1.0], np.float32)
        img = img + cv2.resize(ghosts, (W, H), interpolation=cv2.INTER_LINEAR)
        return img, strength

    @staticmethod
    def _rain(img, intensity, seed):
        import cv2

        H, W = img.shape[:2]
        rng = np.random.default_rng([seed, 5])
        streaks = np.zeros((H, W), np.float32)
        n = int(intensity * W * H / 150)
        x = rng.random(n) * W
        y = rng.random(n) * H
        length = (0.02 + 0.04 * rng.random(n)) * H
        for i in range(n):
            cv2.line(streaks, (int(x[i]), int(y[i])),
                     (int(x[i] + 0.12 * length[i]), int(y[i] + length[i])), 1.0, 1, cv2.LINE_AA)
        streaks = cv2.GaussianBlur(streaks, (0, 0), 0.8)
        blurred = cv2.GaussianBlur(img.astype(np.float32), (0, 0), 1.2 * W / 800)
        out = blurred * (1 - 0.35 * intensity) + 0.35 * intensity * blurred.mean()
        return out + 0.25 * intensity * streaks[..., None]

    @staticmethod
    def _obstruction(img, seed):
        import cv2

        H, W = img.shape[:2]
        rng = np.random.default_rng([seed, 6])
        mask = np.zeros((H, W), np.float32)
        cx, cy = rng.uniform(0.15, 0.85) * W, rng.uniform(0.2, 0.9) * H
        for _ in range(3):
            ax = (int(rng.uniform(0.12, 0.28) * W), int(rng.uniform(0.08, 0.2) * H))
            c = (int(cx + rng.normal(0, 0.05) * W), int(cy + rng.normal(0, 0.05) * H))
            cv2.ellipse(mask, c, ax, rng.uniform(0, 180), 0, 360, 1.0, -1)
        mask = cv2.GaussianBlur(mask, (0, 0), 0.04 * W)[..., None]
        return img * (1 - 0.92 * mask) + 0.92 * mask * np.array([0.05, 0.045, 0.03])

    def _shake(self, img, rotvec):
        """Resample the photo as if the camera had turned by ``rotvec`` (exact for rotation).

        The source position of every pixel is computed exactly on a grid every 8 px; the
        offset from the identity (a smooth field of at most a few px) is interpolated in
        between (error < 1e-3 px).
        """
        import cv2

        cam = self.camera
        H, W = img.shape[:2]
        step = 8
        gx = np.arange(0, W + step, step, dtype=np.float64)
        gy = np.arange(0, H + step, step, dtype=np.float64)
        GX, GY = np.meshgrid(gx, gy)
        grid = np.column_stack([GX.ravel(), GY.ravel()])
        q = cam.normalised_from_distorted(grid)
        rays = np.column_stack([q, np.ones(len(q))])
        Rs = cv2.Rodrigues(np.asarray(rotvec, dtype=np.float64))[0]
        # a pixel of the shaken camera sees ray q (its frame) = Rsᵀ q in the steady frame
        src, _ = cv2.projectPoints((rays @ Rs).reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                                   cam.K, cam.dist)
        off = (src.reshape(-1, 2) - grid).reshape(len(gy), len(gx), 2).astype(np.float32)
        # the offset grid is upsampled bilinearly (OpenCV's 1/32 weights: < 1e-3 px here, the
        # offset changes by < 0.01 px between grid points)
        yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
        cx, cy = xx / np.float32(step), yy / np.float32(step)
        mx = xx + cv2.remap(np.ascontiguousarray(off[..., 0]), cx, cy, cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REPLICATE)
        my = yy + cv2.remap(np.ascontiguousarray(off[..., 1]), cx, cy, cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_REPLICATE)
        return cv2.remap(img.astype(np.float32), mx, my, cv2.INTER_CUBIC,
                         borderMode=cv2.BORDER_REPLICATE)
