"""Benchmark: the store's live node-series layer (migration 5) on a long record.

A store at schema 4 with N nodes × D dates of series rows (default 16 000 × 300 = 4.8 M rows,
what a 20 px grid at 18 MP holds after ten months) is built with the store API and SQL, then
opened by this program, which migrates it to schema 5 (the ``series_time`` index,
``series_dates``, the ``node_series`` view): the migration's time and the file's growth. Then
the view is read as QGIS's temporal controller reads it — one date, through the filter QGIS
3.22 sends (``((time_utc >= …) AND (time_utc < …)) OR time_utc IS NULL``) — against the peer,
the same rows read from ``series`` joined with ``nodes`` in the store at schema 4 (before the
migration: no index on the dates, a scan of the record), and the whole view counted.

Usage: python benchmarks/bench_series_view.py [--nodes 16000] [--dates 300] [--dir DIR]
Prints a table and writes benchmarks/results/bench_series_view.json.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sqlite3
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def build_v4_store(path: Path, n_nodes: int, n_dates: int) -> list[str]:
    """A store at schema 4 with ``n_nodes`` × ``n_dates`` series rows; its times."""
    from diphorm.core.store import MIGRATIONS, Store
    from diphorm.core.store._monitoring import write_nodes

    with Store.open(path, crs="EPSG:32633", migrations=MIGRATIONS[:4]) as store:
        xyz = np.column_stack([500000 + np.arange(n_nodes) % 200 * 2.0,
                               4500000 + np.arange(n_nodes) // 200 * 2.0,
                               np.full(n_nodes, 100.0)])
        ones = np.ones(n_nodes, bool)
        write_nodes(store, "cam1", "e0", np.arange(n_nodes) * 20.0, np.zeros(n_nodes), xyz,
                    np.full(n_nodes, 30.0), np.full(n_nodes, 0.02), ones, ~ones, ~ones)
    t0 = dt.datetime(2024, 1, 1, 9, 30, tzinfo=dt.timezone.utc)
    times = [(t0 + dt.timedelta(days=d)).strftime("%Y-%m-%dT%H:%M:%SZ") for d in range(n_dates)]
    con = sqlite3.connect(path, isolation_level=None)
    con.execute("BEGIN")
    for d, t in enumerate(times):
        v = d * 0.1
        con.executemany(
            "INSERT INTO series (camera, node_id, epoch, time_utc, day, de_mm, dn_mm, dz_mm, "
            "mag_mm, sigma_mm, vel_mm_d, interpolated, restart, status, pairing) VALUES "
            "('cam1', ?, 'e0', ?, ?, ?, ?, ?, ?, 0.5, 0.1, 0, 0, 'ok', 'network')",
            ((k, t, t[:10], v, -v, 0.0, v * 1.4142) for k in range(n_nodes)))
    con.execute("COMMIT")
    con.close()
    return times


def _timed(fn, repeat: int = 3):
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, default=16000)
    ap.add_argument("--dates", type=int, default=300)
    ap.add_argument("--dir", type=Path, default=None, help="scratch folder (default: a "
                    "temporary one)")
    a = ap.parse_args(argv)
    from diphorm.core.store import Store

    with tempfile.TemporaryDirectory(dir=a.dir) as tmp:
        path = Path(tmp) / "diphorm.gpkg"
        t = time.perf_counter()
        times = build_v4_store(path, a.nodes, a.dates)
        build_s = time.perf_counter() - t
        size4 = path.stat().st_size
        day = times[len(times) // 2][:10]
        nxt = (dt.date.fromisoformat(day) + dt.timedelta(days=1)).isoformat()
        con = sqlite3.connect(path)
        peer_s, peer_n = _timed(lambda: len(con.execute(
            "SELECT s.*, n.geom FROM series s JOIN nodes n ON n.camera = s.camera AND "
            "n.epoch = s.epoch AND n.node_id = s.node_id WHERE s.time_utc >= ? AND "
            "s.time_utc < ?", (f"{day}T00", f"{nxt}T00")).fetchall()))
        con.close()
        t = time.perf_counter()
        Store.open(path, crs="EPSG:32633").close()
        migrate_s = time.perf_counter() - t
        size5 = path.stat().st_size
        qgis = (f"((time_utc >= '{day}T00:00:00.000') AND (time_utc < '{nxt}T00:00:00.000')) "
                "OR (time_utc IS NULL)")
        con = sqlite3.connect(path)
        view_s, view_n = _timed(lambda: len(con.execute(
            f"SELECT * FROM node_series WHERE {qgis}").fetchall()))
        count_s, count = _timed(lambda: con.execute(
            "SELECT count(*) FROM node_series").fetchone()[0], repeat=1)
        plan = [r[3] for r in con.execute(f"EXPLAIN QUERY PLAN SELECT * FROM node_series "
                                          f"WHERE {qgis}")]
        con.close()
    assert view_n == peer_n == a.nodes and count == a.nodes * a.dates
    res = {"nodes": a.nodes, "dates": a.dates, "rows": a.nodes * a.dates,
           "build_v4_s": build_s, "migrate_s": migrate_s, "size_v4_mb": size4 / 1e6,
           "size_v5_mb": size5 / 1e6, "one_date_view_s": view_s, "one_date_peer_s": peer_s,
           "count_view_s": count_s, "plan": plan}
    print(f"series rows {res['rows']:,} ({a.nodes} nodes × {a.dates} dates)")
    print(f"{'migration 4 → 5':<34}{migrate_s:8.2f} s   file {size4 / 1e6:.0f} → "
          f"{size5 / 1e6:.0f} MB")
    print(f"{'one date through the view (QGIS)':<34}{view_s:8.3f} s   {view_n} rows")
    print(f"{'one date, schema 4 (peer)':<34}{peer_s:8.3f} s   "
          f"ratio peer/view {peer_s / view_s:.0f}")
    print(f"{'count of the whole view':<34}{count_s:8.2f} s   {count:,} rows")
    print("plan:", "; ".join(plan))
    out = HERE / "results" / "bench_series_view.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
