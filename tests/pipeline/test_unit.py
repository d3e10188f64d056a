"""The unit of work's own steps: the vegetation low-pass and the per-worker caches."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture
from diphorm.core.pipeline import _unit
from diphorm.core.pipeline._unit import soften_vegetation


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


def _photo_and_camera(tmp_path):
    from diphorm.core.camera import Camera

    K = [[300.0, 0, 79.5], [0, 300.0, 59.5], [0, 0, 1]]
    cam = Camera(K=np.array(K), dist=np.array([-0.05, 0.01, 0, 0, 0]), R=np.eye(3),
                 t=np.zeros(3), width=160, height=120)
    cam_file = tmp_path / "cam.json"
    cam.save(cam_file)
    photo = tmp_path / "p.png"
    cv2.imwrite(str(photo), fractal_texture((120, 160), seed=3).clip(0, 255).astype(np.uint8))
    veg = tmp_path / "veg.png"
    m = np.zeros((120, 160), np.uint8)
    m[30:60, 40:90] = 255
    cv2.imwrite(str(veg), m)
    return photo, cam_file, veg


def test_a_kept_photo_has_the_same_pixels_and_is_prepared_once(tmp_path, monkeypatch):
    """The prepared photo kept on disk equals the one prepared in memory bit for bit; a new
    worker (caches cleared) reads it instead of preparing it again; a changed photo file is
    another photo; no temporary or lock file is left."""
    photo, cam_file, veg_file = _photo_and_camera(tmp_path)
    ck = _unit._file_key(cam_file)
    veg = (_unit._file_key(veg_file), "undistorted", 8.0)
    folder = tmp_path / "kept"
    calls = []
    real = _unit._prepare_photo
    monkeypatch.setattr(_unit, "_prepare_photo", lambda *a: calls.append(a[0]) or real(*a))
    _unit.clear_caches()
    plain = _unit._cached_photo(_unit._file_key(photo), ck, None, veg)
    kept = _unit._cached_photo(_unit._file_key(photo), ck, None, veg, (str(folder), 3))
    assert np.array_equal(plain, kept) and kept.dtype == plain.dtype == np.float32
    assert not kept.flags.writeable and len(calls) == 2
    files = sorted(p.name for p in folder.iterdir())
    assert files == [_unit.prepared_photo_name(_unit._file_key(photo), ck, veg)]
    _unit.clear_caches()                       # another worker, or the next run
    again = _unit._cached_photo(_unit._file_key(photo), ck, None, veg, (str(folder), 3))
    assert np.array_equal(again, plain) and len(calls) == 2
    # without the vegetation low-pass, or after the photo changed: other pixels, other files
    other = _unit._cached_photo(_unit._file_key(photo), ck, None, None, (str(folder), 3))
    assert not np.array_equal(other, plain) and len(calls) == 3
    cv2.imwrite(str(photo), np.zeros((120, 160), np.uint8))
    os.utime(photo, ns=(1, 1))
    changed = _unit._cached_photo(_unit._file_key(photo), ck, None, veg, (str(folder), 3))
    assert not changed.any() and len(calls) == 4
    assert len(_unit.kept_photo_files(folder)) == 3
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]
    _unit.clear_caches()


def test_kept_photos_are_pruned_to_the_newest_and_skip_files_being_written(tmp_path):
    folder = tmp_path / "kept"
    folder.mkdir()
    for i in range(5):
        np.save(folder / f"p{i}.npy", np.zeros(2))
        os.utime(folder / f"p{i}.npy", ns=(i * 10**9, i * 10**9))
    writing = folder / ".p9.tmp123.npy"        # another worker's file being written
    np.save(writing, np.zeros(2))
    _unit.prune_kept_photos(folder, 2)
    assert sorted(p.name for p in _unit.kept_photo_files(folder)) == ["p3.npy", "p4.npy"]
    assert writing.is_file()
    _unit.prune_kept_photos(folder, 0)         # 0: no limit
    assert len(_unit.kept_photo_files(folder)) == 2


def test_an_unreadable_kept_photo_is_prepared_again(tmp_path):
    """A kept file that cannot be read (a disk error, a foreign file) is not trusted."""
    photo, cam_file, _ = _photo_and_camera(tmp_path)
    ck = _unit._file_key(cam_file)
    folder = tmp_path / "kept"
    folder.mkdir()
    name = _unit.prepared_photo_name(_unit._file_key(photo), ck, None)
    (folder / name).write_bytes(b"not an array")
    _unit.clear_caches()
    img = _unit._cached_photo(_unit._file_key(photo), ck, None, None, (str(folder), 3))
    _unit.clear_caches()
    assert np.array_equal(img, _unit._cached_photo(_unit._file_key(photo), ck, None))
    assert np.array_equal(np.load(folder / name), img)
    _unit.clear_caches()
