"""``diphorm ingest SITE``: fetch new photos from the site's sources (issue 8, paper §2.2)."""

from __future__ import annotations

import argparse

from ..errors import InputError
from . import CommandResult, Progress
from ._sitearg import add_site_argument, site_and_store

DESCRIPTION = """\
Copy every new photo of every [[sources]] entry of the site (a folder, an FTP/FTPS server)
into images/<camera>/ and catalogue it in the site's store (diphorm.gpkg, table images):
capture time (EXIF, else the source's time_pattern), size, SHA-256. A photo already
catalogued with the same name and size is not fetched again. Corrupt, truncated, wrong-size,
time-less or future photos go to quarantine/<camera>/ with their reason. FTP credentials come
from DIPHORM_FTP_USER / DIPHORM_FTP_PASSWORD (or the source's `env` prefix) or ~/.netrc.
Exit status 2 when a source or a photo could not be fetched (the next run retries).

examples:
  diphorm ingest /data/sites/perarolo
  diphorm ingest sample_project/site --json
"""


def register(subparsers, common) -> None:
    p = subparsers.add_parser("ingest", parents=[common], description=DESCRIPTION,
                              help="fetch new photos from the site's sources into its catalogue",
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    add_site_argument(p)
    p.set_defaults(run=run)


def run(args) -> CommandResult:
    from ..acquisition import ingest_site

    with site_and_store(args) as (site, store):
        report = ingest_site(site, store, progress=Progress("ingest", quiet=args.quiet))
    s = report.to_dict()
    text = (f"{len(report.new)} new, {report.skipped} already catalogued, "
            f"{len(report.quarantined)} quarantined, {len(report.refused)} refused")
    for q in report.quarantined:
        text += f"\n  quarantined {q['camera']}/{q['name']}: {q['reason']}"
    if report.errors:
        first = report.errors[0]["error"]
        raise InputError(f"{len(report.errors)} fetch error(s) ({text}); first: {first}",
                         details="\n".join(e["error"] for e in report.errors))
    return CommandResult(summary=s, text=text)
