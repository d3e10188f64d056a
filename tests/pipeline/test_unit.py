"""The unit of work's own steps: the vegetation low-pass, the shading removal and the
per-worker caches."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture
from diphorm.core.pipeline import _unit
from diphorm.core.pipeline._unit import remove_shading, soften_vegetation


def _vegetated_pair():
    """A texture shifted by exactly (0.3, −0.2) px, with 14 bushes whose texture the later
    photo replaces by another (what vegetation does from photo to photo)."""
    ref = fractal_texture((320, 320), seed=1)
    later = fourier_shift(ref, 0.3, -0.2)
    veg = np.zeros((320, 320), np.uint8)
    rng = np.random.default_rng(2)
    for _ in range(14):
        cv2.circle(veg, (int(rng.uniform(0, 320)), int(rng.uniform(0, 320))),
                   int(rng.uniform(6, 14)), 1, -1)
    veg = veg > 0
    later = np.where(veg, fractal_texture((320, 320), seed=9), later)
    return ref.astype(np.float32), later.astype(np.float32), veg


def test_softened_vegetation_no_longer_misleads_the_patches_that_reach_into_it():
    """Nodes outside the bushes whose 40 px patch reaches into them: p90 error 0.066 px as
    they are, 0.009 px with the bushes low-passed (σ = 8 px); the test asks for a 4× cut and
    every node within 0.1 px. Pixels outside the mask are untouched."""
    ref, later, veg = _vegetated_pair()
    p = DicParams(patch=40, spacing=20, search=4, percentile=100.0)
    p90 = {}
    for sigma in (0.0, 8.0):
        a, b = ((ref, later) if sigma == 0 else
                (soften_vegetation(ref, veg, sigma), soften_vegetation(later, veg, sigma)))
        r = match_grid(a, b, p, mask=~veg)
        ok = r.status == "ok"
        err = np.hypot(r.u[ok] - 0.3, r.v[ok] + 0.2)
        p90[sigma] = float(np.percentile(err, 90))
        if sigma:
            assert err.max() < 0.1
    assert p90[8.0] < 0.25 * p90[0.0]
    soft = soften_vegetation(ref, veg, 8.0)
    assert np.array_equal(soft[~veg], ref[~veg]) and not np.array_equal(soft[veg], ref[veg])


def _smooth_field(seed: int, shape=(320, 320), sigma_px: float = 20.0) -> np.ndarray:
    """A smooth random field of unit standard deviation (shading over the relief)."""
    n = np.random.default_rng(seed).standard_normal(shape).astype(np.float32)
    f = cv2.GaussianBlur(n, (0, 0), sigma_px)
    return f / f.std()


def test_removed_shading_no_longer_moves_the_match():
    """A texture shifted by exactly (0.3, −0.2) px whose shading changed between the photos
    (the sun moved: ±30 % multiplicative and ±0.5 texture-σ additive smooth fields, σ 20 px,
    different in each photo). As they are: p90 error 0.22 px and 105 of 225 nodes below the
    NCC threshold; with the shading removed (σ = 2 px): p90 0.008 px, every node kept. The
    test asks for p90 < 0.02 px and a 10× cut. Without a change of light the removal costs
    nothing (p90 < 0.02 px); a linear gradient is removed exactly away from the border (the
    blur of a plane is the plane), the mean grey level is kept."""
    tex = fractal_texture((320, 320), seed=1).astype(np.float64)
    shaded = [(tex * (1 + 0.3 * _smooth_field(3)) + 0.5 * tex.std() * _smooth_field(4)),
              (fourier_shift(tex, 0.3, -0.2) * (1 + 0.3 * _smooth_field(5))
               + 0.5 * tex.std() * _smooth_field(6))]
    ref, later = (a.astype(np.float32) for a in shaded)
    p = DicParams(patch=40, spacing=20, search=4, percentile=100.0)

    def p90_and_kept(a, b):
        r = match_grid(a, b, p)
        ok = r.status == "ok"
        return float(np.percentile(np.hypot(r.u[ok] - 0.3, r.v[ok] + 0.2), 90)), int(ok.sum())

    raw, kept_raw = p90_and_kept(ref, later)
    fixed, kept = p90_and_kept(remove_shading(ref, 2.0), remove_shading(later, 2.0))
    assert fixed < 0.02 and fixed < 0.1 * raw and kept > kept_raw
    plain = tex.astype(np.float32)
    same, _ = p90_and_kept(remove_shading(plain, 2.0),
                           remove_shading(fourier_shift(tex, 0.3, -0.2).astype(np.float32), 2.0))
    assert same < 0.02
    yy, xx = np.mgrid[0:320, 0:320].astype(np.float32)
    ramp = plain + 0.4 * xx - 0.25 * yy
    out = remove_shading(ramp, 2.0)
    inner = (slice(20, -20), slice(20, -20))
    base = remove_shading(plain, 2.0)
    assert np.abs((out - out.mean())[inner] - (base - base.mean())[inner]).max() < 1e-2
    assert out.dtype == np.float32 and abs(float(out.mean()) - float(ramp.mean())) < 1e-2


def test_a_worker_reads_each_photo_and_mask_once_and_cannot_alter_them(tmp_path, monkeypatch):
    """Pairs of a day share their photos: the second request of a photo or a mask comes from
    the worker's cache (the read counted), the arrays are read-only, a changed file is read
    again, and clear_caches forgets everything."""
    from diphorm.core.camera import Camera

    K = [[300.0, 0, 79.5], [0, 300.0, 59.5], [0, 0, 1]]
    cam = Camera(K=np.array(K), dist=np.zeros(5), R=np.eye(3), t=np.zeros(3), width=160,
                 height=120)
    cam_file = tmp_path / "cam.json"
    cam.save(cam_file)
    photo = tmp_path / "p.png"
    mask = tmp_path / "m.png"
    cv2.imwrite(str(photo), (np.arange(160 * 120) % 251).reshape(120, 160).astype(np.uint8))
    cv2.imwrite(str(mask), np.full((120, 160), 255, np.uint8))
    reads = []
    real = _unit._mask

    def counting(*a, **k):
        reads.append(a[0])
        return real(*a, **k)

    monkeypatch.setattr(_unit, "_mask", counting)
    _unit.clear_caches()
    ck = _unit._file_key(cam_file)
    a = _unit._cached_photo(_unit._file_key(photo), ck, None)
    b = _unit._cached_photo(_unit._file_key(photo), ck, None)
    assert a is b and not a.flags.writeable and a.shape == (120, 160)
    with pytest.raises(ValueError):
        a[0, 0] = 1.0
    m1 = _unit._cached_mask(_unit._file_key(mask), "undistorted", ck, None)
    m2 = _unit._cached_mask(_unit._file_key(mask), "undistorted", ck, None)
    assert m1 is m2 and m1.all() and len(reads) == 1
    cv2.imwrite(str(mask), np.zeros((120, 160), np.uint8))
    m3 = _unit._cached_mask(_unit._file_key(mask), "undistorted", ck, None)
    assert not m3.any() and len(reads) == 2
    _unit.clear_caches()
    assert _unit._cached_photo.cache_info().currsize == 0
