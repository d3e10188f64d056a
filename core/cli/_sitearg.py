"""The ``SITE`` argument of the daily commands: a site folder or its ``site.toml``, and
``--store URL``, the store to use instead of the one ``site.toml`` names."""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import sys

STORE_HELP = ("the site's store: a PostGIS URL (postgresql:///?service=NAME; no password: use a "
              "service file, ~/.pgpass or PGPASSWORD) or 'gpkg' for SITE/diphorm.gpkg "
              "(default: [store] of site.toml, else the GeoPackage)")


def add_site_argument(parser) -> None:
    parser.add_argument("site", metavar="SITE", help="site folder or its site.toml")
    parser.add_argument("--store", metavar="URL", help=STORE_HELP)


def with_store_option(site, url: str | None):
    """``site`` with its ``[store] url`` replaced by ``url`` (``"gpkg"``: the GeoPackage)."""
    if url is None:
        return site
    store = dict(site.store)
    if url == "gpkg":
        store.pop("url", None)
    else:
        from ..store import check_url

        check_url(url, "--store")
        store["url"] = url
    return dataclasses.replace(site, store=store)


def load_site_arg(args, check_files: bool = True):
    """The site of ``args.site``, with ``--store`` applied."""
    from ..site import load_site

    return with_store_option(load_site(args.site, check_files=check_files),
                             getattr(args, "store", None))


@contextlib.contextmanager
def site_and_store(args):
    """Load the site, open (create, migrate) its store; log warnings to stderr unless quiet."""
    from ..store import open_site_store

    site = load_site_arg(args)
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
