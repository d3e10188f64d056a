"""``diphorm rate SITE``: rate the catalogued photos 1–5 with a reason (issue 8, paper §2.2)."""

from __future__ import annotations

import argparse

from . import CommandResult, Progress
from ._sitearg import add_site_argument, site_and_store

DESCRIPTION = """\
Rate every ingested photo not yet rated (all with --force) on the paper's scale: 1 = unusable
(rain, snow, fog, glare, darkness, obstruction), 2-5 usable, graded down by shadows (large 2,
slight 3), haze and softness. The reason is one of ok, fog, haze, snow, rain, darkness, glare,
shadow, obstruction, blur; the measures it was decided on are stored with it (table ratings).
The method is [quality].method: "rules" (default, thresholds in [quality.rules]), "model"
(the JSON of `diphorm quality train`) or "onnx" (a user-supplied classifier).

examples:
  diphorm rate /data/sites/perarolo
  diphorm rate sample_project/site --force --json
"""


def register(subparsers, common) -> None:
    p = subparsers.add_parser("rate", parents=[common], description=DESCRIPTION,
                              help="rate the catalogued photos 1-5 with a reason",
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_site_argument(p)
    p.add_argument("--force", action="store_true", help="rate every photo again")
    p.set_defaults(run=run)


def run(args) -> CommandResult:
    from collections import Counter

    from ..quality import rate_site

    with site_and_store(args) as (site, store):
        rated = rate_site(site, store, force=args.force,
                          progress=Progress("rate", quiet=args.quiet))
    images = [dict(image=r["image"], camera=r["camera"], time=r["time"], rating=r["rating"],
                   reason=r["reason"], method=r["method"], measures=r["measures"])
              for r in rated]
    hist = Counter(f"{r['rating']} {r['reason']}" for r in rated)
    text = f"{len(rated)} photos rated" + "".join(
        f"\n  {k}: {v}" for k, v in sorted(hist.items()))
    return CommandResult(summary=dict(images=images), text=text)
