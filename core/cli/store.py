"""``diphorm store``: the site's store — its schema version, its tables, a copy to another store.

Example::

    diphorm store info site/
    diphorm store migrate site/
    diphorm store copy site/ --to "postgresql:///?service=centre"
    diphorm store copy site/ --store "postgresql:///?service=centre" --to backup.gpkg
"""

from __future__ import annotations

import time
from pathlib import Path

from ..errors import ConfigError

NAMES = ("store",)


def register(subparsers, common) -> None:
    from ._sitearg import add_site_argument

    p = subparsers.add_parser(
        "store", help="the site's store: info, migrate, copy (GeoPackage ↔ PostGIS)",
        description=(
            "The site's store is SITE/diphorm.gpkg, or the site's schema in a shared "
            "PostgreSQL + PostGIS database when site.toml has [store] url (or --store URL "
            "is given). Example: diphorm store copy site/ --to "
            "'postgresql:///?service=centre'"))
    sub = p.add_subparsers(dest="store_command", metavar="ACTION")
    sub.required = True

    i = sub.add_parser("info", parents=[common], help="where the store is, its schema "
                       "version and the rows of each table",
                       description="Where the site's store is, its schema version, and the "
                                   "rows of each table. Example: diphorm store info site/")
    add_site_argument(i)
    i.set_defaults(run=info_command, command="store info")

    m = sub.add_parser("migrate", parents=[common], help="bring the store to the latest schema",
                       description=(
                           "Create the site's store if it is missing and apply the schema "
                           "migrations it lacks (each in its own transaction; every command "
                           "that opens the store does this too); print the versions before "
                           "and after. Example: diphorm store migrate site/ --store "
                           "'postgresql:///?service=centre'"))
    add_site_argument(m)
    m.set_defaults(run=migrate_command, command="store migrate")

    c = sub.add_parser("copy", parents=[common], help="copy the record to a new store "
                       "(GeoPackage → PostGIS or back)",
                       description=(
                           "Copy every table of the site's store into a new, empty store: a "
                           "PostGIS URL (the site's schema in that database; --schema to name "
                           "another) or a .gpkg file. One transaction: a failed copy leaves the "
                           "target empty. Then set [store] url in site.toml to use the copy. "
                           "Example: diphorm store copy site/ --to "
                           "'postgresql:///?service=centre'"))
    add_site_argument(c)
    c.add_argument("--to", required=True, metavar="URL|FILE.gpkg",
                   help="the target: postgresql:///?service=NAME, or a GeoPackage file")
    c.add_argument("--schema", metavar="NAME",
                   help="schema of a PostGIS target (default: the site's [store] schema, else "
                        "diphorm_ + the site name)")
    c.set_defaults(run=copy_command, command="store copy")


def _open(site, create: bool):
    from ..store import open_site_store

    return open_site_store(site, create=create)


def info_command(args):
    from . import CommandResult
    from ._sitearg import load_site_arg

    site = load_site_arg(args, check_files=False)
    with _open(site, create=False) as store:
        from ..store._copy import record_tables

        rows = {t: int(store.query(f"SELECT count(*) FROM {t}")[0][0])
                for t in record_tables(store)}
        s = {"backend": store.backend, "store": store.location,
             "schema_version": store.schema_version, "crs": store.crs, "tables": rows}
    lines = [f"{s['store']} ({s['backend']}), schema {s['schema_version']}, crs {s['crs']}"]
    lines += [f"  {t:<16} {n:>10}" for t, n in rows.items()]
    return CommandResult(summary=s, text="\n".join(lines))


def migrate_command(args):
    from ..store import latest_version
    from . import CommandResult
    from ._sitearg import load_site_arg

    site = load_site_arg(args, check_files=False)
    with _open(site, create=True) as store, store.exclusive("store migrate"):
        s = {"store": store.location, "backend": store.backend, "from": store.migrated_from,
             "to": store.schema_version, "latest": latest_version()}
    what = ("already at the latest schema" if s["from"] == s["to"]
            else f"migrated from schema {s['from']} to {s['to']}")
    return CommandResult(summary=s, text=f"{s['store']}: {what} (latest {s['latest']})")


def _target(site, to: str, schema: str | None):
    """The target store of a copy, opened (created) in the site CRS."""
    from ..store import Store, check_url, is_postgis_url, schema_for

    if is_postgis_url(to):
        check_url(to, "--to")
        return Store.open_postgis(to, schema or schema_for(site), crs=site.crs)
    if schema:
        raise ConfigError("--schema is for a PostGIS target; --to names a GeoPackage file")
    path = Path(to)
    if path.suffix.lower() != ".gpkg":
        raise ConfigError(f"--to {to}: give a PostGIS URL (postgresql:///?service=NAME) or a "
                          "file ending in .gpkg")
    return Store.open(path, crs=site.crs)


def copy_command(args):
    from ..store import copy_store
    from . import CommandResult, Progress
    from ._sitearg import load_site_arg

    site = load_site_arg(args, check_files=False)
    t0 = time.perf_counter()
    with _open(site, create=False) as src, _target(site, args.to, args.schema) as dst:
        if src.location == dst.location:
            raise ConfigError(f"--to is the site's own store ({src.location}): give another")
        with dst.exclusive("store copy"):
            counts = copy_store(src, dst, progress=Progress("copy", quiet=args.quiet))
        s = {"from": src.location, "to": dst.location, "tables": counts,
             "rows": sum(counts.values()), "seconds": round(time.perf_counter() - t0, 3)}
    return CommandResult(summary=s, text=(
        f"copied {s['rows']} rows of {len(counts)} tables from {s['from']} to {s['to']} in "
        f"{s['seconds']:.1f} s"))
