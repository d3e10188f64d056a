"""The rules on real photographs (../shared/data) degraded by our own fog, dark, blur and glare
models: the rules must not lean on the synthetic renderer's look."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.quality import Rules, explain, load_work_image, photo_measures, reference_measures

REAL = ["distortion/left_undist.png", "dic_challenge/sample14/Sample14_Reference.tif",
        "dic_challenge/sample5/Sample5_Reference.tif"]


def _grey01(path):
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    assert img is not None, path
    return img.astype(np.float32) / 255.0


def fog(g, t=0.15, airlight=0.8):
    """Koschmieder: I = J t + A (1 − t), transmission t over the whole scene."""
    return g * t + airlight * (1 - t)


def dark(g, gain=0.06, seed=0):
    """A night shot: the signal scaled down, read noise of 1 grey level."""
    rng = np.random.default_rng(seed)
    return g * gain + rng.normal(0, 1 / 255, g.shape)


def blur(g, sigma_frac=0.003):
    """Defocus: a Gaussian of sigma = 0.3 % of the width (6 px at 1920 px)."""
    import cv2

    return cv2.GaussianBlur(g, (0, 0), sigma_frac * g.shape[1])


def glare(g, strength=1.2):
    """The sun just outside the top-left corner: an additive veil that clips near it."""
    h, w = g.shape
    yy, xx = np.mgrid[0:h, 0:w]
    r = np.hypot(xx + 0.05 * w, yy + 0.05 * h) / w
    return g + strength * np.exp(-r / 0.25)


def _u8(g):
    return (np.clip(g, 0, 1) * 255 + 0.5).astype(np.uint8)


def _rate(img, ref):
    im, rf = load_work_image(_u8(img)), load_work_image(_u8(ref))
    own, ref_own = photo_measures(im), photo_measures(rf)
    m = dict(own, **reference_measures(im, rf, own, ref_own))
    return explain(m, Rules()), m


@pytest.mark.parametrize("rel", REAL)
def test_degraded_real_photos(shared_data, rel):
    g = _grey01(shared_data / rel)
    (r_clear, why_clear, _), _ = _rate(g, g)
    assert (r_clear, why_clear) == (5, "ok")
    (r, reason, why), m = _rate(fog(g), g)
    assert (r, reason) == (1, "fog"), (why, m)
    (r, reason, why), m = _rate(dark(g), g)
    assert (r, reason) == (1, "darkness"), (why, m)
    (r, reason, why), m = _rate(glare(g), g)
    assert (r, reason) == (1, "glare"), (why, m)
    # a defocus is usable but graded down, with blur as the reason (not rain, not fog)
    (r, reason, why), m = _rate(blur(g), g)
    assert 2 <= r <= 4 and reason == "blur", (r, reason, why, m)
    # a light haze (transmission 0.6) stays usable
    (r, reason, why), m = _rate(fog(g, t=0.6), g)
    assert r >= 2, (r, reason, why, m)
