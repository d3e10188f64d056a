"""GeoPackage layers of the displacement: arrows of a period and the node time series.

Arrows (paper Fig. 9/16): a LineString Z per node from its position on the reference surface
``(x, y, z)`` to ``(x, y, z) + exaggeration · (de, dn, dz) / 1000`` (site CRS, m), with the
period's attributes. The node time series: a PointZ per node and date with a DateTime field
``time_utc`` for the QGIS temporal controller. Both are GeoPackage 1.2 files
(:func:`~diphorm.core.io.layers.write_gpkg`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = [
    "ARROW_FIELDS",
    "STYLES_DIR",
    "SERIES_FIELDS",
    "arrow_frame",
    "node_series_frame",
    "write_arrows",
    "write_node_series",
]

#: Attributes of the arrow layer, in order.
ARROW_FIELDS = ("node_id", "camera", "date_from", "date_to", "de_mm", "dn_mm", "dz_mm",
                "mag_mm", "vel_mm_d", "ncc", "theta_deg", "gsd_m", "sigma_mm", "status",
                "exaggeration")
#: Attributes of the node time-series layer, in order.
SERIES_FIELDS = ("node_id", "camera", "time_utc", "de_mm", "dn_mm", "dz_mm", "mag_mm",
                 "sigma_mm", "vel_mm_d", "ncc", "theta_deg", "gsd_m", "status", "interpolated",
                 "epoch")


def _with_positions(table, nodes):
    from ..analysis import as_nodes_frame

    pos = as_nodes_frame(nodes)[["node_id", "x", "y", "z"]]
    # a table already merged with positions: the given positions win
    table = table.drop(columns=[c for c in ("x", "y", "z") if c in table.columns])
    out = table.merge(pos, on="node_id", how="left", validate="many_to_one")
    if out["x"].isna().all() and len(out):
        raise InputError("no node of the table has a position: check the node ids")
    return out


def _utc_column(values):
    import pandas as pd

    # tz-aware datetimes become GeoPackage DateTime fields (UTC) with fiona and pyogrio
    return pd.to_datetime(values, utc=True)


def arrow_frame(period, nodes, crs, exaggeration: float = 1.0):
    """Arrows of one period → GeoDataFrame (LineString Z, ``crs``).

    Parameters
    ----------
    period : DataFrame
        :func:`~diphorm.core.analysis.period_displacement` (one row per node).
    nodes : DataFrame or dict
        Node positions ``node_id, x, y, z`` (site CRS, m).
    crs : str
        Site CRS.
    exaggeration : float
        Arrow length per unit of displacement (1 = true length; 1000 draws 1 mm as 1 m).

    Nodes without a value (rejected, NaN) or without a position keep their row with an empty
    geometry and their status.
    """
    import geopandas as gpd
    from shapely.geometry import LineString

    if not exaggeration > 0:
        raise ValueError(f"exaggeration must be > 0, got {exaggeration}")
    t = _with_positions(period, nodes)
    P = t[["x", "y", "z"]].to_numpy(np.float64)
    D = t[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64) * (exaggeration / 1000.0)
    good = np.isfinite(P).all(axis=1) & np.isfinite(D).all(axis=1)
    geoms = [LineString([tuple(p), tuple(p + d)]) if g else None
             for p, d, g in zip(P, D, good)]
    data = {}
    for f in ARROW_FIELDS:
        if f == "exaggeration":
            data[f] = np.full(len(t), float(exaggeration))
        elif f in ("date_from", "date_to"):
            data[f] = _utc_column(t[f])
        else:
            data[f] = t[f].to_numpy()
    return gpd.GeoDataFrame(data, geometry=geoms, crs=crs)


def node_series_frame(series, nodes, crs):
    """The node time series → GeoDataFrame (PointZ at the node's reference position, ``crs``),
    one row per node, camera and date; ``time_utc`` is a DateTime field."""
    import geopandas as gpd

    from ..analysis import as_series_frame

    t = _with_positions(as_series_frame(series), nodes)
    P = t[["x", "y", "z"]].to_numpy(np.float64)
    good = np.isfinite(P).all(axis=1)
    # the points made at once (one row per node and date: ~44 000 per date at 18 MP)
    geoms = gpd.points_from_xy(P[:, 0], P[:, 1], P[:, 2])
    geoms[~good] = None
    data = {f: (_utc_column(t[f]) if f == "time_utc" else
                t[f].astype(np.int32).to_numpy() if f == "interpolated" else t[f].to_numpy())
            for f in SERIES_FIELDS}
    return gpd.GeoDataFrame(data, geometry=geoms, crs=crs)


#: QML styles shipped with the plugin (diphorm_qgis/styles): graduated by ``mag_mm``; arrows
#: drawn with QgsArrowSymbolLayer; the node series with its temporal properties on time_utc.
STYLES_DIR = Path(__file__).resolve().parents[2] / "diphorm_qgis" / "styles"


def _copy_style(path: Path, name: str) -> None:
    """``<file>.qml`` next to the GeoPackage: QGIS loads it as the layer's default style."""
    import shutil

    src = STYLES_DIR / name
    if src.is_file():
        shutil.copyfile(src, path.with_suffix(".qml"))


def write_arrows(path, period, nodes, crs, exaggeration: float = 1.0,
                 layer: str = "arrows", style: bool = True) -> Path:
    """Write :func:`arrow_frame` as a GeoPackage layer (the file is replaced); with ``style``
    also ``<name>.qml`` beside it (arrows graduated by magnitude)."""
    from ..io.layers import write_gpkg

    out = write_gpkg(path, {layer: arrow_frame(period, nodes, crs, exaggeration)})
    if style:
        _copy_style(out, "arrows.qml")
    return out


def write_node_series(path, series, nodes, crs, layer: str = "node_series",
                      style: bool = True, previous=None, move: bool = False) -> Path:
    """Write :func:`node_series_frame` as a GeoPackage layer; with ``style`` also
    ``<name>.qml`` beside it (temporal controller on ``time_utc``).

    The file is replaced. With ``previous`` (a node-series file this function wrote earlier,
    e.g. the previous daily run's) it is that file brought up to date instead: the rows of
    the dates that are new or whose rows changed are written, those of dates that changed or
    are gone deleted, the others kept — a new day of an 18 MP record writes ~44 000 rows
    instead of nodes × dates. Which dates changed is known from a fingerprint of each date's
    rows kept beside the file (``.<name>.state.json``); without it, when the nodes'
    positions, the CRS or the fields differ, or when more than half of the rows are to be
    written again (the network pairing's solve moves every date's values a little each day),
    the file is written whole. ``move``: take ``previous`` over (it is removed after)
    instead of copying it.
    """
    import shutil

    from ..io.layers import write_gpkg

    path = Path(path)
    state = _series_state(series, nodes, crs, layer)
    old = _read_series_state(previous, state) if previous is not None else None
    dates = state["dates"]
    if old is not None:
        gone = [t for t, h in old["dates"].items() if dates.get(t) != h]
        new = [t for t, h in dates.items() if old["dates"].get(t) != h]
        # most rows to write again (the network solve moves every date a little): a whole
        # write costs less than deleting and appending them
        if 2 * sum(int(dates[t].rsplit(":", 1)[1]) for t in new) > len(series):
            old = None
    if old is None:
        out = write_gpkg(path, {layer: node_series_frame(series, nodes, crs)})
        _index_time(out, layer)
    else:
        prev = Path(previous)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}.gpkg")
        if move or prev.resolve() == path.resolve():
            os.replace(prev, tmp)
        else:
            shutil.copyfile(prev, tmp)
        try:
            _delete_dates(tmp, layer, gone)
            if new:
                keys = _date_keys(series["time_utc"])
                _append_dates(tmp, layer, node_series_frame(series[np.isin(keys, new)],
                                                            nodes, crs))
            os.replace(tmp, path)
            out = path
        finally:
            if tmp.exists():
                tmp.unlink()
        _state_file(prev).unlink(missing_ok=True)
    _write_series_state(out, state)
    if style:
        _copy_style(out, "node_series.qml")
    return out


def _date_keys(times) -> np.ndarray:
    """UTC times → the text GDAL writes for a DateTime field, without its ``Z``
    (``YYYY-MM-DDTHH:MM:SS.sss``): the fingerprints' keys and the rows' time in the file."""
    import pandas as pd

    codes, uniq = pd.factorize(pd.to_datetime(pd.Series(times), utc=True))
    t = pd.DatetimeIndex(uniq)                 # each date formatted once, not each row
    text = np.asarray(t.strftime("%Y-%m-%dT%H:%M:%S.") + [f"{v:03d}" for v in
                                                          (t.microsecond // 1000)], dtype=str)
    return text[codes] if len(codes) else np.zeros(0, dtype=str)


def _series_state(series, nodes, crs, layer: str) -> dict:
    """What a node-series file holds: its layer, CRS, fields, a hash of the node positions,
    and per date (:func:`_date_keys`) a hash of that date's rows (64-bit sums of row
    hashes: the rows' order within a date does not matter)."""
    import hashlib

    import pandas as pd

    from ..analysis import as_nodes_frame

    pos = as_nodes_frame(nodes)[["node_id", "x", "y", "z"]].sort_values("node_id")
    pos_hash = hashlib.sha256(pd.util.hash_pandas_object(pos, index=False).to_numpy()
                              .tobytes()).hexdigest()
    cols = [c for c in SERIES_FIELDS + ("restart",) if c in series.columns and c != "time_utc"]
    keys = _date_keys(series["time_utc"])
    dates = {}
    if len(series):
        rows = pd.util.hash_pandas_object(series[cols].reset_index(drop=True),
                                          index=False).to_numpy(np.uint64)
        uniq, inv = np.unique(keys, return_inverse=True)
        order = np.argsort(inv, kind="stable")
        starts = np.searchsorted(inv[order], np.arange(uniq.size))
        with np.errstate(over="ignore"):
            sums = np.add.reduceat(rows[order], starts)
        counts = np.diff(np.append(starts, order.size))
        dates = {str(t): f"{int(h):016x}:{int(n)}" for t, h, n in zip(uniq, sums, counts)}
    return {"version": 1, "layer": layer, "crs": str(crs), "fields": list(SERIES_FIELDS),
            "columns": cols, "positions": pos_hash, "dates": dates}


def _state_file(path: Path) -> Path:
    return path.with_name(f".{path.stem}.state.json")


def _read_series_state(previous, state: dict) -> dict | None:
    """The state of ``previous`` if it is a node-series file of the same layer, CRS, fields
    and node positions as ``state`` and unchanged since it was written, else None."""
    import json

    prev = Path(previous)
    try:
        old = json.loads(_state_file(prev).read_text(encoding="utf-8"))
        st = prev.stat()
    except (OSError, ValueError):
        return None
    same = all(old.get(k) == state[k] for k in ("version", "layer", "crs", "fields", "columns",
                                                 "positions"))
    if not same or old.get("size") != st.st_size or old.get("mtime_ns") != st.st_mtime_ns:
        return None
    return old


def _write_series_state(path: Path, state: dict) -> None:
    import json

    st = path.stat()
    target = _state_file(path)
    tmp = target.with_name(f"{target.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps({**state, "size": st.st_size, "mtime_ns": st.st_mtime_ns}),
                   encoding="utf-8")
    os.replace(tmp, target)


def _index_time(path: Path, layer: str) -> None:
    """An index on ``time_utc``: the dates' rows found without a scan of the whole layer
    (by the update, and by QGIS's temporal filter)."""
    import sqlite3

    con = sqlite3.connect(path)
    try:
        with con:
            con.execute(f'CREATE INDEX IF NOT EXISTS "{layer}_time_utc" ON "{layer}" '
                        "(time_utc)")
    finally:
        con.close()


def _append_dates(path: Path, layer: str, frame) -> None:
    """Append ``frame`` to the layer, its times written as the layer's (GDAL writes
    "…SS.sssZ" when it creates a layer but "…SSZ" on whole seconds when it appends: text
    that QGIS's temporal filter, compiled to SQL, would compare differently)."""
    import sqlite3

    from ..io.layers import append_gpkg

    con = sqlite3.connect(path)
    try:
        last, first = con.execute(f'SELECT MAX(fid), (SELECT time_utc FROM "{layer}" ORDER BY '
                                  f'fid LIMIT 1) FROM "{layer}"').fetchone()
    finally:
        con.close()
    append_gpkg(frame, path, layer)
    if first is None or len(first) != len("YYYY-MM-DDTHH:MM:SS.sssZ"):
        return
    con = sqlite3.connect(path)
    try:
        with con:
            # GDAL's spatial-index triggers call its own SQL functions (ST_IsEmpty…), unknown
            # here: set aside while a column other than the geometry changes, then restored
            triggers = con.execute("SELECT name, sql FROM sqlite_master WHERE type = "
                                   "'trigger' AND tbl_name = ? AND sql LIKE '%ST\\_%' "
                                   "ESCAPE '\\'", (layer,)).fetchall()
            for name, _ in triggers:
                con.execute(f'DROP TRIGGER "{name}"')
            con.execute(f'UPDATE "{layer}" SET time_utc = substr(time_utc, 1, 19) || '
                        "'.000Z' WHERE fid > ? AND length(time_utc) = 20", (last or 0,))
            for _, sql in triggers:
                con.execute(sql)
    finally:
        con.close()


def _delete_dates(path: Path, layer: str, keys) -> None:
    """Delete the rows of the dates ``keys`` (:func:`_date_keys`) from the layer: GDAL's
    triggers keep its spatial index and feature count."""
    import sqlite3

    if not keys:
        return
    con = sqlite3.connect(path)
    try:
        with con:
            # GDAL writes "…SS.sssZ", or "…SSZ" on whole seconds when it appends
            con.executemany(f'DELETE FROM "{layer}" WHERE time_utc IN (?, ?)',
                            [(k + "Z", k[:-4] + "Z" if k.endswith(".000") else k + "Z")
                             for k in keys])
    finally:
        con.close()
