"""How the stored ratings compare with a person's labels, and a contact sheet of the photos."""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["read_labels", "compare_with_labels", "contact_sheet"]

REASONS = ("ok", "fog", "haze", "snow", "rain", "darkness", "glare", "shadow", "obstruction",
           "blur")


def read_labels(path) -> dict:
    """``image,rating,reason`` CSV (the synthetic site's ``truth/labels.csv``) → name → row."""
    p = Path(path)
    try:
        with open(p, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except OSError as exc:
        raise InputError(f"cannot read labels {p}: {exc}") from None
    out = {}
    for i, r in enumerate(rows, start=2):
        try:
            rating = int(r["rating"])
            name = r["image"]
        except (KeyError, TypeError, ValueError):
            raise InputError(f"{p}: line {i}: expected columns image,rating,reason with an "
                             f"integer rating") from None
        if not 1 <= rating <= 5:
            raise InputError(f"{p}: line {i}: rating {rating} is not in 1-5")
        out[name] = dict(rating=rating, reason=(r.get("reason") or "").strip() or "ok")
    return out


def compare_with_labels(rated: list[dict], labels: dict) -> dict:
    """Accuracy figures and confusion matrices of ``rated`` (image, rating, reason) vs labels.

    ``usable_accuracy``: share with (rating ≥ 2) right; ``reason_accuracy_unusable``: share
    of the labelled-unusable photos rated unusable with the right reason; ``within_one_usable``:
    share of the labelled-usable photos rated within ±1; ``rating_confusion[i][j]``: photos
    labelled i+1 rated j+1; ``usable_confusion`` [[unusable→unusable, unusable→usable],
    [usable→unusable, usable→usable]]; ``reason_confusion``: label reason → rated reason →
    count, over the labelled-unusable photos.
    """
    pairs = [(labels[r["image"]], r) for r in rated if r["image"] in labels]
    if not pairs:
        raise InputError("none of the rated photos is in the labels (compare the 'image' "
                         "column with the photo names)")
    n = len(pairs)
    cm = np.zeros((5, 5), int)
    uc = np.zeros((2, 2), int)
    reason_cm: dict = {}
    unusable = usable = reason_ok = within = 0
    mistakes = []
    for lab, r in pairs:
        cm[lab["rating"] - 1, r["rating"] - 1] += 1
        uc[int(lab["rating"] >= 2), int(r["rating"] >= 2)] += 1
        if lab["rating"] == 1:
            unusable += 1
            reason_cm.setdefault(lab["reason"], Counter())[r["reason"]] += 1
            reason_ok += int(r["rating"] == 1 and r["reason"] == lab["reason"])
        else:
            usable += 1
            within += int(abs(r["rating"] - lab["rating"]) <= 1)
        if (lab["rating"] >= 2) != (r["rating"] >= 2) or (
                lab["rating"] == 1 and r["reason"] != lab["reason"]):
            mistakes.append(dict(image=r["image"], label=f"{lab['rating']} {lab['reason']}",
                                 rated=f"{r['rating']} {r['reason']}"))
    return dict(
        photos=n,
        usable_accuracy=round((uc[0, 0] + uc[1, 1]) / n, 4),
        reason_accuracy_unusable=round(reason_ok / unusable, 4) if unusable else None,
        within_one_usable=round(within / usable, 4) if usable else None,
        labelled_unusable=unusable, labelled_usable=usable,
        usable_confusion=uc.tolist(), rating_confusion=cm.tolist(),
        reason_confusion={k: dict(v) for k, v in sorted(reason_cm.items())},
        mistakes=mistakes)


def contact_sheet(site, rated: list[dict], out_path, labels: dict | None = None,
                  thumb_px: int = 200, columns: int = 8) -> Path:
    """A PNG of every rated photo with its rating and reason (and the label when given)."""
    import cv2

    if not rated:
        raise InputError("no rated photos: run `diphorm rate` first")
    thumbs = []
    for r in rated:
        data = np.fromfile(str(site.root / r["path"]), np.uint8)
        img = cv2.imdecode(data, cv2.IMREAD_REDUCED_COLOR_4)
        if img is None:
            continue
        h = int(round(thumb_px * img.shape[0] / img.shape[1]))
        t = cv2.resize(img, (thumb_px, h), interpolation=cv2.INTER_AREA)
        band = np.full((34, thumb_px, 3), 255, np.uint8)
        colour = (0, 0, 200) if r["rating"] == 1 else (0, 120, 0)
        cv2.putText(band, f"{r['rating']} {r['reason']}", (4, 14), cv2.FONT_HERSHEY_SIMPLEX,
                    0.45, colour, 1, cv2.LINE_AA)
        lab = (labels or {}).get(r["name"])
        sub = r["name"][-19:] if lab is None else f"label {lab['rating']} {lab['reason']}"
        cv2.putText(band, sub, (4, 29), cv2.FONT_HERSHEY_SIMPLEX, 0.35, (60, 60, 60), 1,
                    cv2.LINE_AA)
        thumbs.append(np.vstack([t, band]))
    h = max(t.shape[0] for t in thumbs)
    thumbs = [np.vstack([t, np.full((h - t.shape[0], thumb_px, 3), 255, np.uint8)])
              for t in thumbs]
    while len(thumbs) % columns:
        thumbs.append(np.full_like(thumbs[0], 255))
    sheet = np.vstack([np.hstack(thumbs[i:i + columns]) for i in range(0, len(thumbs), columns)])
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name("." + out.name + ".tmp.png")
    cv2.imwrite(str(tmp), sheet)
    tmp.replace(out)
    return out
