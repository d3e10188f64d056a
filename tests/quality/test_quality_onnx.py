"""The optional ONNX classifier of the quality stage, on a network whose answer is known.

The test builds its own ONNX model (no trained network is bundled): it averages the input
tensor and scores "rating 1 / darkness" for a dark photo and "rating 5 / ok" for a bright one,
so the rating of two synthetic photos is known exactly, and the input contract (float32
(1, 3, 224, 224), RGB in [0, 1]) is exercised end to end.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from diphorm.core.errors import ConfigError

ort = pytest.importorskip("onnxruntime", reason="onnxruntime is optional (pip install onnxruntime)")
onnx = pytest.importorskip("onnx", reason="onnx (to build the test model) is not installed")


def _model(path, with_reason=True, rating_name="rating"):
    from onnx import TensorProto, helper

    # m = mean of the image tensor; each output's scores = w · m + b
    nodes = [helper.make_node("ReduceMean", ["image"], ["m"], keepdims=0)]
    inits = []
    outputs = []
    for name, n, dark, bright in ((rating_name, 5, 0, 4), ("reason", 10, 5, 0)):
        if name == "reason" and not with_reason:
            continue
        w = np.full(n, 0.0, np.float32)
        b = np.full(n, -100.0, np.float32)
        w[dark], b[dark] = -10.0, 2.0      # m < 0.2 wins here
        w[bright], b[bright] = 10.0, -2.0  # m > 0.2 wins here
        inits += [helper.make_tensor(f"w_{name}", TensorProto.FLOAT, [n], w),
                  helper.make_tensor(f"b_{name}", TensorProto.FLOAT, [n], b)]
        nodes += [helper.make_node("Mul", ["m", f"w_{name}"], [f"mw_{name}"]),
                  helper.make_node("Add", [f"mw_{name}", f"b_{name}"], [name])]
        outputs.append(helper.make_tensor_value_info(name, TensorProto.FLOAT, [n]))
    graph = helper.make_graph(
        nodes, "diphorm-test-quality",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, 224, 224])],
        outputs, initializer=inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    model.ir_version = 8                   # readable by every onnxruntime of the last years
    onnx.save(model, str(path))
    return path


def _photo(path, level):
    import cv2

    rng = np.random.default_rng(3)
    img = np.clip(level + rng.normal(0, 8, (300, 400, 3)), 0, 255).astype(np.uint8)
    cv2.imwrite(str(path), img)
    return path


def _site(tmp_path, onnx_rel="quality/model.onnx"):
    return SimpleNamespace(quality={"method": "onnx", "onnx": onnx_rel}, root=tmp_path,
                           file=tmp_path / "site.toml")


def _rate(rater, path):
    from diphorm.core.quality._measures import load_work_image, photo_measures

    im = load_work_image(str(path))
    return rater(photo_measures(im), im)


def test_the_onnx_model_rates_by_its_own_outputs(tmp_path):
    from diphorm.core.quality._rate import site_rater

    (tmp_path / "quality").mkdir()
    _model(tmp_path / "quality" / "model.onnx")
    rater = site_rater(_site(tmp_path))
    # mean of the RGB tensor in [0, 1]: 20/255 ≈ 0.08 (dark) and 200/255 ≈ 0.78 (bright)
    assert _rate(rater, _photo(tmp_path / "dark.jpg", 20)) == (1, "darkness", "onnx")
    assert _rate(rater, _photo(tmp_path / "bright.jpg", 200)) == (5, "ok", "onnx")


def test_without_a_reason_output_the_rules_name_the_reason_of_a_1(tmp_path):
    from diphorm.core.quality._rate import site_rater

    (tmp_path / "quality").mkdir()
    _model(tmp_path / "quality" / "model.onnx", with_reason=False)
    rater = site_rater(_site(tmp_path))
    rating, reason, method = _rate(rater, _photo(tmp_path / "dark.jpg", 20))
    assert rating == 1 and method == "onnx" and reason != "ok"     # the rules' reason
    assert _rate(rater, _photo(tmp_path / "bright.jpg", 200)) == (5, "ok", "onnx")


def test_a_missing_or_wrong_model_is_named(tmp_path):
    from diphorm.core.quality._rate import site_rater

    with pytest.raises(ConfigError, match="not found"):
        site_rater(_site(tmp_path))
    (tmp_path / "quality").mkdir()
    _model(tmp_path / "quality" / "model.onnx", rating_name="scores")
    with pytest.raises(ConfigError, match="no output named 'rating'"):
        site_rater(_site(tmp_path))
