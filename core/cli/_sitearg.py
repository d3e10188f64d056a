"""The ``SITE`` argument of the daily commands: a site folder or its ``site.toml``."""

from __future__ import annotations

import contextlib
import logging
import sys


def add_site_argument(parser) -> None:
    parser.add_argument("site", metavar="SITE", help="site folder or its site.toml")


@contextlib.contextmanager
def site_and_store(args):
    """Load the site, open (create, migrate) its store; log warnings to stderr unless quiet."""
    from ..site import load_site
    from ..store import open_site_store

    site = load_site(args.site)
    handler = None
    if not args.quiet:
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
        logging.getLogger("diphorm").addHandler(handler)
    try:
        with open_site_store(site) as store:
            yield site, store
    finally:
        if handler is not None:
            logging.getLogger("diphorm").removeHandler(handler)
