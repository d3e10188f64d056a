"""Stabilisation on stable anchors: a known camera motion is measured and removed."""

import json

import cv2
import numpy as np
import pytest

from diphorm.core.cli import main
from diphorm.core.dic import DicParams, DicResult, match_grid, status_codes
from diphorm.core.dic._synthetic import fourier_shift, fractal_texture
from diphorm.core.errors import InputError
from diphorm.core.stabilise import estimate_translation, remove_motion

MOTION = (0.40, -0.25)  # px: what a fixed point appears to move when the camera shakes


def nodes(u, v, status=None):
    n = len(u)
    status = status if status is not None else ["ok"] * n
    return DicResult(x=np.arange(n, dtype=float), y=np.zeros(n), u=np.asarray(u, float),
                     v=np.asarray(v, float), ncc=np.ones(n), sigma=np.full(n, 0.02),
                     status_code=status_codes(status), shape=(1, n),
                     params=DicParams(percentile=90.0), seconds=0.0)


def test_translation_is_robust_to_outliers(rng):
    u = MOTION[0] + rng.normal(0, 0.01, 40)
    v = MOTION[1] + rng.normal(0, 0.01, 40)
    u[:5] += 3.0  # a few anchors on something that moved (a parked car): the median ignores them
    status = ["ok"] * 38 + ["low_ncc", "masked"]
    m = estimate_translation(nodes(u, v, status))
    # 0.008 px: the median of 38 samples of σ 0.01 px has σ ≈ 0.002 px, and 5 outliers shift
    # its rank by 5/38, i.e. by ≈ 0.2σ = 0.002 px; 0.008 px is 3σ of the two together.
    assert m.du == pytest.approx(MOTION[0], abs=0.008)
    assert m.dv == pytest.approx(MOTION[1], abs=0.008)
    assert m.n_used + m.n_rejected == 38 and m.n_rejected >= 5 and not m.recalibrate
    # the residual of the anchors kept sees the 0.01 px noise (RMS of a 2-D residual: 0.014 px),
    # not the outliers
    assert 0.007 < m.residual_rms_px < 0.03


def test_large_motion_asks_for_recalibration():
    m = estimate_translation(nodes([12.0] * 6, [0.0] * 6), max_shift_px=10)
    assert m.recalibrate and json.dumps(m.to_dict())
    assert "max_shift_px" in m.warnings[0] and "12.00 px" in m.warnings[0]


def test_too_few_anchors_is_an_error():
    with pytest.raises(InputError, match="only 2 stable-anchor"):
        estimate_translation(nodes([0.1, 0.1, 0.1], [0, 0, 0], ["ok", "ok", "low_ncc"]))


def test_remove_motion_reapplies_the_percentile_filter():
    # 10 nodes moving by 1 px plus the camera motion; the camera motion made node 0 the largest
    # modulus, but after removal node 9 (moving 1.5 px) is the one above the 90th percentile.
    u = np.full(10, 1.0) + MOTION[0]
    v = np.zeros(10) + MOTION[1]
    u[0] += 0.9
    v[0] -= 1.5
    u[9] += 0.5
    status = ["percentile"] + ["ok"] * 9
    m = estimate_translation(nodes(np.full(6, MOTION[0]), np.full(6, MOTION[1])))
    out = remove_motion(nodes(u, v, status), m)
    np.testing.assert_allclose(out.u[1:9], 1.0, atol=1e-12)
    np.testing.assert_allclose(out.v[1:9], 0.0, atol=1e-12)
    mod = np.hypot(out.u, out.v)
    expected = np.where(mod > np.percentile(mod, 90), "percentile", "ok")
    assert list(out.status) == list(expected)
    assert np.all(out.sigma >= 0.02)


def test_cli_stable_mask_removes_a_camera_shake(tmp_path):
    # The whole scene shifts by MOTION (a camera shake) and nothing moves on the ground:
    # after stabilisation on the left half, the right half must show no displacement.
    ref = fractal_texture((200, 300), seed=3)
    dfm = fourier_shift(ref, *MOTION)
    cv2.imwrite(str(tmp_path / "ref.png"), np.clip(ref, 0, 255).astype(np.uint8))
    cv2.imwrite(str(tmp_path / "def.png"), np.clip(dfm, 0, 255).astype(np.uint8))
    stable = np.zeros((200, 300), np.uint8)
    stable[:, :140] = 255
    cv2.imwrite(str(tmp_path / "stable.png"), stable)
    aoi = 255 - stable
    cv2.imwrite(str(tmp_path / "aoi.png"), aoi)
    rc = main(["dic", str(tmp_path / "ref.png"), str(tmp_path / "def.png"), "--patch", "31",
               "--spacing", "25", "--search", "4", "--mask", str(tmp_path / "aoi.png"),
               "--stable-mask", str(tmp_path / "stable.png"), "--out", str(tmp_path / "n.csv"),
               "--json", "--quiet"])
    assert rc == 0
    from diphorm.core.io.nodes import read_nodes_csv

    res = read_nodes_csv(tmp_path / "n.csv")
    ok = res.ok
    assert ok.sum() > 20
    # 0.01 px: DIC of an exact Fourier shift on 8-bit 1/f texture is good to ~0.003 px per node
    assert np.abs(np.median(res.u[ok])) < 0.01 and np.abs(np.median(res.v[ok])) < 0.01
    # without the stable mask the shake is all there is
    plain = match_grid(ref, dfm, DicParams(patch=31, spacing=25, search=4))
    assert np.median(plain.u[plain.ok]) == pytest.approx(MOTION[0], abs=0.01)


def test_cli_stable_mask_on_texture_less_anchors_fails_cleanly(tmp_path, capsys):
    ref = fractal_texture((120, 160), seed=1)
    # the "stable" area is a blank wall (and so are the patches of its nodes): nothing to
    # correlate
    ref[:, :80] = 128.0
    cv2.imwrite(str(tmp_path / "ref.png"), np.clip(ref, 0, 255).astype(np.uint8))
    stable = np.zeros((120, 160), np.uint8)
    stable[:, :45] = 255  # anchor patches (21 px) centred here lie on the wall only
    cv2.imwrite(str(tmp_path / "stable.png"), stable)
    rc = main(["dic", str(tmp_path / "ref.png"), str(tmp_path / "ref.png"), "--patch", "21",
               "--spacing", "20", "--search", "3", "--stable-mask", str(tmp_path / "stable.png"),
               "--out", str(tmp_path / "n.csv"), "--quiet"])
    assert rc == 2 and "stable-anchor" in capsys.readouterr().err
    assert not (tmp_path / "n.csv").exists()  # nothing half-written
