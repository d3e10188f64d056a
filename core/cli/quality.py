"""``diphorm quality train|report``: a classifier from your own labels; ratings vs labels."""

from __future__ import annotations

import argparse

from ..errors import InputError
from . import CommandResult, Progress
from ._sitearg import add_site_argument, site_and_store

DESCRIPTION = """\
train   fit a classifier (scikit-learn random forest) on the rating measures of your own
        labelled photos (CSV image,rating,reason; the photos must be ingested in SITE), print
        its cross-validated accuracy and write it as JSON (no pickle: it loads without running
        code). Use it with [quality] method = "model", model = "quality/model.json".
report  compare the stored ratings with labels (confusion matrices, accuracies) and write a
        contact sheet PNG of the photos with their rating and reason.

examples:
  diphorm quality train my_labels.csv --site /data/sites/perarolo
  diphorm quality report sample_project/site --labels sample_project/site/truth/labels.csv
"""


def register(subparsers, common) -> None:
    p = subparsers.add_parser("quality", parents=[common], description=DESCRIPTION,
                              help="train a quality classifier; compare ratings with labels",
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="quality_command", metavar="ACTION")
    sub.required = True
    t = sub.add_parser("train", parents=[common], help="fit a classifier on your labels")
    t.add_argument("labels", metavar="LABELS.csv", help="CSV with columns image,rating,reason")
    t.add_argument("--site", required=True, help="site folder or its site.toml")
    t.add_argument("--out", default=None,
                   help="model JSON to write (default SITE/quality/model.json)")
    t.add_argument("--trees", type=int, default=40, help="trees of the forest (40)")
    t.add_argument("--max-depth", type=int, default=8, help="depth of each tree (8)")
    t.set_defaults(run=run_train)
    r = sub.add_parser("report", parents=[common], help="ratings vs labels, contact sheet")
    add_site_argument(r)
    r.add_argument("--labels", default=None,
                   help="CSV image,rating,reason (default: the site's [truth].labels if any)")
    r.add_argument("--sheet", default=None,
                   help="contact sheet PNG (default SITE/products/quality/contact_sheet.png)")
    r.set_defaults(run=run_report)


def run_train(args) -> CommandResult:
    import json
    from pathlib import Path

    from ..quality import rate_site, read_labels, train_classifier
    from ..store._acquisition import rated_images

    labels = read_labels(args.labels)
    with site_and_store(args) as (site, store):
        rate_site(site, store, progress=Progress("measures", quiet=args.quiet))
        rows = [dict(measures=r["measures"], **labels[r["name"]])
                for r in rated_images(store) if r["name"] in labels]
    if not rows:
        raise InputError(f"{args.labels}: none of its photos is in the catalogue of "
                         f"{site.root} (ingest them with `diphorm ingest` first)")
    doc = train_classifier(rows, n_trees=args.trees, max_depth=args.max_depth)
    out = Path(args.out) if args.out else site.root / "quality" / "model.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name("." + out.name + ".tmp")
    tmp.write_text(json.dumps(doc))
    tmp.replace(out)
    rep = doc["report"]
    text = (f"trained on {rep['photos']} labelled photos ({len(labels) - rep['photos']} "
            f"labels not in the catalogue); cross-validated: rating "
            f"{rep.get('rating_cv_accuracy')}, usable {rep.get('usable_cv_accuracy')}, "
            f"reason {rep.get('reason_cv_accuracy')}; wrote {out}")
    return CommandResult(summary=dict(model=str(out), report=rep), text=text)


def run_report(args) -> CommandResult:
    from pathlib import Path

    from ..quality import compare_with_labels, contact_sheet, read_labels
    from ..store._acquisition import rated_images

    with site_and_store(args) as (site, store):
        rows = rated_images(store)
        labels_path = args.labels or ((site.truth or {}).get("labels") and
                                      site.root / site.truth["labels"])
        labels = read_labels(labels_path) if labels_path else None
        rated = [dict(image=r["name"], rating=r["rating"], reason=r["rating_reason"],
                      path=r["path"], name=r["name"]) for r in rows]
        sheet = Path(args.sheet) if args.sheet else (
            site.root / "products" / "quality" / "contact_sheet.png")
        contact_sheet(site, rated, sheet, labels=labels)
    summary = dict(photos=len(rated), contact_sheet=str(sheet))
    text = f"{len(rated)} rated photos; contact sheet {sheet}"
    if labels is not None:
        cmp = compare_with_labels(rated, labels)
        summary.update(cmp)
        text += (f"\nusable/unusable right: {cmp['usable_accuracy']:.1%}; reason right on "
                 f"the unusable: {cmp['reason_accuracy_unusable']}; within ±1 on the usable: "
                 f"{cmp['within_one_usable']}\nrating confusion (rows: label 1-5, columns: "
                 f"rated 1-5):\n" + "\n".join("  " + " ".join(f"{v:4d}" for v in row)
                                             for row in cmp["rating_confusion"]))
    return CommandResult(summary=summary, text=text)
