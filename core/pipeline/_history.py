"""The displacement history behind the plugin's "click → history" dock (QGIS-free).

Three questions the dock asks of a site's store (``SITE/diphorm.gpkg``):

* :func:`nearest_node` — which node with a usable value is nearest a map point (site CRS, m),
  within a tolerance; :func:`node_history` — that node's series;
* :func:`roi_history` — the mean series of the nodes inside a polygon (a ROI the user
  clicked);
* :func:`target_history` — the displacement of the nearest robotic-total-station target
  (``[targets]`` of the ``site.toml`` beside the store), within ``radius_m`` of the node, on
  the same reference as the node's series.

A :class:`History` holds the curves the dock plots and :func:`write_history_csv` writes:
dates (UTC), ``de, dn, dz, mag, sigma_mm``, the interpolated days and the status. Values whose
status is not usable (masked, theta, collapse…) are NaN in the curves and kept in the CSV's
``status`` column.
"""

from __future__ import annotations

import csv
import datetime as dt
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis import USABLE_STATUSES

__all__ = [
    "History",
    "NodeIndex",
    "TargetHistory",
    "load_targets",
    "nearest_node",
    "node_history",
    "node_index",
    "roi_history",
    "target_history",
    "write_history_csv",
]

#: Columns of :func:`write_history_csv` (the target's columns follow when there is one).
CSV_COLUMNS = ("time_utc", "de_mm", "dn_mm", "dz_mm", "mag_mm", "sigma_mm", "interpolated",
               "restart", "n_nodes", "status")


def _utc(text: str) -> dt.datetime:
    return dt.datetime.fromisoformat(text.replace("Z", "+00:00")).astimezone(dt.timezone.utc)


@dataclass
class TargetHistory:
    """An RTS target's displacement (mm; east, north, up) on the dates it was observed,
    referenced as the node series is: to its position interpolated at the series' first date,
    and again at each date where the series restarts on a new surface (``segment`` numbers
    these pieces, 0 first); a piece that starts before the target's first observation is
    referenced to that observation."""

    target_id: str
    distance_m: float
    time_utc: list
    de_mm: np.ndarray
    dn_mm: np.ndarray
    dz_mm: np.ndarray
    segment: np.ndarray = None

    def __post_init__(self):
        if self.segment is None:
            self.segment = np.zeros(len(self.time_utc), np.int64)

    @property
    def mag_mm(self) -> np.ndarray:
        return np.sqrt(self.de_mm ** 2 + self.dn_mm ** 2 + self.dz_mm ** 2)

    @property
    def dates(self) -> list:
        return [_utc(t) for t in self.time_utc]


@dataclass
class History:
    """The series the dock plots: one node's, or the mean of a ROI's nodes.

    Attributes
    ----------
    label : str
        ``"cam1 node 12"`` or ``"ROI A: mean of 34 nodes (cam1)"``.
    camera : str
    node_ids : ndarray of int
        The node, or the ROI's nodes.
    x, y, z : float
        The node's position (the mean position of the ROI's nodes), site CRS, m.
    time_utc : list of str
        ISO-8601 UTC dates, ascending.
    de_mm, dn_mm, dz_mm, mag_mm, sigma_mm : ndarray
        Cumulative displacement (east, north, up), its magnitude and 1σ, mm; NaN where no
        usable value.
    interpolated, restart : ndarray of bool
        Days filled by temporal interpolation (no measured value that day), and the dates where
        the series restarts on a new surface epoch.
    n_nodes : ndarray of int
        Nodes averaged on each date (0 or 1 for a node).
    status : list of str
        The stored status of each date (a ROI: ``ok`` / ``interpolated`` / ``none``).
    target : TargetHistory or None
        The nearest RTS target's series.
    """

    label: str
    camera: str
    node_ids: np.ndarray
    x: float
    y: float
    z: float
    time_utc: list
    de_mm: np.ndarray
    dn_mm: np.ndarray
    dz_mm: np.ndarray
    mag_mm: np.ndarray
    sigma_mm: np.ndarray
    interpolated: np.ndarray
    restart: np.ndarray
    n_nodes: np.ndarray
    status: list
    target: TargetHistory | None = None
    notes: list = field(default_factory=list)

    @property
    def dates(self) -> list:
        return [_utc(t) for t in self.time_utc]

    def __len__(self) -> int:
        return len(self.time_utc)


# ------------------------------------------------------------------------------ node search
@dataclass
class NodeIndex:
    """Positions of the nodes of the cameras that have a series: ``camera`` (str array),
    ``node_id``, ``x, y, z`` (site CRS, m; a node on the surface epoch of its camera's first
    date), and ``spacing_m``, the median distance of a node to its nearest neighbour."""

    camera: np.ndarray
    node_id: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    spacing_m: float

    def __len__(self) -> int:
        return int(self.node_id.size)


def _spacing(x: np.ndarray, y: np.ndarray, sample: int = 500) -> float:
    if x.size < 2:
        return float("nan")
    from scipy.spatial import cKDTree

    xy = np.column_stack([x, y])
    idx = np.linspace(0, x.size - 1, min(sample, x.size)).astype(int)
    d, _ = cKDTree(xy).query(xy[idx], k=2)
    return float(np.median(d[:, 1]))


def node_index(store) -> NodeIndex:
    """The nodes a click can pick (see :class:`NodeIndex`); nodes without a position (no depth)
    are left out."""
    from ..store._monitoring import cameras_with_series, first_epoch

    cam, rows = [], []
    for c in cameras_with_series(store):
        ep = first_epoch(store, c)
        if ep is None:  # every date of the camera restarts: its first row's epoch
            r = store.query("SELECT epoch FROM series WHERE camera = ? ORDER BY time_utc "
                            "LIMIT 1", (c,))
            ep = r[0][0] if r else None
        got = store.query("SELECT node_id, x, y, z FROM nodes WHERE camera = ? AND epoch = ? "
                          "AND x IS NOT NULL AND y IS NOT NULL ORDER BY node_id", (c, ep))
        cam += [c] * len(got)
        rows += [(r[0], r[1], r[2], _nan(r[3])) for r in got]
    a = np.array(rows, dtype=np.float64).reshape(-1, 4)
    return NodeIndex(np.array(cam, dtype=str), a[:, 0].astype(np.int64), a[:, 1], a[:, 2],
                     a[:, 3], _spacing(a[:, 1], a[:, 2]))


def _usable(store, camera: str, node_id: int) -> bool:
    marks = ",".join("?" * len(USABLE_STATUSES))
    return bool(store.query(f"SELECT 1 FROM series WHERE camera = ? AND node_id = ? AND status "
                            f"IN ({marks}) LIMIT 1", (camera, int(node_id), *USABLE_STATUSES)))


def nearest_node(store, index: NodeIndex, x: float, y: float, tolerance_m: float):
    """``(camera, node_id, distance_m)`` of the node nearest ``(x, y)`` (horizontal distance)
    that has at least one usable value (status ok or interpolated), or None when none is
    within ``tolerance_m``."""
    if len(index) == 0:
        return None
    d = np.hypot(index.x - x, index.y - y)
    for k in np.flatnonzero(d <= tolerance_m)[np.argsort(d[d <= tolerance_m], kind="stable")]:
        if _usable(store, str(index.camera[k]), int(index.node_id[k])):
            return str(index.camera[k]), int(index.node_id[k]), float(d[k])
    return None


# ------------------------------------------------------------------------------- the series
def _rows(store, camera: str, node_ids) -> list:
    ids = [int(i) for i in node_ids]
    out = []
    for k in range(0, len(ids), 500):  # SQLite's parameter limit
        part = ids[k:k + 500]
        out += store.query(
            "SELECT node_id, time_utc, de_mm, dn_mm, dz_mm, mag_mm, sigma_mm, interpolated, "
            f"restart, status FROM series WHERE camera = ? AND node_id IN "
            f"({','.join('?' * len(part))}) ORDER BY time_utc, node_id", (camera, *part))
    return out


def _nan(v) -> float:
    return np.nan if v is None else float(v)


def _position(store, camera: str, node_id: int) -> tuple:
    """A node's ``(x, y, z)`` on the surface epoch of its first series date."""
    r = store.query(
        "SELECT n.x, n.y, n.z FROM nodes n JOIN series s ON s.camera = n.camera AND "
        "s.node_id = n.node_id AND s.epoch = n.epoch WHERE n.camera = ? AND n.node_id = ? "
        "ORDER BY s.time_utc LIMIT 1", (camera, int(node_id)))
    return tuple(_nan(v) for v in r[0]) if r else (np.nan, np.nan, np.nan)


def node_history(store, camera: str, node_id: int) -> History:
    """The stored series of one node (every date; unusable values NaN).

    Raises
    ------
    ValueError
        The store has no series for this camera and node.
    """
    rows = _rows(store, camera, [node_id])
    if not rows:
        raise ValueError(f"{store.location}: no series for node {node_id} of camera {camera!r}")
    status = [r[9] for r in rows]
    usable = np.array([s in USABLE_STATUSES for s in status])
    vals = np.array([[_nan(v) for v in r[2:7]] for r in rows], dtype=float)
    vals[~usable] = np.nan
    x, y, z = _position(store, camera, node_id)
    return History(
        label=f"{camera} node {node_id}", camera=camera,
        node_ids=np.array([node_id], np.int64), x=x, y=y, z=z,
        time_utc=[r[1] for r in rows], de_mm=vals[:, 0], dn_mm=vals[:, 1], dz_mm=vals[:, 2],
        mag_mm=vals[:, 3], sigma_mm=vals[:, 4],
        interpolated=np.array([bool(r[7]) for r in rows]),
        restart=np.array([bool(r[8]) for r in rows]), n_nodes=usable.astype(np.int64),
        status=status)


def _as_geometry(polygon):
    if isinstance(polygon, str):
        from shapely import wkt

        return wkt.loads(polygon)
    return polygon


def roi_history(store, polygon, name: str = "ROI", camera: str | None = None) -> History:
    """The mean series of the nodes inside ``polygon`` (site CRS; shapely geometry or WKT).

    On each date, over the nodes with a usable value: the mean vector ``de, dn, dz_mm``, its
    magnitude ``mag_mm`` (the magnitude of the mean, not the mean of the magnitudes, which the
    node noise biases upwards), and ``sigma_mm``, the mean of the nodes' σ — the σ of the mean
    when the node errors are fully correlated (camera-motion and atmospheric residuals are
    shared by neighbouring nodes), a conservative band. A date counts as interpolated when
    every value averaged on it is interpolated. With nodes of several cameras inside, the
    camera with the most nodes is used unless ``camera`` is given.

    Raises
    ------
    ValueError
        No node with a usable value inside the polygon.
    """
    from ..analysis import nodes_in_rois

    geom = _as_geometry(polygon)
    index = node_index(store)
    keep = np.ones(len(index), bool) if camera is None else index.camera == camera
    nodes = {"node_id": np.arange(int(keep.sum())), "x": index.x[keep], "y": index.y[keep],
             "z": index.z[keep]}
    inside = nodes_in_rois(nodes, [(name, geom)], space="map")["node_id"].to_numpy(int)
    if inside.size == 0:
        raise ValueError(f"{name}: no node with a position inside the polygon")
    cams, counts = np.unique(index.camera[keep][inside], return_counts=True)
    cam = str(cams[int(np.argmax(counts))])
    ids = index.node_id[keep][inside][index.camera[keep][inside] == cam]
    rows = _rows(store, cam, ids)
    times = sorted({r[1] for r in rows})
    ti = {t: i for i, t in enumerate(times)}
    T = len(times)
    acc = np.zeros((T, 4))
    n = np.zeros(T, np.int64)
    n_sig = np.zeros(T, np.int64)
    n_meas = np.zeros(T, np.int64)
    restart = np.zeros(T, bool)
    used = set()
    for r in rows:
        i = ti[r[1]]
        restart[i] |= bool(r[8])
        v = [_nan(x) for x in r[2:5]]
        if r[9] not in USABLE_STATUSES or not np.isfinite(v).all():
            continue
        acc[i, :3] += v
        n[i] += 1
        used.add(int(r[0]))
        n_meas[i] += not bool(r[7])
        s = _nan(r[6])
        if np.isfinite(s):
            acc[i, 3] += s
            n_sig[i] += 1
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = acc[:, :3] / n[:, None]
        sigma = np.where(n_sig > 0, acc[:, 3] / np.maximum(n_sig, 1), np.nan)
    if not used:
        raise ValueError(f"{name}: no node inside the polygon has a usable value (all masked)")
    ids = np.array(sorted(used), np.int64)
    interpolated = (n > 0) & (n_meas == 0)
    status = ["none" if k == 0 else "interpolated" if f else "ok"
              for k, f in zip(n, interpolated)]
    sel = (index.camera == cam) & np.isin(index.node_id, ids)
    x, y = float(index.x[sel].mean()), float(index.y[sel].mean())
    zs = index.z[sel][np.isfinite(index.z[sel])]
    z = float(zs.mean()) if zs.size else float("nan")
    return History(
        label=f"{name}: mean of {ids.size} nodes ({cam})", camera=cam, node_ids=ids,
        x=x, y=y, z=z, time_utc=times, de_mm=mean[:, 0], dn_mm=mean[:, 1], dz_mm=mean[:, 2],
        mag_mm=np.linalg.norm(mean, axis=1), sigma_mm=sigma, interpolated=interpolated,
        restart=restart, n_nodes=n, status=status)


# --------------------------------------------------------------------------- the RTS target
def load_targets(site_file):
    """``(targets, displacements)`` of a site's RTS (``[targets]`` of its ``site.toml``):
    DataFrames ``target_id, x, y, z`` and ``target_id, time_utc, de_mm, dn_mm, dz_mm``; None
    when the site has no targets or no series. Errors of the files propagate (InputError)."""
    from ..analysis import target_displacements
    from ..io.rts import read_rts_series, read_rts_targets
    from ..site import load_site

    site = load_site(site_file, check_files=False)
    t = site.targets
    if not t or not t.get("series"):
        return None
    targets = read_rts_targets(t["points"], t.get("id_field") or "id", crs=site.crs)
    rts = read_rts_series(t["series"], timezone=site.timezone)
    return targets, target_displacements(rts)


def target_history(history: History, targets, displacements, radius_m: float = 5.0
                   ) -> TargetHistory | None:
    """The series of the target nearest the history's position (horizontal distance ≤
    ``radius_m``) from the history's first to its last date, on the history's reference (see
    :class:`TargetHistory`); None when no target is near or none was observed then."""
    if targets is None or len(targets) == 0 or len(history) == 0 \
            or not np.isfinite([history.x, history.y]).all():
        return None
    d = np.hypot(targets["x"].to_numpy(float) - history.x,
                 targets["y"].to_numpy(float) - history.y)
    k = int(np.argmin(d))
    if not d[k] <= radius_m:
        return None
    tid = str(targets["target_id"].iloc[k])
    g = displacements[displacements["target_id"].astype(str) == tid]
    if len(g) == 0:
        return None
    t_s = np.array([ts.timestamp() for ts in g["time_utc"]], dtype=float)
    v = g[["de_mm", "dn_mm", "dz_mm"]].to_numpy(float)
    dates = np.array([t.timestamp() for t in history.dates])
    t0, t1 = dates[0], dates[-1]
    starts = np.concatenate([[t0], dates[1:][np.asarray(history.restart, bool)[1:]]])
    keep = (t_s >= t0) & (t_s <= t1)
    if not keep.any():
        return None
    t_k, v_k = t_s[keep], v[keep]
    seg = np.searchsorted(starts, t_k, side="right") - 1
    w = np.empty_like(v_k)
    for j, start in enumerate(starts):
        m = seg == j
        if not m.any():
            continue
        if t_s[0] <= start:  # the target's position at the start of the piece
            ref = np.array([np.interp(start, t_s, v[:, i]) for i in range(3)])
        else:
            ref = v_k[m][0]
        w[m] = v_k[m] - ref
    times = [ts.strftime("%Y-%m-%dT%H:%M:%SZ") for ts in g["time_utc"][keep]]
    return TargetHistory(tid, float(d[k]), times, w[:, 0], w[:, 1], w[:, 2],
                         seg.astype(np.int64))


# ----------------------------------------------------------------------------------- export
def _fmt(v) -> str:
    return "" if not np.isfinite(v) else f"{v:.3f}"


def write_history_csv(history: History, path) -> Path:
    """The history as CSV (one row per date, :data:`CSV_COLUMNS`; empty cells where no value),
    then, when there is a target, its rows with ``rts_de_mm, rts_dn_mm, rts_dz_mm`` and the
    target id (each date of either series in time order)."""
    path = Path(path)
    cols = list(CSV_COLUMNS)
    tg = history.target
    if tg is not None:
        cols += ["rts_target", "rts_de_mm", "rts_dn_mm", "rts_dz_mm"]
    rows = []
    for i, t in enumerate(history.time_utc):
        row = [t, _fmt(history.de_mm[i]), _fmt(history.dn_mm[i]), _fmt(history.dz_mm[i]),
               _fmt(history.mag_mm[i]), _fmt(history.sigma_mm[i]),
               int(history.interpolated[i]), int(history.restart[i]), int(history.n_nodes[i]),
               history.status[i]]
        rows.append((t, 0, row + ([""] * 4 if tg is not None else [])))
    if tg is not None:
        for j, t in enumerate(tg.time_utc):
            row = [t] + [""] * (len(CSV_COLUMNS) - 1) + [
                tg.target_id, _fmt(tg.de_mm[j]), _fmt(tg.dn_mm[j]), _fmt(tg.dz_mm[j])]
            rows.append((t, 1, row))
    rows.sort(key=lambda r: (r[0], r[1]))
    with open(path, "w", newline="", encoding="utf-8") as f:
        f.write(f"# DIPHORM displacement history: {history.label}; mm, east/north/up, "
                "cumulative since the first date; UTC\n")
        w = csv.writer(f)
        w.writerow(cols)
        w.writerows(r[2] for r in rows)
    return path
