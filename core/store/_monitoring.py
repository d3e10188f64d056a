"""The monitoring run's tables (store migration 3): camera motion, pairs, nodes, series.

* ``pairs`` — one row per computed pair of one camera (its two photos, the settings it was
  computed with, its outcome); ``UNIQUE(camera, ref_image, later_image, settings)`` is what
  makes a second run do nothing.
* ``pair_nodes`` — every node of every pair: pixel displacement, NCC, σ, status, and the 3D
  displacement (mm) on the depth map of the pair's surface epoch.
* ``camera_motion`` — the camera motion measured on the stable anchors of each pair.
* ``nodes`` — the Eulerian node grid of each camera and surface epoch as a PointZ layer in the
  site CRS (QGIS opens it directly); ``series`` — the cumulative time series of every node,
  related to ``nodes`` by ``(camera, node_id)``.
* ``run_events`` — gaps, failures and warnings of each run, with their reasons.
"""

from __future__ import annotations

import sqlite3

from ._dialect import (
    has_table,
    insert_id,
    point_geometry,
    register_attributes,
    register_points,
    update_extent,
    upsert,
)
from ._series_layer import record_series_dates, series_layer_changed

__all__ = ["migration_v3"]


def _script(conn: sqlite3.Connection, sql: str) -> None:
    """Run ``;``-separated statements inside the open transaction (``executescript`` would
    commit it first). Comments start with ``--`` and hold no ``;``."""
    lines = [ln.split("--", 1)[0] for ln in sql.splitlines()]
    for stmt in "\n".join(lines).split(";"):
        if stmt.strip():
            conn.execute(stmt)


def migration_v3(conn: sqlite3.Connection) -> None:
    srs_row = conn.execute("SELECT value FROM diphorm_meta WHERE key = 'srs_id'").fetchone()
    srs_id = int(srs_row[0]) if srs_row is not None else -1
    _script(conn, """
    CREATE TABLE pairs (
        id INTEGER PRIMARY KEY,
        camera TEXT NOT NULL,
        ref_image TEXT NOT NULL,          -- file names as delivered
        later_image TEXT NOT NULL,
        ref_time_utc TEXT NOT NULL,
        later_time_utc TEXT NOT NULL,
        epoch TEXT,                       -- surface epoch of the projection
        settings TEXT NOT NULL,           -- hash of camera, surface, DIC/stabilise/projection
        status TEXT NOT NULL,             -- done | failed | rejected
        reason TEXT,
        n_nodes INTEGER, n_ok INTEGER, median_ncc REAL,
        seconds REAL,
        computed_utc TEXT NOT NULL,
        UNIQUE (camera, ref_image, later_image, settings));
    CREATE TABLE pair_nodes (
        id INTEGER PRIMARY KEY,
        pair_id INTEGER NOT NULL REFERENCES pairs(id) ON DELETE CASCADE,
        node_id INTEGER NOT NULL,
        u_px REAL, v_px REAL, ncc REAL, sigma_px REAL,
        status TEXT NOT NULL,
        de_mm REAL, dn_mm REAL, dz_mm REAL, sigma_mm REAL,
        UNIQUE (pair_id, node_id));
    CREATE TABLE camera_motion (
        id INTEGER PRIMARY KEY,
        pair_id INTEGER NOT NULL UNIQUE REFERENCES pairs(id) ON DELETE CASCADE,
        model TEXT NOT NULL,
        params TEXT,                      -- JSON
        n_used INTEGER, n_rejected INTEGER,
        residual_rms_px REAL,
        shift_px REAL,
        recalibrate INTEGER NOT NULL DEFAULT 0,
        warnings TEXT);                   -- JSON list
    CREATE TABLE nodes (
        fid INTEGER PRIMARY KEY,
        geom POINT,
        camera TEXT NOT NULL, epoch TEXT NOT NULL, node_id INTEGER NOT NULL,
        col REAL NOT NULL, row REAL NOT NULL,
        x REAL, y REAL, z REAL, theta_deg REAL, gsd_m REAL,
        in_aoi INTEGER NOT NULL, anchor INTEGER NOT NULL, control INTEGER NOT NULL,
        UNIQUE (camera, epoch, node_id));
    CREATE TABLE series (
        fid INTEGER PRIMARY KEY,
        camera TEXT NOT NULL, node_id INTEGER NOT NULL, epoch TEXT NOT NULL,
        time_utc TEXT NOT NULL, day TEXT NOT NULL,
        de_mm REAL, dn_mm REAL, dz_mm REAL, mag_mm REAL, sigma_mm REAL, vel_mm_d REAL,
        interpolated INTEGER NOT NULL, restart INTEGER NOT NULL,
        status TEXT NOT NULL,
        pairing TEXT NOT NULL,
        UNIQUE (camera, node_id, time_utc));
    CREATE INDEX series_camera_node ON series (camera, node_id);
    CREATE TABLE run_events (
        id INTEGER PRIMARY KEY,
        run_id INTEGER REFERENCES runs(id),
        camera TEXT, day TEXT,
        kind TEXT NOT NULL,               -- gap | failed | warning
        reason TEXT NOT NULL);
    """)
    register_attributes(conn, "pairs", "DIPHORM: the computed photo pairs of each camera")
    register_attributes(conn, "pair_nodes", "DIPHORM: node displacements of every pair")
    register_attributes(conn, "camera_motion", "DIPHORM: camera motion on the stable anchors")
    register_points(conn, "nodes", srs_id, description="DIPHORM: the Eulerian node grid "
                    "(camera, surface epoch) in the site CRS")
    register_attributes(conn, "series", "DIPHORM: cumulative displacement of every node "
                        "(related to nodes by camera, node_id)")
    register_attributes(conn, "run_events", "DIPHORM: gaps, failures and warnings of the runs")


# ---------------------------------------------------------------------------- the run's rows
# (the pipeline calls these; every SQL statement of the run is here)
import json as _json  # noqa: E402

import numpy as _np  # noqa: E402


def _f(a):
    """float or None (NaN → NULL) for SQLite."""
    a = float(a)
    return a if _np.isfinite(a) else None


def floats_or_none(a) -> list:
    """A column of Python floats, None where not finite (the store's NULL); what :func:`_f`
    gives element by element, for a whole array at once."""
    a = _np.asarray(a, dtype=_np.float64)
    o = a.astype(object)
    o[~_np.isfinite(a)] = None
    return o.tolist()


def done_pairs(store, camera: str, settings: str) -> dict:
    """``{(ref_image, later_image): (pair_id, status)}`` of a camera's computed pairs."""
    rows = store.query("SELECT id, ref_image, later_image, status FROM pairs WHERE camera = ? "
                       "AND settings = ?", (camera, settings))
    return {(r["ref_image"], r["later_image"]): (r["id"], r["status"]) for r in rows}


def write_pair(store, outcome, ref_time_utc: str, later_time_utc: str, settings: str,
               computed_utc: str) -> int:
    """Insert one pair's row, its node rows and its camera motion in one transaction.

    A pair already there with the same key is replaced (a failed pair computed again).
    """
    t = outcome.task
    s = outcome.summary()
    with store.transaction() as conn:
        conn.execute("DELETE FROM pairs WHERE camera = ? AND ref_image = ? AND later_image = ? "
                     "AND settings = ?", (t.camera_id, t.ref_image, t.later_image, settings))
        pid = insert_id(
            conn,
            "INSERT INTO pairs (camera, ref_image, later_image, ref_time_utc, later_time_utc, "
            "epoch, settings, status, reason, n_nodes, n_ok, median_ncc, seconds, computed_utc) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (t.camera_id, t.ref_image, t.later_image, ref_time_utc, later_time_utc, t.epoch,
             settings, outcome.status, outcome.reason or None, s["nodes"], s["ok"],
             s["median_ncc"], round(outcome.seconds, 3), computed_utc))
        if outcome.node_status is not None:
            # the rows built column by column (a pair at 18 MP has ~44 000 nodes)
            d = _np.asarray(outcome.d_mm)
            n = len(outcome.u)
            fl = floats_or_none
            conn.executemany(
                "INSERT INTO pair_nodes (pair_id, node_id, u_px, v_px, ncc, sigma_px, status, "
                "de_mm, dn_mm, dz_mm, sigma_mm) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                zip([pid] * n, range(n), fl(outcome.u), fl(outcome.v), fl(outcome.ncc),
                    fl(outcome.sigma), _np.asarray(outcome.node_status).astype(str).tolist(),
                    fl(d[:, 0]), fl(d[:, 1]), fl(d[:, 2]), fl(outcome.sigma_mm)))
        m = outcome.motion
        if m is not None:
            conn.execute(
                "INSERT INTO camera_motion (pair_id, model, params, n_used, n_rejected, "
                "residual_rms_px, shift_px, recalibrate, warnings) VALUES (?, ?, ?, ?, ?, ?, "
                "?, ?, ?)",
                (pid, m["model"], _json.dumps(m.get("params")), m.get("n_used"),
                 m.get("n_rejected"), _f(m.get("residual_rms_px", float("nan"))),
                 _f(m.get("shift_px", float("nan"))), int(bool(m.get("recalibrate"))),
                 _json.dumps(m.get("warnings", []))))
    return pid


def pair_node_arrays(outcome):
    """``(status (n,) str, d_mm (n, 3), sigma_mm (n,), ncc (n,))`` of one pair's outcome as
    :func:`pair_arrays` reads back the rows :func:`write_pair` wrote (NaN where the store has
    NULL), or None for an outcome without nodes."""
    if outcome.node_status is None:
        return None
    d = _np.array(outcome.d_mm, dtype=_np.float64)
    sig = _np.array(outcome.sigma_mm, dtype=_np.float64)
    ncc = _np.array(outcome.ncc, dtype=_np.float64)
    # ±inf is stored as NULL, read back as NaN
    for a in (d, sig, ncc):
        a[~_np.isfinite(a)] = _np.nan
    return _np.asarray(outcome.node_status).astype("U16"), d, sig, ncc


def pair_arrays(store, pair_ids, n_nodes: int, with_ncc: bool = False, known=None,
                cache_dir=None):
    """Stacked node arrays of pairs: ``(status (P, N) str, d_mm (P, N, 3), sigma_mm (P, N))``,
    and ``ncc (P, N)`` fourth when ``with_ncc``.

    ``known``: ``{pair id: (status, d_mm, sigma_mm, ncc)}`` of pairs at hand (those this run
    just wrote, from :func:`pair_node_arrays`): not read back. ``cache_dir``: a folder where
    each pair's arrays are kept once read (or known), named by what the pair row is (id,
    photos, settings, time computed): a pair's rows are never changed in place, so a later
    call loads the file instead of reading ~44 000 rows per pair at 18 MP from the store.
    :func:`coded_pair_arrays` gives the same with the statuses as codes (1 byte each, not 64)
    and the values of some nodes only.
    """
    c = coded_pair_arrays(store, pair_ids, n_nodes, known=known, cache_dir=cache_dir)
    out = (c.vocab.astype("U16")[c.codes], c.d_mm, c.sigma_mm)   # ("missing" is always in vocab)
    return (*out, c.ncc) if with_ncc else out


class CodedPairArrays:
    """The node arrays of pairs as :func:`coded_pair_arrays` gives them.

    ``vocab`` (V,) str, sorted: the statuses (``missing`` for a node a pair has no row of);
    ``codes`` (P, N) int8 into it; ``nodes`` (M,) the node ids the values are of (ascending);
    ``d_mm`` (P, M, 3), ``sigma_mm`` (P, M), ``ncc`` (P, M) — NaN where the store has NULL.
    """

    def __init__(self, vocab, codes, nodes, d_mm, sigma_mm, ncc):
        self.vocab, self.codes, self.nodes = vocab, codes, nodes
        self.d_mm, self.sigma_mm, self.ncc = d_mm, sigma_mm, ncc

    def code(self, status: str) -> int:
        """The code of a status (−1 when no pair has it)."""
        hit = _np.flatnonzero(self.vocab == status)
        return int(hit[0]) if hit.size else -1


def coded_pair_arrays(store, pair_ids, n_nodes: int, known=None, cache_dir=None,
                      values_of=None) -> CodedPairArrays:
    """The node arrays of pairs (see :func:`pair_arrays`: ``known``, ``cache_dir``) with the
    statuses as codes into a sorted vocabulary, and the values only of the nodes that
    ``values_of(vocab, codes)`` (a bool (N,) array) chooses — by default every node.

    The run's series needs the values of the nodes some pair measured (a third of an 18 MP
    grid); each pair × node then costs 1 byte of status, not 64 (``U16``), and 40 bytes of
    values only where they are used.
    """
    P = len(pair_ids)
    known = known or {}
    names: dict = {}

    def codes_of(statuses):
        """Codes into ``names`` (first-seen order) of an array of status strings."""
        vocab, inv = _np.unique(_np.asarray(statuses).astype(str), return_inverse=True)
        table = _np.array([names.setdefault(str(v), len(names)) for v in vocab], _np.int16)
        return table[inv.reshape(-1)] if vocab.size else _np.zeros(0, _np.int16)

    missing = names.setdefault("missing", 0)
    raw = _np.full((P, n_nodes), missing, dtype=_np.int16)
    sparse = []                     # per pair: (node ids, (n, 5) values: d, σ, ncc)
    files = _pair_cache_files(store, pair_ids, n_nodes, cache_dir)
    for k, pid in enumerate(pair_ids):
        row = None
        if pid in known:
            st, dk, sk, nk = known[pid]
            n = min(len(st), n_nodes)
            status = _np.full(n_nodes, "missing", dtype="U16")
            status[:n] = st[:n]
            vals = _np.full((n_nodes, 5), _np.nan)
            vals[:n, :3], vals[:n, 3], vals[:n, 4] = dk[:n], sk[:n], nk[:n]
            row = (status, vals)
            if pid in files:
                _keep_pair_arrays(files[pid], status, vals[:, :3], vals[:, 3], vals[:, 4])
        elif pid in files:
            row = _load_pair_file(files[pid], n_nodes)
        if row is None:
            rows = store.query("SELECT node_id, status, de_mm, dn_mm, dz_mm, sigma_mm, ncc "
                               "FROM pair_nodes WHERE pair_id = ? ORDER BY node_id", (pid,))
            if not rows:
                sparse.append((_np.zeros(0, _np.int64), _np.zeros((0, 5))))
                continue
            a = _np.array([(r[0], r[2], r[3], r[4], r[5], r[6]) for r in rows],
                          dtype=_np.float64)
            idx = a[:, 0].astype(int)
            status = _np.full(n_nodes, "missing", dtype="U16")
            status[idx] = [r[1] for r in rows]
            vals = _np.full((n_nodes, 5), _np.nan)
            vals[idx] = a[:, 1:6]
            row = (status, vals)
            if pid in files:
                _keep_pair_arrays(files[pid], status, vals[:, :3], vals[:, 3], vals[:, 4])
        status, vals = row
        if isinstance(status, tuple):          # from a kept file: (vocab, codes)
            vocab_f, codes_f = status
            raw[k] = codes_of(vocab_f)[codes_f] if vocab_f.size else missing
        else:
            raw[k] = codes_of(status)
        if not isinstance(vals, tuple):        # dense: keep the nodes that have a value
            idx = _np.flatnonzero(~_np.isnan(vals).all(axis=1))
            vals = (idx, vals[idx])
        sparse.append(vals)
    # the vocabulary sorted (as np.unique sorts), the codes renumbered to it
    order = sorted(names, key=str)
    vocab = _np.array(order, dtype="U16")
    renumber = _np.zeros(len(names), _np.int8 if len(names) < 128 else _np.int16)
    for new, name in enumerate(order):
        renumber[names[name]] = new
    codes = renumber[raw]
    chosen = _np.ones(n_nodes, bool) if values_of is None else \
        _np.asarray(values_of(vocab, codes), bool)
    nodes = _np.flatnonzero(chosen)
    where = _np.full(n_nodes, -1, _np.int64)
    where[nodes] = _np.arange(nodes.size)
    dense = _np.full((P, nodes.size, 5), _np.nan)
    for k, (idx, vals) in enumerate(sparse):
        at = where[idx]
        use = at >= 0
        dense[k, at[use]] = vals[use]
    return CodedPairArrays(vocab, codes, nodes, dense[:, :, :3], dense[:, :, 3],
                           dense[:, :, 4])


def _pair_cache_files(store, pair_ids, n_nodes: int, cache_dir) -> dict:
    """``{pair id: file}`` of the pairs' kept arrays in ``cache_dir`` (see :func:`pair_arrays`)."""
    if cache_dir is None or not len(pair_ids):
        return {}
    import hashlib
    from pathlib import Path

    ids = ", ".join(str(int(p)) for p in pair_ids)
    out = {}
    for r in store.query("SELECT id, camera, ref_image, later_image, settings, computed_utc "
                         f"FROM pairs WHERE id IN ({ids})"):
        key = hashlib.sha256(_json.dumps([*tuple(r), n_nodes]).encode()).hexdigest()[:16]
        out[r[0]] = Path(cache_dir) / f"pair{int(r[0])}_{key}.npz"
    return out


def _load_pair_file(path, n_nodes: int):
    """One pair's kept file as ``((vocab, codes (N,)), (node ids, (n, 5) values))``; None
    when it is not there or cannot be read (the store is read instead)."""
    try:
        with _np.load(path, allow_pickle=False) as z:
            vocab, codes, idx, vals = z["vocab"], z["codes"], z["idx"], z["vals"]
        if codes.shape != (n_nodes,) or vals.shape != (idx.size, 5) or (
                codes.size and (codes.min() < 0 or codes.max() >= vocab.size)):
            return None
        return (vocab, codes), (idx.astype(_np.int64), vals)
    except (OSError, ValueError, KeyError, IndexError):
        return None


def _keep_pair_arrays(path, status, d, sig, ncc) -> None:
    """Write one pair's arrays to its file: the statuses as codes, the values of the nodes
    that have one (most of an 18 MP grid is masked: NaN)."""
    import contextlib

    from ..io.kept import keep_arrays

    vals = _np.column_stack([d, sig, ncc])
    idx = _np.flatnonzero(~_np.isnan(vals).all(axis=1))
    vocab, codes = _np.unique(status, return_inverse=True)
    with contextlib.suppress(OSError):
        for old in path.parent.glob(path.name.split("_")[0] + "_*.npz"):
            old.unlink()                        # the file of a pair row replaced since
    # not kept: read from the store next time
    keep_arrays(path, vocab=vocab, codes=codes.reshape(status.shape).astype(_np.int16),
                idx=idx, vals=vals[idx])


def has_nodes(store, camera: str, epoch: str) -> bool:
    return bool(store.query("SELECT 1 FROM nodes WHERE camera = ? AND epoch = ? LIMIT 1",
                            (camera, epoch)))


def write_nodes(store, camera: str, epoch: str, cols, rows_px, xyz, theta, gsd, in_aoi,
                anchor, control) -> None:
    """The node grid of one camera and surface epoch (PointZ; empty point without depth)."""
    sid = store.srs_id if store.srs_id is not None else -1
    with store.transaction() as conn:
        conn.execute("DELETE FROM nodes WHERE camera = ? AND epoch = ?", (camera, epoch))
        conn.executemany(
            "INSERT INTO nodes (geom, camera, epoch, node_id, col, row, x, y, z, theta_deg, "
            "gsd_m, in_aoi, anchor, control) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            [(point_geometry(conn, xyz[i, 0], xyz[i, 1], xyz[i, 2], sid), camera, epoch, i,
              float(cols[i]), float(rows_px[i]), _f(xyz[i, 0]), _f(xyz[i, 1]), _f(xyz[i, 2]),
              _f(theta[i]), _f(gsd[i]), int(in_aoi[i]), int(anchor[i]), int(control[i]))
             for i in range(len(cols))])
        ext = conn.execute("SELECT min(x), min(y), max(x), max(y) FROM nodes").fetchone()
        if ext[0] is not None:
            update_extent(conn, "nodes", *ext)
        series_layer_changed(conn, ext if ext[0] is not None else None)   # its points changed


def node_positions(store, camera: str, epoch: str):
    """``xyz (N, 3)`` of a camera's nodes on an epoch's surface (NaN without depth)."""
    rows = store.query("SELECT node_id, x, y, z FROM nodes WHERE camera = ? AND epoch = ? "
                       "ORDER BY node_id", (camera, epoch))
    a = _np.array([tuple(r) for r in rows], dtype=float)               # NULL → NaN
    return a[:, 1:4] if a.size else _np.zeros((0, 3))


def write_series(store, camera: str, pairing: str, rows, meta=None, updates=(),
                 drop_times=None, drop_from: str | None = None) -> None:
    """Write a camera's time series in one transaction.

    By default the series is replaced with ``rows`` (tuples in the ``series`` column order).
    With ``drop_times`` (a list, possibly empty) it is changed in place instead: the rows of
    those dates are deleted, each of ``updates`` (same tuples) replaces the row of its
    ``(camera, node_id, time_utc)``, and ``rows`` are inserted — what a new day changes.
    ``drop_from`` (a UTC time): the rows from that date on are deleted as well (a windowed
    series rewritten from there). ``meta = (key, value)``, or a list of them: ``diphorm_meta``
    entries set in the same transaction (the key of the series the rows are). The collapse
    flags are applied again to the rows written only.
    """
    rows = rows if isinstance(rows, list) else list(rows)
    updates = updates if isinstance(updates, list) else list(updates)
    written = [r[3] for r in rows] + [r[3] for r in updates]
    with store.transaction() as conn:
        if drop_times is None and drop_from is None:
            conn.execute("DELETE FROM series WHERE camera = ?", (camera,))
            since = ""
        else:
            conn.executemany("DELETE FROM series WHERE camera = ? AND time_utc = ?",
                             [(camera, t) for t in drop_times or ()])
            if drop_from is not None:
                conn.execute("DELETE FROM series WHERE camera = ? AND time_utc >= ?",
                             (camera, drop_from))
            # the rows not written keep their collapse flags
            since = min(written) if written else None
            conn.executemany(
                "UPDATE series SET epoch = ?, day = ?, de_mm = ?, dn_mm = ?, dz_mm = ?, "
                "mag_mm = ?, sigma_mm = ?, vel_mm_d = ?, interpolated = ?, restart = ?, "
                "status = ?, pairing = ? WHERE camera = ? AND node_id = ? AND time_utc = ?",
                ((*r[2:3], *r[4:], *r[0:2], r[3]) for r in updates))
        conn.executemany(
            "INSERT INTO series (camera, node_id, epoch, time_utc, day, de_mm, dn_mm, dz_mm, "
            "mag_mm, sigma_mm, vel_mm_d, interpolated, restart, status, pairing) VALUES "
            "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", rows)
        record_series_dates(conn, [r[3] for r in rows])     # the node_series layer's dates
        # nodes inside a recorded collapse keep their flag through a rewrite
        if has_table(conn, "collapses") and since is not None:
            for t_after, nodes in [(r[0], _json.loads(r[1] or "[]")) for r in conn.execute(
                    "SELECT time_after_utc, nodes FROM collapses WHERE camera = ?", (camera,))]:
                conn.executemany(
                    "UPDATE series SET status = 'collapse' WHERE camera = ? AND node_id = ? "
                    "AND time_utc >= ?", [(camera, int(n), max(t_after, since))
                                          for n in nodes])
        for entry in [] if meta is None else [meta] if isinstance(meta[0], str) else meta:
            store.set_meta(*entry, conn=conn)


def series_rows_at(store, camera: str, times) -> list:
    """The ``series`` rows of a camera at the UTC times given: tuples ``(time_utc, node_id,
    de_mm, dn_mm, dz_mm, mag_mm, sigma_mm, vel_mm_d, epoch, status, interpolated,
    restart)`` (what a windowed series needs of its frozen dates)."""
    times = list(times)
    if not times:
        return []
    marks = ", ".join("?" * len(times))
    return [tuple(r) for r in store.query(
        "SELECT time_utc, node_id, de_mm, dn_mm, dz_mm, mag_mm, sigma_mm, vel_mm_d, epoch, "
        f"status, interpolated, restart FROM series WHERE camera = ? AND time_utc IN ({marks})",
        (camera, *times))]


def start_run(store, version: str, settings_hash: str, command: str, started_utc: str) -> int:
    with store.transaction() as conn:
        return insert_id(conn, "INSERT INTO runs (started_utc, version, settings_hash, command) "
                         "VALUES (?, ?, ?, ?)", (started_utc, version, settings_hash, command))


def end_run(store, run_id: int, outcome: str, summary: dict, ended_utc: str,
            events=()) -> None:
    with store.transaction() as conn:
        conn.executemany("INSERT INTO run_events (run_id, camera, day, kind, reason) VALUES "
                         "(?, ?, ?, ?, ?)", [(run_id, *e) for e in events])
        conn.execute("UPDATE runs SET ended_utc = ?, outcome = ?, summary = ? WHERE id = ?",
                     (ended_utc, outcome, _json.dumps(summary, default=str), run_id))


def series_arrays(store, camera: str):
    """A camera's series as arrays: ``times (T,) str``, ``disp (T, N, 3)``, ``status (T, N)``,
    ``restart (N,) bool``, ``sigma (T, N)``; node ids are 0…N−1."""
    times = [r[0] for r in store.query("SELECT DISTINCT time_utc FROM series WHERE camera = ? "
                                       "ORDER BY time_utc", (camera,))]
    n = store.query("SELECT max(node_id) FROM series WHERE camera = ?", (camera,))[0][0]
    N = 0 if n is None else int(n) + 1
    T = len(times)
    disp = _np.full((T, N, 3), _np.nan)
    sig = _np.full((T, N), _np.nan)
    status = _np.full((T, N), "missing", dtype="U16")
    restart = _np.zeros(N, bool)
    ti = {t: i for i, t in enumerate(times)}
    for r in store.query("SELECT time_utc, node_id, de_mm, dn_mm, dz_mm, sigma_mm, status, "
                         "restart FROM series WHERE camera = ?", (camera,)):
        i, k = ti[r[0]], int(r[1])
        disp[i, k] = [_np.nan if v is None else v for v in (r[2], r[3], r[4])]
        sig[i, k] = _np.nan if r[5] is None else r[5]
        status[i, k] = r[6]
        restart[k] |= bool(r[7])
    return times, disp, status, restart, sig


def node_table(store, camera: str, epoch: str):
    """``{column: array}`` of a camera's nodes on one epoch, ordered by node id."""
    rows = store.query("SELECT node_id, col, row, x, y, z, theta_deg, gsd_m, in_aoi, anchor, "
                       "control "
                       "FROM nodes WHERE camera = ? AND epoch = ? ORDER BY node_id",
                       (camera, epoch))
    names = ("node_id", "col", "row", "x", "y", "z", "theta_deg", "gsd_m", "in_aoi", "anchor",
             "control")
    a = _np.array([[_np.nan if v is None else v for v in r] for r in rows], dtype=float)
    return {k: (a[:, i] if a.size else _np.zeros(0)) for i, k in enumerate(names)}


def first_epoch(store, camera: str) -> str | None:
    """The surface epoch of a camera's first series date."""
    r = store.query("SELECT epoch FROM series WHERE camera = ? AND restart = 0 ORDER BY time_utc "
                    "LIMIT 1", (camera,))
    return r[0][0] if r else None


def stored_selection(store):
    """The daily selection as the quality stage left it: ``(selected, gaps)`` lists of dicts
    (``camera, day, rank, image, image_id, rating, time_utc, path``; ``camera, day,
    reasons``). Empty before the first run."""
    have = set(store.tables())
    if not {"selections", "images", "gaps"} <= have:
        return [], []
    sel = [dict(r) for r in store.query(
        "SELECT s.camera AS camera, s.day AS day, s.rank AS rank, s.rating AS rating, "
        "i.id AS image_id, i.name AS image, i.time_utc AS time_utc, i.path AS path "
        "FROM selections s JOIN images i ON i.id = s.image_id ORDER BY s.camera, s.day, s.rank")]
    gaps = [dict(r) for r in store.query("SELECT camera, day, reasons FROM gaps ORDER BY "
                                         "camera, day")]
    return sel, gaps


def series_table(store, camera: str, node_ids=None, before: str | None = None,
                 keys=None) -> dict:
    """A camera's series as columns (the node-series model of :mod:`diphorm.core.analysis`):
    ``node_id, camera, time_utc (ISO text), de_mm, dn_mm, dz_mm, mag_mm, sigma_mm, vel_mm_d,
    status, interpolated, epoch, restart`` (True on the date a node restarted with a new
    surface epoch); plus ``theta_deg, gsd_m`` of the node on its epoch. ``node_ids``: only
    these nodes (default: all); ``before``: only the rows before that UTC time (text);
    ``keys = (sql, params)``: only the rows of a subquery's ``(node_id, t)`` pairs."""
    where, params, join = "", [camera], ""
    if node_ids is not None:
        # integers written into the statement: no limit on the number of parameters
        where = " AND s.node_id IN (" + ", ".join(
            str(int(n)) for n in _np.asarray(node_ids).ravel()) + ")"
    if before is not None:
        where += " AND s.time_utc < ?"
        params.append(before)
    if keys is not None:
        join = f" JOIN ({keys[0]}) k ON k.node_id = s.node_id AND k.t = s.time_utc"
        params = list(keys[1]) + params
    rows = store.query(
        "SELECT s.node_id, s.camera, s.time_utc, s.de_mm, s.dn_mm, s.dz_mm, s.mag_mm, "
        "s.sigma_mm, s.vel_mm_d, s.status, s.interpolated, s.epoch, n.theta_deg, n.gsd_m, "
        "s.restart "
        "FROM series s" + join + " LEFT JOIN nodes n ON n.camera = s.camera AND "
        "n.epoch = s.epoch AND n.node_id = s.node_id WHERE s.camera = ?" + where +
        " ORDER BY s.node_id, s.time_utc", tuple(params))
    names = ("node_id", "camera", "time_utc", "de_mm", "dn_mm", "dz_mm", "mag_mm", "sigma_mm",
             "vel_mm_d", "status", "interpolated", "epoch", "theta_deg", "gsd_m", "restart")
    cols = {k: [r[i] for r in rows] for i, k in enumerate(names)}
    cols["restart"] = _np.array([bool(v) for v in cols["restart"]], dtype=bool)
    for k in ("de_mm", "dn_mm", "dz_mm", "mag_mm", "sigma_mm", "vel_mm_d", "theta_deg",
              "gsd_m"):
        cols[k] = _np.array([_np.nan if v is None else v for v in cols[k]], dtype=float)
    cols["interpolated"] = _np.array(cols["interpolated"], dtype=bool)
    cols["node_id"] = _np.array(cols["node_id"], dtype=_np.int64)
    return cols


def node_positions_by_epoch(store, camera: str) -> dict:
    """``{epoch: (node_id (n,) int, xyz (n, 3))}`` of a camera's node grids, ordered by node
    id (NaN without depth)."""
    rows = store.query("SELECT epoch, node_id, x, y, z FROM nodes WHERE camera = ? "
                       "ORDER BY epoch, node_id", (camera,))
    import itertools

    out = {}
    for epoch, group in itertools.groupby(rows, key=lambda r: r[0]):   # ordered by epoch
        a = _np.array([tuple(r)[1:] for r in group], dtype=_np.float64)
        out[epoch] = (a[:, 0].astype(_np.int64), a[:, 1:4])          # NULL → NaN
    return out


def series_grid(store, camera: str, node_ids) -> dict:
    """The series of some of a camera's nodes as dense arrays over (date, node): ``times (T,)``
    ISO text in order, ``node_id (M,)`` ascending (the ``node_ids`` with rows), ``disp (T, M,
    3)``, ``mag (T, M)`` (NaN for NULL), ``status (T, M)`` (``""`` where a node has no row on
    a date), ``restart``, ``present`` (the node has a row on the date) ``(T, M)`` bool and
    ``epoch (T, M)`` object."""
    ids = _np.unique(_np.asarray(node_ids, dtype=_np.int64).ravel())
    # integers written into the statement: no limit on the number of parameters
    rows = store.query(
        "SELECT node_id, time_utc, de_mm, dn_mm, dz_mm, mag_mm, status, restart, epoch FROM "
        "series WHERE camera = ? AND node_id IN (" + ", ".join(str(int(n)) for n in ids) + ")",
        (camera,)) if ids.size else []
    if not rows:
        z = _np.zeros((0, 0))
        return {"times": [], "node_id": _np.zeros(0, _np.int64), "disp": _np.zeros((0, 0, 3)),
                "mag": z, "status": _np.zeros((0, 0), "U16"), "restart": z.astype(bool),
                "present": z.astype(bool), "epoch": _np.zeros((0, 0), object)}
    node, tim, de, dn, dz, mag, status, restart, epoch = zip(*rows)
    grid, at = dense_grid(_np.array(node, dtype=_np.int64), _np.array(tim, dtype=str),
                          _np.array([de, dn, dz], dtype=_np.float64).T,      # NULL → NaN
                          _np.array(mag, dtype=_np.float64), _np.array(status, dtype="U16"),
                          _np.array(restart, dtype=_np.int64) != 0)
    ep = _np.full(grid["mag"].shape, "", dtype=object)
    ep[at] = epoch
    grid["times"] = grid["times"].tolist()
    grid["epoch"] = ep
    return grid


def dense_grid(node_id, time, disp, mag, status, restart) -> tuple[dict, tuple]:
    """Series rows (one per node and date: ``node_id (R,)``, ``time (R,)``, ``disp (R, 3)``
    mm east/north/up, ``mag``, ``status``, ``restart (R,)``) as the dense arrays over (date,
    node) of :func:`series_grid`: ``times (T,)`` the distinct times in order (as given),
    ``node_id (M,)`` ascending, ``disp (T, M, 3)`` and ``mag (T, M)`` NaN, ``status (T, M)``
    ``""`` and ``restart`` False where a node has no row on a date, ``present (T, M)``; and the
    rows' (date, node) indices."""
    times, ti = _np.unique(time, return_inverse=True)
    ids, ni = _np.unique(_np.asarray(node_id, dtype=_np.int64), return_inverse=True)
    T, M = times.size, ids.size
    at = (ti.ravel(), ni.ravel())
    out = {"times": times, "node_id": ids, "disp": _np.full((T, M, 3), _np.nan),
           "mag": _np.full((T, M), _np.nan), "status": _np.full((T, M), "", dtype="U16"),
           "restart": _np.zeros((T, M), bool), "present": _np.zeros((T, M), bool)}
    out["disp"][at] = disp
    out["mag"][at] = mag
    out["status"][at] = status
    out["restart"][at] = restart
    out["present"][at] = True
    return out, at


def last_epoch_of_nodes(store, camera: str) -> dict:
    """``{node_id: epoch}`` of each node's last series row (its current surface)."""
    rows = store.query("SELECT node_id, epoch FROM series WHERE camera = ? AND time_utc = "
                       "(SELECT max(time_utc) FROM series WHERE camera = ?)", (camera, camera))
    return {int(r[0]): r[1] for r in rows}


def cameras_with_series(store) -> list:
    return [r[0] for r in store.query("SELECT DISTINCT camera FROM series ORDER BY camera")]


def epoch_at(store, camera: str, time_utc: str) -> str | None:
    """The surface epoch of a camera's series rows at one date (of the restarted nodes)."""
    r = store.query("SELECT epoch FROM series WHERE camera = ? AND time_utc = ? AND restart = 1 "
                    "LIMIT 1", (camera, time_utc))
    return r[0][0] if r else None


def pair_motions(store, camera: str) -> list:
    """The camera motion of a camera's done pairs: dicts ``ref_image, later_image,
    later_time_utc, model, params`` (params parsed from JSON)."""
    rows = store.query(
        "SELECT p.ref_image, p.later_image, p.later_time_utc, m.model, m.params, m.shift_px, "
        "m.n_used, m.n_rejected, m.residual_rms_px, m.recalibrate, m.warnings "
        "FROM camera_motion m JOIN pairs p ON p.id = m.pair_id WHERE p.camera = ? AND "
        "p.status != 'failed' ORDER BY p.later_time_utc", (camera,))
    out = []
    for r in rows:
        d = dict(r)
        d["params"] = _json.loads(d["params"]) if d["params"] else {}
        d["warnings"] = _json.loads(d["warnings"]) if d["warnings"] else []
        out.append(d)
    return out


def migration_v4(conn) -> None:
    """Early warning and collapse detection: ``alerts`` and ``collapses``."""
    _script(conn, """
    CREATE TABLE alerts (
        id INTEGER PRIMARY KEY,
        camera TEXT NOT NULL, roi TEXT NOT NULL,
        time_utc TEXT NOT NULL,           -- the ROI curve's last date
        kind TEXT NOT NULL,               -- velocity | collapse
        level TEXT NOT NULL, previous_level TEXT, changed INTEGER NOT NULL,
        velocity_mm_d REAL, acceleration_mm_d2 REAL,
        forecast TEXT,                    -- JSON (Fukuzono's time of failure) or NULL
        alert TEXT NOT NULL,              -- the alert JSON passed to the hook
        notified TEXT,                    -- JSON list of hook results
        UNIQUE (camera, roi, time_utc, kind));
    CREATE TABLE collapses (
        id INTEGER PRIMARY KEY,
        camera TEXT NOT NULL,
        time_before_utc TEXT NOT NULL, time_after_utc TEXT NOT NULL,
        area_px INTEGER, area_m2 REAL, ssim_drop REAL,
        centroid_col REAL, centroid_row REAL, x REAL, y REAL, z REAL,
        bbox_px TEXT, nodes TEXT,         -- JSON
        UNIQUE (camera, time_after_utc));
    """)
    register_attributes(conn, "alerts", "DIPHORM: early-warning levels of the ROIs and "
                        "collapse alerts")
    register_attributes(conn, "collapses", "DIPHORM: sudden surface changes found in the "
                        "photos (a new reference scan is needed)")


def last_alert_level(store, camera: str, roi: str, kind: str = "velocity") -> str:
    r = store.query("SELECT level FROM alerts WHERE camera = ? AND roi = ? AND kind = ? "
                    "ORDER BY time_utc DESC LIMIT 1", (camera, roi, kind))
    return r[0][0] if r else "normal"


def has_alert(store, camera: str, roi: str, time_utc: str, kind: str) -> bool:
    return bool(store.query("SELECT 1 FROM alerts WHERE camera = ? AND roi = ? AND "
                            "time_utc = ? AND kind = ?", (camera, roi, time_utc, kind)))


def write_alert(store, camera: str, roi: str, kind: str, alert: dict, notified=None) -> None:
    with store.transaction() as conn:
        upsert(
            conn, "alerts", ("camera", "roi", "time_utc", "kind", "level", "previous_level",
                             "changed", "velocity_mm_d", "acceleration_mm_d2", "forecast",
                             "alert", "notified"), ("camera", "roi", "time_utc", "kind"),
            (camera, roi, alert["time_utc"], kind, alert["level"], alert.get("previous_level"),
             int(bool(alert.get("changed"))), alert.get("velocity_mm_d"),
             alert.get("acceleration_mm_d2"),
             None if alert.get("forecast") is None else _json.dumps(alert["forecast"]),
             _json.dumps(alert, default=str),
             None if notified is None else _json.dumps(notified, default=str)))


def alerts(store, camera: str, time_from: str | None = None, time_to: str | None = None
           ) -> list[dict]:
    """A camera's recorded alerts (the JSON passed to the hook, with ``kind``), oldest first;
    ``time_from``/``time_to``: ISO UTC text bounds of their dates (inclusive)."""
    sql, args = "SELECT kind, alert FROM alerts WHERE camera = ?", [camera]
    if time_from is not None:
        sql += " AND time_utc >= ?"
        args.append(time_from)
    if time_to is not None:
        sql += " AND time_utc <= ?"
        args.append(time_to)
    out = []
    for r in store.query(sql + " ORDER BY time_utc, kind, roi", tuple(args)):
        a = _json.loads(r["alert"])
        a.setdefault("kind", r["kind"])
        out.append(a)
    return out


def write_collapse(store, camera: str, event: dict, nodes) -> bool:
    """Record a detected collapse once (``UNIQUE(camera, time_after_utc)``); True if new."""
    if store.query("SELECT 1 FROM collapses WHERE camera = ? AND time_after_utc = ?",
                   (camera, event["time_after_utc"])):
        return False
    w = event.get("world") or {}
    c = w.get("centroid_xyz") or [None, None, None]
    with store.transaction() as conn:
        conn.execute(
            "INSERT INTO collapses (camera, time_before_utc, time_after_utc, area_px, area_m2, "
            "ssim_drop, centroid_col, centroid_row, x, y, z, bbox_px, nodes) VALUES "
            "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (camera, event["time_before_utc"], event["time_after_utc"], event["area_px"],
             w.get("area_m2"), event["drop"], event["centroid_px"][0], event["centroid_px"][1],
             c[0], c[1], c[2], _json.dumps(event["bbox_px"]),
             _json.dumps([int(n) for n in nodes])))
        # the affected nodes are flagged in the series from the event on
        if len(nodes):
            conn.executemany(
                "UPDATE series SET status = 'collapse' WHERE camera = ? AND node_id = ? AND "
                "time_utc >= ?", [(camera, int(n), event["time_after_utc"]) for n in nodes])
    return True


def collapse_nodes(store, camera: str) -> list:
    """``[(time_after_utc, [node ids])]`` of a camera's recorded collapses."""
    return [(r[0], _json.loads(r[1] or "[]")) for r in store.query(
        "SELECT time_after_utc, nodes FROM collapses WHERE camera = ?", (camera,))]
