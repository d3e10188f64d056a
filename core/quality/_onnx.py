"""Optional: a user-supplied ONNX image classifier (a CNN like the paper's), via onnxruntime.

Nothing is bundled: DIPHORM ships no trained network. A site that sets ``[quality] method =
"onnx"`` and ``onnx = "quality/model.onnx"`` has its photos rated by that network where
``onnxruntime`` is installed (``pip install onnxruntime``); without it the rating stops with a
:class:`~diphorm.core.errors.DependencyError` naming the package.

Input/output contract of the model:

* input: the first input, float32, shape ``(1, 3, 224, 224)``: the photo (the working copy
  of the quality stage, colour) resized to 224 × 224, RGB order, values in [0, 1], no other
  normalisation;
* outputs: ``rating`` — 5 scores for ratings 1…5 (the largest wins); optionally ``reason`` —
  10 scores in the order of :data:`REASONS`. Without a ``reason`` output the reason is ``ok``
  for ratings ≥ 2 and the reason the rules give for a 1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import ConfigError, DependencyError

__all__ = ["OnnxClassifier", "REASONS", "INPUT_SIZE"]

REASONS = ("ok", "fog", "haze", "snow", "rain", "darkness", "glare", "shadow", "obstruction",
           "blur")
INPUT_SIZE = 224


class OnnxClassifier:
    def __init__(self, path):
        try:
            import onnxruntime as ort
        except ImportError:
            raise DependencyError("[quality] method = \"onnx\" needs onnxruntime "
                                  "(pip install onnxruntime)") from None
        p = Path(path)
        if not p.is_file():
            raise ConfigError(f"ONNX quality model not found: {p}")
        self.session = ort.InferenceSession(str(p), providers=["CPUExecutionProvider"])
        self.input = self.session.get_inputs()[0].name
        self.outputs = [o.name for o in self.session.get_outputs()]
        if "rating" not in self.outputs:
            raise ConfigError(f"{p}: the model has no output named 'rating' (outputs: "
                              f"{', '.join(self.outputs)})")

    @staticmethod
    def tensor(bgr01: np.ndarray) -> np.ndarray:
        import cv2

        rgb = cv2.cvtColor(bgr01.astype(np.float32), cv2.COLOR_BGR2RGB)
        small = cv2.resize(rgb, (INPUT_SIZE, INPUT_SIZE), interpolation=cv2.INTER_AREA)
        return np.ascontiguousarray(small.transpose(2, 0, 1)[None], dtype=np.float32)

    def predict_one(self, im, rules_reason: str = "ok") -> tuple[int, str]:
        res = dict(zip(self.outputs, self.session.run(None, {self.input: self.tensor(im.bgr)})))
        rating = int(np.argmax(np.asarray(res["rating"]).reshape(-1)[:5])) + 1
        if "reason" in res:
            reason = REASONS[int(np.argmax(np.asarray(res["reason"]).reshape(-1)[:10]))]
        else:
            reason = rules_reason if rating == 1 else "ok"
        return rating, reason
