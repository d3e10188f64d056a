"""The unit of work's own steps: the vegetation's replacement (fill, low-pass), the shading
removal and the per-worker caches."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from diphorm.core.dic import DicParams, match_grid
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture
from diphorm.core.pipeline import _unit
from diphorm.core.pipeline._unit import (
    _cached_fill_plan,
    _file_key,
    _halve,
    clear_caches,
    fill_plan,
    fill_vegetation,
    remove_shading,
    replace_vegetation,
    soften_vegetation,
)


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


def _half_vegetated_pair(seed):
    """Ground shifted by exactly (0.4, −0.3) px; the right half (columns ≥ 121) is vegetation,
    darker than the ground by 2σ of its texture in the first photo and 1σ in the second, with a
    new texture (the renderer's two vegetation states and its changing brightness)."""
    g = fractal_texture((400, 240), seed=seed)
    later = fourier_shift(g, 0.4, -0.3)
    veg = np.zeros(g.shape, bool)
    veg[:, 121:] = True
    t1, t2 = fractal_texture(g.shape, seed=seed + 10), fractal_texture(g.shape, seed=seed + 20)
    m, s = g.mean(), g.std()
    ref = np.where(veg, m - 2 * s + 0.5 * (t1 - t1.mean()), g).astype(np.float32)
    later = np.where(veg, m - s + 0.5 * (t2 - t2.mean()), later).astype(np.float32)
    return ref, later, veg


@pytest.mark.parametrize("seed", [1, 2])
def test_filled_vegetation_beats_the_low_pass_where_a_patch_is_half_vegetation(seed):
    """19 nodes on column 120, each 40 px patch half ground, half vegetation. RMS error of the
    displacement (px), seeds 1 / 2 / 3: as they are 0.133 / 0.119 / 0.121, low-passed (σ 8 px)
    0.074 / 0.066 / 0.055, filled from the ground (σ 8 px) 0.026 / 0.029 / 0.025 — the
    low-pass keeps the vegetation's own, changing brightness and so its outline, fixed in the
    image. The test asks the fill for ≤ 0.04 px and half the low-pass's error."""
    ref, later, veg = _half_vegetated_pair(seed)
    p = DicParams(patch=40, spacing=20, search=4, percentile=100.0, ncc_min=0.0)
    nodes = np.zeros(veg.shape, bool)
    nodes[:, 120] = True
    rms = {}
    for how in ("lowpass", "fill"):
        r = match_grid(replace_vegetation(ref, veg, 8.0, how),
                       replace_vegetation(later, veg, 8.0, how), p, mask=nodes)
        ok = r.status == "ok"
        assert ok.sum() == 19
        rms[how] = float(np.sqrt(np.mean((r.u[ok] - 0.4) ** 2 + (r.v[ok] + 0.3) ** 2)))
    assert rms["fill"] <= 0.04 and rms["fill"] < 0.5 * rms["lowpass"], rms


def test_the_fill_is_the_nearby_grounds_mean_and_reaches_deep_vegetation():
    """Constant ground: every vegetation pixel becomes that constant (to float32 rounding),
    also 150 px deep in the vegetation (beyond the σ 4 px kernel: filled at coarser levels);
    pixels outside the mask are untouched, and a filled pixel lies within the range of the
    ground around it (a weighted mean)."""
    img = np.full((200, 300), 50.0, np.float32)
    veg = np.zeros(img.shape, bool)
    veg[:, :] = True
    veg[:, :5] = False                      # ground: a 5 px strip on the left
    img[veg] = 250.0                        # bright vegetation
    out = fill_vegetation(img, veg, 4.0)
    assert np.allclose(out[veg], 50.0, atol=1e-3)
    assert np.array_equal(out[~veg], img[~veg])
    ramp = np.tile(np.linspace(0.0, 100.0, 300, dtype=np.float32), (200, 1))
    veg2 = np.zeros(img.shape, bool)
    veg2[50:150, 100:200] = True
    out2 = fill_vegetation(np.where(veg2, 255.0, ramp).astype(np.float32), veg2, 8.0)
    lo, hi = ramp[:, 100 - 24:200 + 24].min(), ramp[:, 100 - 24:200 + 24].max()
    assert (out2[veg2] >= lo - 1e-3).all() and (out2[veg2] <= hi + 1e-3).all()
    # no vegetation, or nothing but vegetation: nothing to fill from, the photo as it is
    for m in (np.zeros(img.shape, bool), np.ones(img.shape, bool)):
        assert np.array_equal(fill_vegetation(img, m, 4.0), img)


def test_replacing_the_vegetation_refuses_a_mask_of_another_size_or_an_unknown_way():
    img = np.zeros((20, 30), np.float32)
    with pytest.raises(ValueError, match="mask is 30×10 px, the photo 30×20"):
        fill_vegetation(img, np.zeros((10, 30), bool), 4.0)
    with pytest.raises(ValueError, match="fill, lowpass.*'median'"):
        replace_vegetation(img, np.zeros((20, 30), bool), 4.0, "median")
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


def test_the_vegetation_settings_are_checked_and_decide_the_pairs(week_site, tmp_path):
    """``run.vegetation`` is validated; the fill (the default) gives the pairs another settings
    hash than the low-pass, so a store made with the low-pass computes its pairs again (an
    explicit ``"lowpass"`` hashes σ alone, as before the setting existed: checked by hand
    against the former code); σ = 0 turns the replacement off whichever the way."""
    from diphorm.core.camera import Camera
    from diphorm.core.errors import ConfigError
    from diphorm.core.pipeline._run import _dic_params, _pair_settings, run_settings
    from diphorm.core.site import load_site

    from .helpers import copy_site

    site_dir = copy_site(week_site, tmp_path / "site")
    toml = site_dir / "site.toml"
    plain = toml.read_text()

    def pair_hash(run_lines):
        toml.write_text(plain.replace("[run]", "[run]\n" + run_lines))
        site = load_site(site_dir, check_files=False)
        cam = site.cameras[0]
        h = _pair_settings(site, cam, Camera.load(cam.file), _dic_params(site, 1),
                           site.surfaces[0])
        return h, run_settings(site)

    fill, rs = pair_hash("")
    assert rs["vegetation"] == "fill" and rs["vegetation_sigma_px"] == 8.0
    lowpass, rs = pair_hash('vegetation = "lowpass"')
    assert rs["vegetation"] == "lowpass" and lowpass != fill
    assert pair_hash('vegetation = "fill"')[0] == fill
    assert pair_hash("vegetation_sigma_px = 0")[0] == \
        pair_hash('vegetation_sigma_px = 0\nvegetation = "lowpass"')[0]
    toml.write_text(plain.replace("[run]", '[run]\nvegetation = "median"'))
    with pytest.raises(ConfigError, match='run.vegetation.*"fill" or "lowpass"'):
        load_site(site_dir, check_files=False)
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
    veg = (_unit._file_key(veg_file), "undistorted", 8.0, "fill")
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


def test_a_kept_photo_is_the_one_of_its_preparation(tmp_path):
    """The kept photo's name holds the vegetation's way and the shading removal's σ: a photo
    kept with one preparation is never read for another (a site whose ``run.vegetation`` or
    ``run.shading_sigma_px`` changed), and each kept photo equals its preparation in memory."""
    photo, cam_file, veg_file = _photo_and_camera(tmp_path)
    ck = _unit._file_key(cam_file)
    key = _unit._file_key(photo)
    folder = tmp_path / "kept"
    preps = [((_unit._file_key(veg_file), "undistorted", 8.0, how), shade)
             for how in ("fill", "lowpass") for shade in (0.0, 2.0)]
    names = {_unit.prepared_photo_name(key, ck, veg, shade) for veg, shade in preps}
    assert len(names) == 4
    _unit.clear_caches()
    imgs = []
    for veg, shade in preps:
        kept = _unit._cached_photo(key, ck, None, veg, (str(folder), 0), shade)
        plain = _unit._prepare_photo(key, ck, None, veg, shade)
        assert np.array_equal(kept, plain)
        imgs.append(kept)
    assert sorted(p.name for p in _unit.kept_photo_files(folder)) == sorted(names)
    assert all(not np.array_equal(a, b) for i, a in enumerate(imgs) for b in imgs[i + 1:])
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


def test_a_mask_is_where_the_grey_level_is_positive_whatever_its_channels(tmp_path):
    """The masks are thresholded as decoded: the same pixels as the grey image's > 0 (every
    grey weight is positive), for a grey, a colour and a colour + alpha PNG — one colour
    channel alone at 1 is enough, the alpha channel does not count."""
    from diphorm.core.io.images import read_image

    rng = np.random.default_rng(4)
    colour = (rng.random((60, 80, 3)) < 0.2).astype(np.uint8) * rng.integers(1, 3, (60, 80, 3),
                                                                            dtype=np.uint8)
    alpha = np.dstack([colour, np.full((60, 80), 255, np.uint8)])
    for name, img in (("grey.png", colour[:, :, 1] * 100), ("colour.png", colour),
                      ("alpha.png", alpha)):
        path = tmp_path / name
        cv2.imwrite(str(path), img)
        got = _unit._mask(str(path), "undistorted", None, None)
        want = read_image(path, grey=True) > 0
        assert got.dtype == bool and got.shape == (60, 80)
        assert np.array_equal(got, want) and 0 < got.sum() < got.size, name


def test_the_correlation_takes_the_idle_workers_of_the_pool(monkeypatch):
    """A unit of the local pool that finds workers idle (the run's last units) correlates on
    that many more threads; where units run side by side or outside a pool it keeps its own;
    and the nodes are the same on any number of threads."""
    import multiprocessing as mp

    from diphorm.core.pipeline import _executor

    one = DicParams(patch=21, spacing=16, search=3, workers=1)
    assert _executor.idle_workers() == 0 and _unit._threads(one) is one    # not in a pool
    running = mp.get_context("spawn").Value("i", 2)
    monkeypatch.setattr(_executor, "_POOL", (running, 2))
    assert _executor.idle_workers() == 0 and _unit._threads(one) is one    # both busy
    running.value = 1
    assert _executor.idle_workers() == 1 and _unit._threads(one).workers == 2
    every = DicParams(patch=21, spacing=16, search=3, workers=None)
    assert _unit._threads(every) is every            # the correlation's own choice: kept
    ref = fractal_texture((200, 200), seed=3).astype(np.float32)
    later = fourier_shift(ref, 0.4, -0.3).astype(np.float32)
    a, b = match_grid(ref, later, one), match_grid(ref, later, _unit._threads(one))
    for k in ("u", "v", "ncc", "sigma", "status_code"):
        assert np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True), k


def test_a_kept_mask_is_the_mask_and_is_read_from_the_cache_folder(tmp_path, monkeypatch):
    """With a cache folder, a mask is decoded once and kept there as bits: a new worker
    (its memory cleared) unpacks the same array without decoding the PNG; a changed PNG, or
    the original space (the camera's undistortion), is another file; a damaged one is made
    again."""
    from diphorm.core.camera import Camera

    K = [[300.0, 0, 79.5], [0, 300.0, 59.5], [0, 0, 1]]
    cam = Camera(K=np.array(K), dist=np.array([0.05, 0, 0, 0, 0]), R=np.eye(3), t=np.zeros(3),
                 width=163, height=120)                  # a width that is not a multiple of 8
    cam_file = tmp_path / "cam.json"
    cam.save(cam_file)
    mask = tmp_path / "m.png"
    rng = np.random.default_rng(5)
    cv2.imwrite(str(mask), (rng.random((120, 163)) < 0.3).astype(np.uint8) * 255)
    want = _unit._mask(str(mask), "undistorted", None, None)
    reads = []
    real = _unit._mask

    def counting(*a, **k):
        reads.append(a[1])
        return real(*a, **k)

    monkeypatch.setattr(_unit, "_mask", counting)
    cache = tmp_path / "cache"
    ck = _unit._file_key(cam_file)

    def fresh(space="undistorted"):
        _unit.clear_caches()
        return _unit._cached_mask(_unit._file_key(mask), space, ck, str(cache))

    first = fresh()
    kept = list((cache / "masks" / "arrays").glob("*.npz"))
    assert np.array_equal(first, want) and len(reads) == 1 and len(kept) == 1
    again = fresh()
    assert np.array_equal(again, want) and again.dtype == bool and len(reads) == 1
    assert not again.flags.writeable
    original = fresh("original")                            # undistorted from the original
    assert len(reads) == 2 and len(list(kept[0].parent.glob("*.npz"))) == 2
    assert np.array_equal(original, real(str(mask), "original", cam, str(cache)))
    kept[0].write_bytes(b"not a zip")
    assert np.array_equal(fresh(), want) and len(reads) == 3
    assert np.array_equal(fresh(), want) and len(reads) == 3  # written again, whole
    cv2.imwrite(str(mask), np.zeros((120, 163), np.uint8))
    os.utime(mask, ns=(1, 1))
    assert not fresh().any() and len(reads) == 4
    _unit.clear_caches()


def _fill_per_photo(image, vegetation, sigma_px):
    """The fill as it was computed before :func:`fill_plan` existed: the ground weights'
    blurs and the pixels of each level made again with every photo (the reference)."""
    img = np.asarray(image, np.float32)
    veg = np.asarray(vegetation, bool)
    ground = (~veg).astype(np.float32)
    num, den, sigma = img * ground, ground, float(sigma_px)
    while sigma >= 8.0 and min(num.shape) >= 8:
        num, den = _halve(num), _halve(den)
        sigma /= 2.0
    out, todo = img.copy(), veg
    while True:
        n, d = (cv2.GaussianBlur(a, (0, 0), sigmaX=sigma, borderType=cv2.BORDER_REFLECT)
                for a in (num, den))
        if n.shape != img.shape:
            n = cv2.resize(n, img.shape[::-1], interpolation=cv2.INTER_LINEAR)
            d = cv2.resize(d, img.shape[::-1], interpolation=cv2.INTER_LINEAR)
        reach = todo & (d > 1e-3)
        out[reach] = n[reach] / d[reach]
        todo = todo & ~reach
        if not todo.any():
            return out
        num, den = _halve(num), _halve(den)


@pytest.mark.parametrize("sigma", [4.0, 8.0, 16.0])
def test_the_fill_plan_gives_the_pixels_of_the_fill_made_photo_by_photo(sigma):
    """What depends on the mask alone, made once (fill_plan), fills every photo to the same
    float32 pixels as the fill computed photo by photo — bit for bit, on a mask with pixels
    deeper than 3σ (filled at coarser levels) and an odd image size (halvings that round)."""
    rng = np.random.default_rng(3)
    veg = np.zeros((151, 203), bool)
    veg[20:140, 30:190] = True
    veg[:12, :40] = True
    plan = fill_plan(veg, sigma)
    assert len(plan["levels"]) >= 2               # deep pixels: more than one level
    for _ in range(3):
        img = rng.uniform(0, 255, veg.shape).astype(np.float32)
        want = _fill_per_photo(img, veg, sigma)
        assert np.array_equal(fill_vegetation(img, veg, sigma, plan=plan), want)
        assert np.array_equal(fill_vegetation(img, veg, sigma), want)
    with pytest.raises(ValueError, match="plan is of another mask size or σ"):
        fill_vegetation(np.zeros((150, 203), np.float32), veg[:150], sigma, plan=plan)
    with pytest.raises(ValueError, match="plan is of another mask size or σ"):
        fill_vegetation(np.zeros(veg.shape, np.float32), veg, sigma + 1, plan=plan)


def test_the_fill_plan_is_kept_in_the_cache_and_made_again_when_unreadable(tmp_path):
    """A worker's fill plan is written to cache/masks/arrays once and read back as the same
    plan by the next process; a damaged file is made again (not an error)."""
    from diphorm.core.camera import Camera

    veg = np.zeros((90, 120), bool)
    veg[10:80, 20:110] = True
    mask = tmp_path / "veg.png"
    cv2.imwrite(str(mask), veg.astype(np.uint8) * 255)
    cam = tmp_path / "cam.json"
    Camera(K=np.array([[300.0, 0, 59.5], [0, 300.0, 44.5], [0, 0, 1]]), dist=np.zeros(5),
           R=np.eye(3), t=np.zeros(3), width=120, height=90).save(cam)
    key, cam_key = _file_key(mask), _file_key(cam)
    made = _cached_fill_plan(key, "undistorted", cam_key, str(tmp_path), 8.0)
    files = list((tmp_path / "masks" / "arrays").glob("fill_*.npz"))
    assert len(files) == 1
    clear_caches()
    read = _cached_fill_plan(key, "undistorted", cam_key, str(tmp_path), 8.0)
    img = np.random.default_rng(1).uniform(0, 255, veg.shape).astype(np.float32)
    assert read["halvings"] == made["halvings"] and len(read["levels"]) == len(made["levels"])
    assert np.array_equal(fill_vegetation(img, veg, 8.0, plan=read),
                          fill_vegetation(img, veg, 8.0, plan=made))
    files[0].write_bytes(b"not a npz")
    clear_caches()
    again = _cached_fill_plan(key, "undistorted", cam_key, str(tmp_path), 8.0)
    assert np.array_equal(fill_vegetation(img, veg, 8.0, plan=again),
                          _fill_per_photo(img, veg, 8.0))
    clear_caches()
