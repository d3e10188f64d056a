"""The trainable classifier: fitted with scikit-learn, stored as JSON, evaluated without it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from diphorm.core.errors import ConfigError
from diphorm.core.quality import FEATURES, TreeClassifier, load_classifier, train_classifier

pytest.importorskip("sklearn", reason="training needs scikit-learn")


def _rows(n, seed):
    """Measures of a made-up camera: 'fog' when haze_excess > 0.6, 'shadow' when shadow >
    0.4, else ok — a rule the forest must learn from the labels alone."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        m = {f: float(rng.random()) for f in FEATURES}
        m["haze_excess"] = float(rng.random())
        m["shadow"] = float(rng.random() * 0.8)
        if m["haze_excess"] > 0.6:
            rating, reason = 1, "fog"
        elif m["shadow"] > 0.4:
            rating, reason = 2, "shadow"
        else:
            rating, reason = 5, "ok"
        rows.append(dict(measures=m, rating=rating, reason=reason))
    return rows


def test_train_save_load_predict(tmp_path):
    doc = train_classifier(_rows(300, 1), n_trees=15, max_depth=5)
    assert doc["report"]["usable_cv_accuracy"] > 0.9
    path = tmp_path / "model.json"
    path.write_text(json.dumps(doc))
    clf = load_classifier(path)
    test = _rows(200, 2)
    right = sum(clf.predict_one(r["measures"]) == (r["rating"], r["reason"]) for r in test)
    # a 15-tree forest on 300 samples learns two axis-aligned thresholds: ≥ 90 % held out
    assert right / len(test) >= 0.9
    # NaN measures (no reference yet) are accepted
    m = dict(test[0]["measures"], ncc_share=float("nan"))
    assert clf.predict_one(m)[0] in (1, 2, 5)


@pytest.mark.parametrize("mutate, msg", [
    (lambda d: d.update(format="pickle"), "not a diphorm-quality-model/1"),
    (lambda d: d["targets"]["rating"]["trees"][0].update(left=[5, -1, -1]), "out of range"),
    (lambda d: d["targets"]["reason"].update(trees=[]), "no trees"),
    (lambda d: d["targets"]["rating"].update(classes=[0, 9, 3]), "integers 1-5"),
])
def test_bad_model_files_are_refused(tmp_path, mutate, msg):
    tree = dict(left=[1, -1, -1], right=[2, -1, -1], feature=[0, 0, 0],
                threshold=[0.5, 0, 0], value=[[0.5, 0.25, 0.25], [1, 0, 0], [0, 0, 1]])
    doc = dict(format="diphorm-quality-model/1", features=list(FEATURES),
               targets=dict(rating=dict(classes=[1, 3, 5], trees=[dict(tree)]),
                            reason=dict(classes=["fog", "haze", "ok"], trees=[dict(tree)])))
    TreeClassifier(json.loads(json.dumps(doc)))          # the valid one loads
    mutate(doc)
    with pytest.raises(ConfigError, match=msg):
        TreeClassifier(doc)
