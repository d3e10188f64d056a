"""A trainable quality classifier stored as plain JSON (no pickle: a site may come from anyone).

``diphorm quality train LABELS.csv --site SITE`` fits a scikit-learn random forest on the same
measures the rules use (:data:`FEATURES`) from a user's own labelled photos and writes its
trees as arrays of numbers (``diphorm-quality-model/1``). Loading validates every array and
evaluates the trees with numpy here: nothing in the file is ever executed, and scikit-learn is
needed only for training.

JSON layout::

    {"format": "diphorm-quality-model/1", "features": [...], "missing": -1.0,
     "targets": {"rating": {"classes": [1, 2, ...], "trees": [TREE, ...]},
                 "reason": {"classes": ["fog", ...], "trees": [TREE, ...]}},
     "report": {...cross-validation...}}
    TREE = {"left": [int], "right": [int], "feature": [int], "threshold": [float],
            "value": [[float per class], ...]}        # left/right −1 at a leaf

A sample goes left when ``x[feature] <= threshold``; the forest's prediction is the class of
the largest summed leaf probability. A measure that is NaN (no reference photo) is replaced by
``missing`` in training and prediction alike.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..errors import ConfigError, DependencyError, InputError

__all__ = ["FEATURES", "MODEL_FORMAT", "feature_row", "TreeClassifier", "load_classifier",
           "train_classifier"]

MODEL_FORMAT = "diphorm-quality-model/1"
FEATURES = ("brightness", "contrast", "sharpness", "clipped_high", "clipped_low", "glare_clip",
            "haze", "haze_spread", "saturation", "whiteness", "colour_cast", "streaks",
            "ncc_share", "ncc_stable", "ncc_aoi", "contrast_ratio", "sharpness_ratio",
            "saturation_ratio", "shadow", "obstruction")
MISSING = -1.0


def feature_row(measures: dict, features=FEATURES) -> np.ndarray:
    out = np.empty(len(features))
    for i, f in enumerate(features):
        v = measures.get(f)
        out[i] = MISSING if v is None or (isinstance(v, float) and math.isnan(v)) else float(v)
    return out


def _check_tree(t, n_features: int, n_classes: int, where: str) -> dict:
    try:
        left = np.asarray(t["left"], dtype=np.int64)
        right = np.asarray(t["right"], dtype=np.int64)
        feat = np.asarray(t["feature"], dtype=np.int64)
        thr = np.asarray(t["threshold"], dtype=np.float64)
        val = np.asarray(t["value"], dtype=np.float64)
    except (KeyError, TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: not a valid tree ({exc})") from None
    n = left.size
    if not (right.size == feat.size == thr.size == n and val.shape == (n, n_classes)) or n == 0:
        raise ConfigError(f"{where}: arrays of different lengths")
    inner = left >= 0
    if (np.any(left[inner] >= n) or np.any(right[inner] >= n) or np.any(right[inner] < 0)
            or np.any(feat[inner] < 0) or np.any(feat[inner] >= n_features)
            or np.any(left[inner] <= np.flatnonzero(inner))
            or np.any(right[inner] <= np.flatnonzero(inner))):
        raise ConfigError(f"{where}: node indices out of range (children must follow parents)")
    return dict(left=left, right=right, feature=feat, threshold=thr, value=val)


class TreeClassifier:
    """A validated forest per target (``rating``, ``reason``), evaluated with numpy."""

    def __init__(self, doc: dict, source: str = "<dict>"):
        if not isinstance(doc, dict) or doc.get("format") != MODEL_FORMAT:
            raise ConfigError(f"{source}: not a {MODEL_FORMAT} file")
        feats = doc.get("features")
        if not isinstance(feats, list) or not all(isinstance(f, str) for f in feats):
            raise ConfigError(f"{source}: 'features' must be a list of measure names")
        self.features = tuple(feats)
        self.missing = float(doc.get("missing", MISSING))
        self.targets = {}
        for name in ("rating", "reason"):
            t = (doc.get("targets") or {}).get(name)
            if not isinstance(t, dict) or not isinstance(t.get("trees"), list) or not t["trees"]:
                raise ConfigError(f"{source}: targets.{name} is missing or has no trees")
            classes = list(t.get("classes") or [])
            trees = [_check_tree(tr, len(self.features), len(classes),
                                 f"{source}: targets.{name}.trees[{i}]")
                     for i, tr in enumerate(t["trees"])]
            self.targets[name] = (classes, trees)
        if not all(isinstance(c, int) and 1 <= c <= 5 for c in self.targets["rating"][0]):
            raise ConfigError(f"{source}: targets.rating.classes must be integers 1-5")
        self.report = doc.get("report", {})

    @staticmethod
    def _leaf(tree, x):
        i = 0
        left, right, feat, thr = tree["left"], tree["right"], tree["feature"], tree["threshold"]
        while left[i] >= 0:
            i = left[i] if x[feat[i]] <= thr[i] else right[i]
        return tree["value"][i]

    def _predict(self, name: str, x: np.ndarray):
        classes, trees = self.targets[name]
        p = sum(self._leaf(t, x) for t in trees)
        return classes[int(np.argmax(p))]

    def predict_one(self, measures: dict) -> tuple[int, str]:
        x = feature_row(measures, self.features)
        x[x == MISSING] = self.missing
        rating = int(self._predict("rating", x))
        reason = str(self._predict("reason", x))
        return rating, reason


def load_classifier(path) -> TreeClassifier:
    """Load and validate a classifier JSON (never executes anything from the file)."""
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except FileNotFoundError:
        raise ConfigError(f"quality model not found: {p} (train one with `diphorm quality "
                          f"train`)") from None
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{p}: not a readable JSON quality model ({exc})") from None
    return TreeClassifier(doc, str(p))


def _export_tree(est, n_classes: int) -> dict:
    t = est.tree_
    # a forest's trees may have seen a subset of the classes: map their columns to the forest's
    full = np.zeros((t.node_count, n_classes))
    cols = np.asarray(est.classes_).astype(int)
    full[:, cols] = t.value[:, 0, :len(cols)]
    full /= np.maximum(full.sum(axis=1, keepdims=True), 1e-12)
    return dict(left=t.children_left.tolist(), right=t.children_right.tolist(),
                feature=[int(f) if f >= 0 else 0 for f in t.feature],
                threshold=[float(v) for v in t.threshold],
                value=[[round(float(v), 6) for v in row] for row in full])


def train_classifier(rows: list[dict], n_trees: int = 40, max_depth: int = 8,
                     seed: int = 0) -> dict:
    """Fit the forest on labelled measures and return the model document (with its report).

    ``rows``: dicts with ``measures``, ``rating`` (1–5) and ``reason``. The report holds the
    cross-validated (stratified, up to 5 folds) accuracy of the rating, of usable/unusable and
    of the reason, and the rating confusion matrix.
    """
    try:
        from sklearn.ensemble import RandomForestClassifier
        from sklearn.model_selection import StratifiedKFold, cross_val_predict
    except ImportError:
        raise DependencyError("training a quality classifier needs scikit-learn "
                              "(pip install scikit-learn, or apt install python3-sklearn)"
                              ) from None
    if len(rows) < 10:
        raise InputError(f"{len(rows)} labelled photos: at least 10 are needed to train")
    X = np.array([feature_row(r["measures"]) for r in rows])
    doc = dict(format=MODEL_FORMAT, features=list(FEATURES), missing=MISSING, targets={})
    report = dict(photos=len(rows))
    preds = {}
    for name in ("rating", "reason"):
        y = np.array([int(r["rating"]) if name == "rating" else str(r["reason"])
                      for r in rows])
        classes = sorted(set(y.tolist()))
        idx = np.array([classes.index(v) for v in y.tolist()])
        clf = RandomForestClassifier(n_estimators=n_trees, max_depth=max_depth,
                                     random_state=seed, class_weight="balanced")
        counts = np.bincount(idx)
        folds = int(min(5, counts[counts > 0].min()))
        if folds >= 2:
            cv = StratifiedKFold(n_splits=folds, shuffle=True, random_state=seed)
            pred = cross_val_predict(clf, X, idx, cv=cv)
            preds[name] = np.array(classes, dtype=object)[pred]
            report[f"{name}_cv_accuracy"] = round(float(np.mean(pred == idx)), 4)
            report[f"{name}_cv_folds"] = folds
        clf.fit(X, idx)
        trees = [_export_tree(est, len(classes)) for est in clf.estimators_]
        doc["targets"][name] = dict(classes=[int(c) if name == "rating" else c
                                             for c in classes], trees=trees)
    if "rating" in preds:
        truth = np.array([int(r["rating"]) for r in rows])
        pr = preds["rating"].astype(int)
        report["usable_cv_accuracy"] = round(float(np.mean((truth >= 2) == (pr >= 2))), 4)
        cm = np.zeros((5, 5), int)
        for a, b in zip(truth, pr):
            cm[a - 1, b - 1] += 1
        report["rating_confusion"] = cm.tolist()
    doc["report"] = report
    return doc
