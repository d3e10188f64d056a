"""``diphorm stabilise`` and ``diphorm dic --camera --motion-model`` on a turning camera."""

import datetime as dt
import json

import cv2
import numpy as np
import pytest
from stabilise_scene import Texture, render, rotation

from diphorm.core.camera import Camera
from diphorm.core.cli import main

SHAPE = (160, 240)  # small photos: the CLI path, not the accuracy, is tested here
F_PX = 24.0 / 22.3 * SHAPE[1]
K = np.array([[F_PX, 0.0, 119.6], [0.0, F_PX, 80.2], [0.0, 0.0, 1.0]])
T0 = dt.datetime(2023, 10, 10, 10, 30)


def write_photo(path, img, when):
    import piexif

    cv2.imwrite(str(path), img, [cv2.IMWRITE_JPEG_QUALITY, 98])
    stamp = when.strftime("%Y:%m:%d %H:%M:%S").encode()
    piexif.insert(piexif.dump({"Exif": {piexif.ExifIFD.DateTimeOriginal: stamp}}), str(path))


@pytest.fixture(scope="module")
def scene(tmp_path_factory):
    """Reference + 6 later photos two days apart; the camera pans 0.05°/day (0.13 px/day at the
    centre) and rolls a little at random; a camera file and a stable mask (all but a strip)."""
    d = tmp_path_factory.mktemp("stab_cli")
    tex = Texture(seed=4, waves=48)
    write_photo(d / "ref.jpg", render(tex, shape=SHAPE), T0)
    later = d / "later"
    later.mkdir()
    rng = np.random.default_rng(2)
    truth = {}
    for k in range(1, 7):
        angles = (rng.normal(0, 0.01), 0.05 * 2 * k, rng.normal(0, 0.02))
        Hm = K @ rotation(*angles) @ np.linalg.inv(K)
        name = f"CAM1_{k:02d}.jpg"
        write_photo(later / name, render(tex, Hm, shape=SHAPE), T0 + dt.timedelta(days=2 * k))
        truth[name] = angles
    Camera(K, np.zeros(5), np.eye(3), np.zeros(3), SHAPE[1], SHAPE[0], label="cam1").save(
        d / "cam1.json")
    stable = np.full(SHAPE, 255, np.uint8)
    stable[:, 200:] = 0
    cv2.imwrite(str(d / "stable.png"), stable)
    return d, truth


def run_json(argv, capsys):
    rc = main(argv + ["--json", "--quiet"])
    out = capsys.readouterr()
    return rc, json.loads(out.out.strip().splitlines()[-1]), out.err


def test_stabilise_series_table_plot_and_drift(scene, capsys):
    d, truth = scene
    rc, s, err = run_json(["stabilise", str(d / "ref.jpg"), str(d / "later"), "--camera",
                           str(d / "cam1.json"), "--stable-mask", str(d / "stable.png"),
                           "--patch", "21", "--spacing", "16", "--search", "3",
                           "--out", str(d / "motion.csv"), "--plot", str(d / "motion.png"),
                           "--stabilised-dir", str(d / "stab")], capsys)
    assert rc == 0, s
    assert s["photos"] == 6 and s["stabilised"] == 6 and s["model"] == "rotation"
    for name, angles in truth.items():
        p = s["motions"][name]["params"]
        # 0.003°: JPEG (q 98) noise on 240×160 photos; the pan reaches 0.6°
        np.testing.assert_allclose([p["rx_deg"], p["ry_deg"], p["rz_deg"]], angles, atol=0.003)
    # the pan drifts 0.05°/day over 10 days: the warning names the pan and its rate
    assert len(s["drift_warnings"]) == 1 and "pan" in s["drift_warnings"][0]
    assert "+0.05" in s["drift_warnings"][0] and "drifts" in err
    import csv

    rows = list(csv.DictReader(open(d / "motion.csv")))
    assert [r["photo"] for r in rows] == sorted(truth)
    assert {"rx_deg", "sigma_ry_deg", "n_used", "residual_rms_px", "time_utc"} <= set(rows[0])
    assert (d / "motion.png").stat().st_size > 10_000
    assert len(list((d / "stab").glob("*_stabilised.png"))) == 6


def test_dic_with_camera_and_rotation_model(scene, capsys, tmp_path):
    d, truth = scene
    name = "CAM1_06.jpg"
    rc, s, _ = run_json(["dic", str(d / "ref.jpg"), str(d / "later" / name), "--patch", "21",
                         "--spacing", "16", "--search", "3", "--stable-mask",
                         str(d / "stable.png"), "--camera", str(d / "cam1.json"),
                         "--out", str(tmp_path / "n.csv")], capsys)
    assert rc == 0
    cm = s["camera_motion"]
    assert cm["model"] == "rotation" and cm["residual_rms_px"] < 0.05
    assert cm["params"]["ry_deg"] == pytest.approx(truth[name][1], abs=0.003)
    from diphorm.core.io.nodes import read_nodes_csv

    res = read_nodes_csv(tmp_path / "n.csv")
    # a pan of 0.6° (4 px at the centre) is gone: nothing moves on this ground (0.03 px: JPEG)
    assert np.median(np.abs(res.u[res.ok])) < 0.03 and np.median(np.abs(res.v[res.ok])) < 0.03


def test_rotation_without_camera_is_a_user_error(scene, capsys, tmp_path):
    d, _ = scene
    rc = main(["dic", str(d / "ref.jpg"), str(d / "later" / "CAM1_01.jpg"), "--stable-mask",
               str(d / "stable.png"), "--motion-model", "rotation", "--out",
               str(tmp_path / "n.csv"), "--quiet"])
    assert rc == 2 and "--camera" in capsys.readouterr().err
    rc = main(["stabilise", str(d / "ref.jpg"), str(d / "nothing"), "--stable-mask",
               str(d / "stable.png"), "--out", str(tmp_path / "m.csv"), "--quiet"])
    assert rc == 2 and "not found" in capsys.readouterr().err
