"""Quality: rate every photo 1–5 with a reason, and pick each day's best (paper §2.2, §3.3).

The paper rates each photo with a CNN (1 = unusable: rain, snow, fog, glare, darkness,
objects in the image; 2–5 usable, graded down by shadows and haze) and keeps the best of each
day. Here the default is explainable: measures computed at reduced resolution on the camera's
AOI and stable masks (:mod:`._measures`: brightness, contrast, sharpness, clipping, haze,
saturation, rain streaks, the lighting change and the share of patches whose NCC with the
camera's reference photo is ≥ 0.70), and rules on them whose thresholds are settings
(:class:`Rules`, ``[quality.rules]``). A classifier trained on a user's own labels
(:func:`train_classifier`, stored as JSON, never pickled) or a user-supplied ONNX model can
replace the rules (``[quality].method``).

Example
-------
>>> from diphorm.core.quality import rate_site, select_daily
>>> with open_site_store(site) as store:                         # doctest: +SKIP
...     rate_site(site, store)
...     sel = select_daily(site, store)
...     [(s.camera, s.day, s.image, s.rating) for s in sel.selected]
"""

from ._measures import NCC_MIN, load_work_image, photo_measures, reference_measures
from ._model import FEATURES, TreeClassifier, load_classifier, train_classifier
from ._rate import rate_photo, rate_site
from ._report import compare_with_labels, contact_sheet, read_labels
from ._rules import Rules, explain, rate_measures
from ._select import DailySelection, Gap, SelectedImage, select_daily, select_photos

__all__ = ["rate_site", "rate_photo", "select_daily", "select_photos", "DailySelection",
           "SelectedImage", "Gap", "Rules", "rate_measures", "explain", "load_work_image",
           "photo_measures", "reference_measures", "NCC_MIN", "FEATURES", "TreeClassifier",
           "load_classifier", "train_classifier", "compare_with_labels", "contact_sheet",
           "read_labels"]
