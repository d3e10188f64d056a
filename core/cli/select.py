"""``diphorm select SITE``: the best photo(s) of each camera and local day (paper §2.2)."""

from __future__ import annotations

import argparse

from . import CommandResult
from ._sitearg import add_site_argument, site_and_store

DESCRIPTION = """\
Keep, per camera and local day, the best-rated photo(s) with a rating >= [quality].min_rating
(default 2); among equal ratings the one taken at the time of day closest to the previous
selected photo (the same light from day to day); [quality].select chooses another rule
(rating_light, time, light; docs/site_toml.md). [quality].per_day photos per day (default 1).
A day with no usable photo is a gap with the reasons of its photos. Written to the tables
selections and gaps of the site's store; a second run gives the same rows.

examples:
  diphorm select /data/sites/perarolo
  diphorm select sample_project/site --json
"""


def register(subparsers, common) -> None:
    p = subparsers.add_parser("select", parents=[common], description=DESCRIPTION,
                              help="select the best photo(s) of each camera and day",
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_site_argument(p)
    p.set_defaults(run=run)


def run(args) -> CommandResult:
    from ..quality import select_daily

    with site_and_store(args) as (site, store):
        sel = select_daily(site, store)
    selected = [dict(camera=s.camera, day=s.day, image=s.image, rating=s.rating, rank=s.rank,
                     time=s.time_utc) for s in sel.selected]
    gaps = [g.to_dict() for g in sel.gaps]
    text = f"{len(selected)} photos selected, {len(gaps)} gap day(s)" + "".join(
        f"\n  gap {g['camera']} {g['day']}: {g['reasons']}" for g in gaps)
    return CommandResult(summary=dict(selected=selected, gaps=gaps,
                                      changed_days=sel.changed_days), text=text)
