"""Compare two sites' stores (``diphorm.gpkg``) table by table, value by value.

What a change that must not change any result is checked with: the same snapshot run once with
each code, then ``python benchmarks/compare_stores.py A/diphorm.gpkg B/diphorm.gpkg``. Row ids
(``id``, ``fid``) are left out, and a pair id is replaced by the pair's camera, photos and
settings (the ids follow the order in which the units completed); the columns that hold the
time or the command of a run are left out (listed in the output). Floats are compared exactly
(``--tol REL`` allows a relative difference and prints the largest). Exit status 1 when a table
differs.
"""

from __future__ import annotations

import argparse
import sqlite3
import sys

#: Columns that differ from one run to the next whatever the code (times, the command line).
VOLATILE = {"runs": {"started_utc", "ended_utc", "summary", "version", "command"},
            "pairs": {"seconds", "computed_utc"}, "images": {"ingested_utc"},
            "ratings": {"rated_utc"}, "selections": {"selected_utc"},
            "gpkg_contents": {"last_change"}, "alerts": {"notified_utc", "created_utc"},
            "run_events": {"run_id"}, "diphorm_migrations": {"applied_utc"}}


def _rows(con, table):
    cols = [r[1] for r in con.execute(f'PRAGMA table_info("{table}")')]
    keep = [c for c in cols if c not in ("id", "fid") and c not in VOLATILE.get(table, ())]
    sel = ", ".join(f't."{c}"' for c in keep)
    if "pair_id" in keep:
        sel = sel.replace('t."pair_id"', "p.camera || '|' || p.ref_image || '|' || "
                                         "p.later_image || '|' || p.settings")
        q = f'SELECT {sel} FROM "{table}" t JOIN pairs p ON p.id = t.pair_id'
    else:
        q = f'SELECT {sel} FROM "{table}" t'
    rows = con.execute(q).fetchall()
    return keep, sorted(rows, key=lambda r: tuple((x is None, type(x).__name__, x if x is not None
                                                   else 0) for x in r))


def compare(a: str, b: str, tol: float = 0.0, out=print) -> int:
    """Print each table's verdict; return the number of tables that differ."""
    ca, cb = sqlite3.connect(a), sqlite3.connect(b)
    names = [{r[0] for r in c.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
             for c in (ca, cb)]
    bad = 0
    if names[0] != names[1]:
        out(f"tables in one store only: {sorted(names[0] ^ names[1])}")
        bad += 1
    for t in sorted(names[0] & names[1]):
        if t == "sqlite_sequence" or t.startswith("rtree_"):
            continue
        ka, ra = _rows(ca, t)
        kb, rb = _rows(cb, t)
        if ka != kb or len(ra) != len(rb):
            same = "the same" if ka == kb else "differ"
            out(f"{t}: {len(ra)} against {len(rb)} rows (columns {same})")
            bad += 1
            continue
        n_diff, worst = 0, 0.0
        for x, y in zip(ra, rb):
            if x == y:
                continue
            for c, u, v in zip(ka, x, y):
                if u == v:
                    continue
                if isinstance(u, float) and isinstance(v, float) and \
                        abs(u - v) <= tol * max(1.0, abs(u)):
                    worst = max(worst, abs(u - v))
                    continue
                n_diff += 1
                if n_diff <= 5:
                    out(f"  {t}.{c}: {u!r} != {v!r}")
        cols = {r[1] for r in ca.execute(f'PRAGMA table_info("{t}")')}
        left = sorted(VOLATILE.get(t, set()) & cols)
        out(f"{t}: {len(ra)} rows, " + ("EQUAL" if not n_diff else f"{n_diff} values differ")
            + (f" (largest difference within the tolerance {worst:.3g})" if worst else "")
            + (f"; left out: {', '.join(left)}" if left else ""))
        bad += bool(n_diff)
    out("STORES EQUAL" if not bad else f"{bad} TABLES DIFFER")
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--tol", type=float, default=0.0, help="relative tolerance of floats")
    args = ap.parse_args(argv)
    return 1 if compare(args.a, args.b, args.tol) else 0


if __name__ == "__main__":
    sys.exit(main())
