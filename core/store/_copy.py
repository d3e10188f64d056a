"""Copying a site's record between stores: GeoPackage → PostGIS and back (``diphorm store copy``).

Every table of the record is copied row by row with its ids (so the foreign keys hold), in one
transaction of the target: a copy that fails leaves the target as it was. The points are
re-encoded (GeoPackage blob ↔ EWKB) in the target's spatial reference id; the target keeps its
own migrations table and CRS entries. The target must be empty (a new store).
"""

from __future__ import annotations

from ..errors import ConfigError
from ._series_layer import record_series_dates, series_layer_changed

__all__ = ["copy_store", "record_tables"]

#: Parents before children (foreign keys); tables not named here follow, by name.
_ORDER = ("runs", "images", "ratings", "selections", "gaps", "pairs", "pair_nodes",
          "camera_motion", "nodes", "series", "run_events", "alerts", "collapses")
#: Rows per read of a large table (keyset paging on its id).
_PAGE = 20000
#: ``diphorm_meta`` keys a store writes for itself.
_OWN_META = {"crs", "srs_id"}


def record_tables(store) -> list[str]:
    """The tables of the record in copy order (the back end's registries, the migrations
    table and ``series_dates``, which a GeoPackage store derives from ``series``, left out)."""
    names = [t for t in store.tables() if not t.startswith(("gpkg_", "rtree_", "sqlite_"))
             and t not in ("diphorm_migrations", "spatial_ref_sys", "series_dates")]
    first = [t for t in _ORDER if t in names]
    return first + sorted(set(names) - set(first))


def _id_column(cols) -> str | None:
    return next((c for c in ("id", "fid") if c in cols), None)


def _rows(store, table: str, cols: list[str]):
    """The rows of ``table`` (tuples in ``cols`` order), a page at a time."""
    key = _id_column(cols)
    sel = ", ".join(cols)
    if key is None:
        yield from (tuple(r) for r in store.query(f"SELECT {sel} FROM {table}"))
        return
    last = None
    while True:
        where = "" if last is None else f" WHERE {key} > ?"
        page = store.query(f"SELECT {sel} FROM {table}{where} ORDER BY {key} LIMIT {_PAGE}",
                           () if last is None else (last,))
        if not page:
            return
        yield from (tuple(r) for r in page)
        last = page[-1][cols.index(key)]


def copy_store(src, dst, progress=None) -> dict:
    """Copy the record of store ``src`` into the new store ``dst`` (either back end).

    Parameters
    ----------
    src, dst : Store
        Open stores at the same schema version, in the same CRS; ``dst`` holds no record.
    progress : callable, optional
        Percentage 0–100 (per table copied).

    Returns
    -------
    dict
        ``{table: rows copied}``.

    Raises
    ------
    ConfigError
        Different schema versions or CRSs; ``dst`` already holds a record.
    """
    from ..crs import same_crs
    from ._dialect import decode_point, point_geometry, update_extent

    if src.schema_version != dst.schema_version:
        raise ConfigError(f"{src.location} is at schema {src.schema_version}, {dst.location} at "
                          f"{dst.schema_version}: run `diphorm store migrate` on the older one")
    if src.crs and dst.crs and not same_crs(src.crs, dst.crs):
        raise ConfigError(f"{src.location} holds coordinates in {src.crs}, {dst.location} in "
                          f"{dst.crs}: copy into a store of the same CRS")
    tables = record_tables(src)
    held = [t for t in record_tables(dst) if t != "diphorm_meta"
            and dst.query(f"SELECT 1 FROM {t} LIMIT 1")]
    if held:
        raise ConfigError(f"{dst.location} already holds a record (table {held[0]}): copy into "
                          "a new store (another file or schema), or remove that one first")
    counts = {}
    sid = dst.srs_id if dst.srs_id is not None else -1
    with dst.transaction() as conn:
        for n, table in enumerate(tables):
            have = set(dst.columns(table))
            cols = [c for c in src.columns(table) if c in have]
            if table == "diphorm_meta":
                cols = [c for c in cols if c != "id"]
            geom = cols.index("geom") if "geom" in cols else None
            sql = (f"INSERT INTO {table} ({', '.join(cols)}) VALUES "
                   f"({', '.join('?' for _ in cols)})")
            batch, total = [], 0
            for row in _rows(src, table, cols):
                if table == "diphorm_meta" and row[cols.index("key")] in _OWN_META:
                    continue
                if geom is not None and row[geom] is not None:
                    p = decode_point(row[geom])
                    row = row[:geom] + (point_geometry(conn, *p, sid),) + row[geom + 1:]
                batch.append(row)
                if len(batch) >= _PAGE:
                    conn.executemany(sql, batch)
                    total += len(batch)
                    batch = []
            conn.executemany(sql, batch)
            counts[table] = total + len(batch)
            if progress is not None:
                progress(100.0 * (n + 1) / len(tables))
        _after_copy(dst, conn, tables, update_extent)
    return counts


def _after_copy(dst, conn, tables, update_extent) -> None:
    """The target's own bookkeeping: identity counters (PostGIS), the node extent and the
    series' dates (GeoPackage)."""
    for table in tables:
        key = _id_column(dst.columns(table))
        if key is None:
            continue
        if dst.backend == "postgis":
            seq = conn.execute("SELECT pg_get_serial_sequence(?, ?)", (table, key)).fetchone()[0]
            if seq is not None:
                conn.execute(f"SELECT setval(?, coalesce((SELECT max({key}) FROM {table}), 0) "
                             "+ 1, false)", (seq,))
    if "nodes" in tables:
        ext = conn.execute("SELECT min(x), min(y), max(x), max(y) FROM nodes").fetchone()
        if ext[0] is not None:
            update_extent(conn, "nodes", *ext)
            series_layer_changed(conn, ext)
    if "series" in tables:
        record_series_dates(conn)
