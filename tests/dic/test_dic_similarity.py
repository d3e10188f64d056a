"""The gradient-based similarity against plain NCC under a moving shadow (known shift)."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture
from diphorm.core.errors import ConfigError

DX, DY = 0.6, -0.3


@pytest.fixture(scope="module")
def shadowed():
    ref = fractal_texture((240, 320), beta=1.0, seed=21, mean=120, std=30)
    moved = fourier_shift(ref, DX, DY)
    yy, xx = np.mgrid[0:240, 0:320].astype(float)
    # Later photo: the ground moved by (DX, DY); a shadow edge (6 px soft) now crosses it
    # diagonally, the light inside drops to 35 %, and the sky got 10 % brighter.
    light = 1.0 - 0.65 / (1.0 + np.exp(-((xx - 0.5 * yy - 100.0) / 6.0)))
    return ref, moved, np.clip(moved * light * 1.1 + 5.0, 0, 255)


def _run(ref, later, sim):
    r = match_grid(ref, later, DicParams(patch=31, spacing=15, search=6, percentile=100,
                                         similarity=sim))
    err = np.hypot(r.u - DX, r.v - DY)
    near_edge = np.abs(r.x - 0.5 * r.y - 100.0) < 25  # patches the shadow edge crosses
    return r, err, near_edge


def test_gradient_similarity_sees_through_the_shadow(shadowed):
    ref, _, later = shadowed
    rn, en, edge = _run(ref, later, "ncc")
    rg, eg, _ = _run(ref, later, "gradient")
    # NCC loses or biases the patches the shadow edge crosses (we measure 24 of 42 ok, RMS
    # 0.20 px); the gradient similarity keeps them all, with RMS ≈ 0.01 px (bound: a quarter
    # of NCC's and 0.03 px, to leave room for other textures' noise).
    assert (rg.ok & edge).sum() == edge.sum() > (rn.ok & edge).sum()
    rms_n = np.sqrt(np.mean(en[rn.ok & edge] ** 2))
    rms_g = np.sqrt(np.mean(eg[rg.ok & edge] ** 2))
    assert rms_g <= 0.25 * rms_n
    assert rms_g < 0.03


def test_gradient_similarity_on_a_pair_in_the_same_light(shadowed):
    """Without a light change both work; the band-pass costs some precision (we measure
    0.003 px RMS for NCC, 0.005 px for the gradient similarity on this texture)."""
    ref, moved, _ = shadowed
    rn, en, _ = _run(ref, moved, "ncc")
    rg, eg, _ = _run(ref, moved, "gradient")
    assert rn.ok.all() and rg.ok.all()
    assert np.sqrt(np.mean(en ** 2)) < 0.01
    assert np.sqrt(np.mean(eg ** 2)) < 0.015


def test_unknown_similarity():
    with pytest.raises(ConfigError, match="similarity"):
        DicParams(similarity="mutual_information")
