"""The renderer's texture footprint filter (issue 10: texture anti-aliasing at grazing incidence).

Known truth: a raster holding a sinusoid of known frequency, whose Gaussian integral over any
covariance is analytic (its amplitude times exp(−2π² kᵀ Σ k)), and a random texture whose
integral over the footprint is computed by brute-force quadrature of the unfiltered raster.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from diphorm.core.synthetic._texture import (
    MAX_TAPS,
    MINOR_SLACK,
    PSF_PX,
    TAP_SPACING,
    Texture,
    texture_jacobian,
)


class FlatProfile:
    """A terrain stand-in whose base profile is the y axis: a = x, b = y + z."""

    @staticmethod
    def arc(y):
        return np.asarray(y, dtype=np.float64)

    @staticmethod
    def zb(y):
        return np.zeros_like(np.asarray(y, dtype=np.float64))


def _points(a, b):
    return np.column_stack([a, b, np.zeros_like(a)])


def _sinusoid_texture(k, sigma0=0.14, cell=0.05, size_m=60.0):
    """A Texture whose both rasters hold cos(2π k·(a, b)) already blurred by σ0 (its
    amplitude exp(−2π² σ0² |k|²)), on a grid from (0, 0)."""
    tex = Texture.__new__(Texture)
    tex.terrain = FlatProfile()
    tex.cell, tex.a0, tex.b0, tex.sigma_m = cell, 0.0, 0.0, sigma0
    n = int(size_m / cell) + 1
    b, a = np.mgrid[0:n, 0:n] * cell
    amp = math.exp(-2 * math.pi ** 2 * sigma0 ** 2 * (k @ k))
    phase = 2 * math.pi * (k[0] * a + k[1] * b)
    base = ((amp * np.cos(phase)).astype(np.float32), (amp * np.sin(phase)).astype(np.float32))
    tex.shape = base[0].shape
    tex.levels = tex._pyramid(base)
    return tex


def _grazing_jacobian(across_m, along_m, angle_deg):
    """J = ∂(a, b)/∂(x, y) of a pixel seeing ``across_m`` × ``along_m`` of ground, the long
    side at ``angle_deg`` from the b axis (a plane seen at grazing incidence)."""
    t = math.radians(angle_deg)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    return rot @ np.diag([across_m, along_m])


def _expected_covariance(jac, sigma0):
    """The covariance the plan integrates over where the minor axis is either within σ0 or
    beyond 2 σ0² of variance (no slack there): max(PSF² J Jᵀ, σ0² I), eigen-wise, the minor
    axis at least (3 σ_major / (MAX_TAPS · TAP_SPACING))² (a footprint longer than the taps
    reach takes a coarser level)."""
    C = PSF_PX ** 2 * jac @ jac.T
    lam, vec = np.linalg.eigh(C)
    lam = np.maximum(lam, sigma0 ** 2)
    lam[0] = max(lam[0], lam[1] * (3.0 / (MAX_TAPS * TAP_SPACING)) ** 2)
    return vec @ np.diag(lam) @ vec.T


@pytest.mark.parametrize("across, along, angle", [
    (0.1, 0.1, 0.0),       # finer than the texture's blur: unchanged
    (0.15, 0.6, 0.0),      # grazing, along b (a slope seen from below)
    (0.12, 1.2, 25.0),     # the upper ROI's footprint, turned
    (0.45, 1.2, -40.0),    # both axes beyond the blur (minor > √2 σ0 / PSF: no slack)
    (0.1, 1.7, 70.0),      # very grazing: 7 taps per side
    (0.1, 4.0, 10.0),      # beyond the taps' reach: a coarser level
])
@pytest.mark.parametrize("wavelength_m", [1.5, 3.0])
def test_footprint_filter_is_the_analytic_gaussian_integral(across, along, angle, wavelength_m):
    """The filtered sample of a sinusoid equals its analytic Gaussian integral.

    Tolerance 0.01 of the sinusoid's unit amplitude (≤ 0.004 measured): the bilinear lookup's
    own low-pass (≤ 0.6 % at 1.5 m and a cell of 0.05 m; the coarser levels' cells grow with
    their blur) and the taps' Gaussian approximation (Gauss–Hermite: exact to the fifth
    moment; the sampled Gaussian: variance exact, fourth moment within 1 %)."""
    sigma0 = 0.14
    k = np.array([math.cos(0.7), math.sin(0.7)]) / wavelength_m      # cycles per metre
    tex = _sinusoid_texture(k, sigma0)
    jac = _grazing_jacobian(across, along, angle)
    minor = PSF_PX * min(across, along)
    assert minor <= sigma0 or minor ** 2 >= 2 * sigma0 ** 2, "case in the slack band"
    rng = np.random.default_rng(0)
    a, b = rng.uniform(20, 40, 50), rng.uniform(20, 40, 50)
    fp = tex.footprints(np.repeat(jac[None], len(a), axis=0))
    got_c, got_s = tex.sample(_points(a, b), fp)
    cov = _expected_covariance(jac, sigma0)
    att = math.exp(-2 * math.pi ** 2 * (k @ cov @ k))
    phase = 2 * math.pi * (k[0] * a + k[1] * b)
    np.testing.assert_allclose(got_c, att * np.cos(phase), atol=0.01)
    np.testing.assert_allclose(got_s, att * np.sin(phase), atol=0.01)
    if PSF_PX * max(across, along) <= sigma0:
        assert len(fp.point) == len(a) and not fp.groups
        point_c, _ = tex.sample(_points(a, b))
        np.testing.assert_array_equal(got_c, point_c)      # unchanged, bit for bit


def test_footprint_filter_matches_quadrature_of_a_random_texture():
    """On the generator's own texture (octaves and boulders), the filtered sample equals the
    Gaussian integral of the unfiltered raster over the footprint's extra covariance (a
    61 × 61 quadrature in the footprint's eigenbasis), to 2 % of the texture's std (1.0 %
    measured: the bilinear lookups of the coarser levels and the tap comb), where the point
    sample differs from it by 140 % (aliasing: the footprint is 10× the texture's blur along
    the slope)."""
    tex = Texture(FlatProfile(), (0.0, 0.0), (40.0, 40.0), gsd_m=0.2, seed=3)
    s0 = tex.sigma_m
    jac = _grazing_jacobian(0.2, 2.0, 30.0)
    rng = np.random.default_rng(1)
    a, b = rng.uniform(10, 30, 200), rng.uniform(10, 30, 200)
    fp = tex.footprints(np.repeat(jac[None], len(a), axis=0))
    got = tex.sample(_points(a, b), fp)[0]
    extra = _expected_covariance(jac, s0) - s0 ** 2 * np.eye(2)
    lam, vec = np.linalg.eigh(extra)
    q = np.linspace(-4, 4, 61)
    u, v = np.meshgrid(q, q)
    w = np.exp(-0.5 * (u ** 2 + v ** 2)).ravel()
    w /= w.sum()
    off = np.column_stack([u.ravel(), v.ravel()]) * np.sqrt(np.maximum(lam, 0)) @ vec.T
    ref = np.array([(tex.sample(_points(ai + off[:, 0], bi + off[:, 1]))[0] * w).sum()
                    for ai, bi in zip(a, b)])
    point = tex.sample(_points(a, b))[0]
    scale = float(tex.T1.std())
    err = np.abs(got - ref).max() / scale
    assert err <= 0.02, err
    assert np.abs(point - ref).max() / scale > 10 * err


def test_minor_axis_slack_is_continuous():
    """Between σ0 and MINOR_SLACK·σ0 across the minor axis is left at σ0, then filtered up to
    level 1 continuously: the plan's isotropic variance is monotonic and continuous across the
    band (no seam of blur in the image where the footprint grows)."""
    k = np.array([0.0, 1.0]) / 1.0              # a 1 m wave along b, the minor axis below
    tex = _sinusoid_texture(k, 0.14)
    minors = np.linspace(0.9, 2.2, 130) * 0.14 / PSF_PX
    jac = np.stack([np.diag([3.0, m]) for m in minors])          # major along a
    fp = tex.footprints(jac)
    c, _ = tex.sample(_points(np.full(130, 30.0), np.full(130, 30.0)), fp)
    att = c / math.cos(2 * math.pi * 30.0)
    assert np.all(np.diff(att) <= 1e-6), "the blur across must only grow with the footprint"
    assert np.abs(np.diff(att)).max() < 0.03, "no jump in the blur across"
    at_slack = PSF_PX * minors <= MINOR_SLACK * 0.14
    np.testing.assert_allclose(att[at_slack], att[0], atol=1e-6)


def test_texture_jacobian_of_a_plane_with_an_occlusion_edge():
    """A plane's Jacobian is exact everywhere, also next to a far surface (an occlusion edge,
    where the one-sided difference on the pixel's own side is taken) and next to sky (NaN);
    a pixel with no surface neighbour on an axis gets 0 along it."""
    H, W = 12, 16
    y, x = np.mgrid[0:H, 0:W].astype(np.float64)
    J = np.array([[0.2, 0.05], [0.1, 1.3]])
    ab = np.stack([J[0, 0] * x + J[0, 1] * y, J[1, 0] * x + J[1, 1] * y], axis=-1)
    far = ab.copy()
    far[:, 8:] += 40.0                        # columns 8… are another surface, 40 m away
    far[:, :8] = ab[:, :8]
    far[0, :] = np.nan                        # sky above
    got = texture_jacobian(far)
    np.testing.assert_allclose(got[1:, :], np.broadcast_to(J, (H - 1, W, 2, 2)), atol=1e-5)
    lone = np.full((3, 3, 2), np.nan)
    lone[1, 1] = (5.0, 7.0)
    assert np.all(texture_jacobian(lone)[1, 1] == 0.0)
    with pytest.raises(ValueError, match=r"\(H, W, 2\)"):
        texture_jacobian(np.zeros((4, 4)))


def test_footprints_reject_bad_input():
    tex = _sinusoid_texture(np.array([1.0, 0.0]), 0.14, size_m=5.0)
    with pytest.raises(ValueError, match=r"\(N, 2, 2\)"):
        tex.footprints(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="NaN"):
        tex.footprints(np.full((1, 2, 2), np.nan))
    fp = tex.footprints(np.zeros((2, 2, 2)))
    with pytest.raises(ValueError, match="3 points but footprints of 2 pixels"):
        tex.sample(_points(np.ones(3), np.ones(3)), fp)
