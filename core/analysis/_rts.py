"""Comparison with the robotic total station (RTS) targets and IDW of their displacements
(paper §3.2, §4.2, Fig. 9 and 14).

For each target: its displacement from the first observation (mm, east/north/up); DIPHORM's
mean displacement of the usable nodes within ``radius_m`` of the target (3D distance between
the node on the reference surface and the target's position) at every DIPHORM date; the RTS
displacement linearly interpolated at those dates (from observations at most
``max_gap_hours`` apart); both re-referenced to their first common date (in each surface
epoch), then compared as magnitudes or along a direction ``(azimuth, inclination)``:
azimuth clockwise from north, inclination from the downward vertical (0° straight down, 90°
horizontal), e.g. 43° in §4.2. Differences are DIPHORM − RTS: ``bias_mm`` their mean,
``rmse_mm`` their RMS, ``r`` the Pearson correlation, ``n`` the number of dates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._series import USABLE_STATUSES, as_nodes_frame, as_series_frame

__all__ = [
    "RtsComparison",
    "compare_with_targets",
    "direction_vector",
    "diphorm_near_targets",
    "difference_statistics",
    "idw_grid",
    "target_displacements",
    "target_period_values",
]


def direction_vector(azimuth_deg: float, inclination_deg: float) -> np.ndarray:
    """Unit vector (east, north, up) of a direction: azimuth clockwise from north,
    inclination from the downward vertical (0 = down, 90 = horizontal, 180 = up)."""
    a, i = math.radians(azimuth_deg), math.radians(inclination_deg)
    return np.array([math.sin(i) * math.sin(a), math.sin(i) * math.cos(a), -math.cos(i)])


def _measure(D: np.ndarray, direction) -> np.ndarray:
    if direction is None:
        return np.linalg.norm(D, axis=1)
    return D @ direction_vector(*direction)


def target_displacements(rts_series):
    """RTS positions → displacement from each target's first observation.

    Parameters
    ----------
    rts_series : DataFrame
        ``target_id, time_utc, E, N, H`` (m) (:func:`~diphorm.core.io.rts.read_rts_series`).

    Returns
    -------
    DataFrame
        ``target_id, time_utc, de_mm, dn_mm, dz_mm``.
    """
    df = rts_series.sort_values(["target_id", "time_utc"], kind="stable").copy()
    first = df.groupby("target_id")[["E", "N", "H"]].transform("first")
    for c, k in (("de_mm", "E"), ("dn_mm", "N"), ("dz_mm", "H")):
        df[c] = (df[k] - first[k]) * 1000.0
    return df[["target_id", "time_utc", "de_mm", "dn_mm", "dz_mm"]].reset_index(drop=True)


def diphorm_near_targets(series, nodes, targets, radius_m: float = 5.0):
    """Mean DIPHORM displacement of the usable nodes within ``radius_m`` of each target.

    Parameters
    ----------
    series : DataFrame
        The node series.
    nodes : DataFrame
        Node positions ``node_id, x, y, z`` (site CRS, m).
    targets : DataFrame
        ``target_id, x, y, z`` (m); a NaN ``z`` uses the horizontal distance.
    radius_m : float
        Radius of the region around each target, m.

    Returns
    -------
    DataFrame
        ``target_id, time_utc, epoch, n, de_mm, dn_mm, dz_mm`` (one row per target and date
        with at least one node).
    """
    import pandas as pd

    if not radius_m > 0:
        raise ValueError(f"radius_m must be > 0, got {radius_m}")
    df = as_series_frame(series)
    nd = as_nodes_frame(nodes)
    P = nd[["x", "y", "z"]].to_numpy(np.float64)
    df = df[df["status"].isin(USABLE_STATUSES)]
    df = df[np.isfinite(df[["de_mm", "dn_mm", "dz_mm"]].to_numpy()).all(axis=1)]
    parts = []
    for tid, tx, ty, tz in targets[["target_id", "x", "y", "z"]].itertuples(index=False):
        d2 = (P[:, 0] - tx) ** 2 + (P[:, 1] - ty) ** 2
        if np.isfinite(tz):
            d2 = d2 + (P[:, 2] - tz) ** 2
        ids = nd["node_id"].to_numpy()[np.sqrt(d2) <= radius_m]
        g = df[df["node_id"].isin(ids)]
        if len(g) == 0:
            continue
        a = g.groupby(["time_utc", "epoch"]).agg(
            n=("node_id", "size"), de_mm=("de_mm", "mean"), dn_mm=("dn_mm", "mean"),
            dz_mm=("dz_mm", "mean")).reset_index()
        a.insert(0, "target_id", str(tid))
        parts.append(a)
    cols = ["target_id", "time_utc", "epoch", "n", "de_mm", "dn_mm", "dz_mm"]
    if not parts:
        return pd.DataFrame({c: [] for c in cols})
    return pd.concat(parts, ignore_index=True)[cols]


def _interp_rts(rts_t: np.ndarray, rts_d: np.ndarray, t: np.ndarray, max_gap_s: float):
    """Linear interpolation of (m, 3) RTS displacement at times t (seconds); NaN where the
    bracketing observations are more than ``max_gap_s`` apart or t is outside."""
    out = np.full((t.size, 3), np.nan)
    if rts_t.size == 0:
        return out
    j = np.searchsorted(rts_t, t, side="left")
    exact = (j < rts_t.size) & (rts_t[np.minimum(j, rts_t.size - 1)] == t)
    out[exact] = rts_d[j[exact]]
    inner = ~exact & (j > 0) & (j < rts_t.size)
    a, b = j[inner] - 1, j[inner]
    gap = rts_t[b] - rts_t[a]
    w = ((t[inner] - rts_t[a]) / gap)[:, None]
    vals = rts_d[a] * (1 - w) + rts_d[b] * w
    vals[gap > max_gap_s] = np.nan
    out[inner] = vals
    return out


def _metrics(diff: np.ndarray, a: np.ndarray, b: np.ndarray) -> dict:
    n = int(diff.size)
    if n == 0:
        return {"rmse_mm": None, "bias_mm": None, "r": None, "n": 0}
    r = None
    if n >= 3 and np.std(a) > 0 and np.std(b) > 0:
        r = float(np.corrcoef(a, b)[0, 1])
    return {"rmse_mm": float(np.sqrt(np.mean(diff ** 2))), "bias_mm": float(np.mean(diff)),
            "r": r, "n": n}


@dataclass
class RtsComparison:
    """Result of :func:`compare_with_targets`.

    Attributes
    ----------
    pairs : DataFrame
        ``target_id, time_utc, epoch, n_nodes, rts_mm, diphorm_mm, diff_mm`` and the vectors
        ``rts_de/dn/dz_mm, diphorm_de/dn/dz_mm`` (re-referenced to the common first date).
    metrics : dict
        Per target and ``overall``: ``rmse_mm, bias_mm, r, n`` (None where undefined).
    radius_m, direction : as given.
    """

    pairs: object
    metrics: dict
    radius_m: float
    direction: tuple | None = None
    settings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"radius_m": self.radius_m,
                "direction": None if self.direction is None else
                {"azimuth_deg": self.direction[0], "inclination_deg": self.direction[1]},
                "measure": "magnitude" if self.direction is None else "along direction",
                "targets": {k: v for k, v in self.metrics.items() if k != "overall"},
                "overall": self.metrics["overall"]}


def compare_with_targets(series, nodes, targets, rts_series, radius_m: float = 5.0,
                         direction: tuple | None = None, max_gap_hours: float = 6.0
                         ) -> RtsComparison:
    """Compare DIPHORM with the RTS targets over the same dates (see the module docstring).

    Parameters
    ----------
    series, nodes : DataFrame
        The node series and positions.
    targets : DataFrame
        ``target_id, x, y, z`` (:func:`~diphorm.core.io.rts.read_rts_targets`).
    rts_series : DataFrame
        ``target_id, time_utc, E, N, H`` (:func:`~diphorm.core.io.rts.read_rts_series`).
    radius_m : float
        Region around each target, m.
    direction : (azimuth_deg, inclination_deg), optional
        Compare the component along this direction instead of the magnitude.
    max_gap_hours : float
        Longest RTS gap interpolated across.
    """
    import pandas as pd

    near = diphorm_near_targets(series, nodes, targets, radius_m)
    rts = target_displacements(rts_series)
    rows = []
    for (tid, epoch), g in near.groupby(["target_id", "epoch"], sort=False):
        r = rts[rts["target_id"] == tid]
        if len(r) == 0:
            continue
        g = g.sort_values("time_utc")
        ts = (g["time_utc"] - pd.Timestamp("1970-01-01", tz="UTC")).dt.total_seconds()
        rs = (r["time_utc"] - pd.Timestamp("1970-01-01", tz="UTC")).dt.total_seconds()
        R = _interp_rts(rs.to_numpy(), r[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64),
                        ts.to_numpy(), max_gap_hours * 3600.0)
        D = g[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64)
        ok = np.isfinite(R).all(axis=1)
        if ok.sum() < 2:
            continue
        k0 = int(np.flatnonzero(ok)[0])          # the common first date: both re-referenced
        R, D = R - R[k0], D - D[k0]
        sel = ok.copy()
        sel[k0] = False
        for k in np.flatnonzero(sel):
            rows.append((tid, g["time_utc"].iloc[k], epoch, int(g["n"].iloc[k]), *R[k], *D[k]))
    cols = ["target_id", "time_utc", "epoch", "n_nodes", "rts_de_mm", "rts_dn_mm", "rts_dz_mm",
            "diphorm_de_mm", "diphorm_dn_mm", "diphorm_dz_mm"]
    pairs = pd.DataFrame(rows, columns=cols)
    Rv = pairs[["rts_de_mm", "rts_dn_mm", "rts_dz_mm"]].to_numpy(np.float64)
    Dv = pairs[["diphorm_de_mm", "diphorm_dn_mm", "diphorm_dz_mm"]].to_numpy(np.float64)
    pairs["rts_mm"] = _measure(Rv, direction) if len(pairs) else np.zeros(0)
    pairs["diphorm_mm"] = _measure(Dv, direction) if len(pairs) else np.zeros(0)
    pairs["diff_mm"] = pairs["diphorm_mm"] - pairs["rts_mm"]
    metrics = {}
    for tid in targets["target_id"].astype(str):
        g = pairs[pairs["target_id"] == tid]
        metrics[tid] = _metrics(g["diff_mm"].to_numpy(), g["rts_mm"].to_numpy(),
                                g["diphorm_mm"].to_numpy())
    metrics["overall"] = _metrics(pairs["diff_mm"].to_numpy(), pairs["rts_mm"].to_numpy(),
                                  pairs["diphorm_mm"].to_numpy())
    return RtsComparison(pairs=pairs, metrics=metrics, radius_m=float(radius_m),
                         direction=None if direction is None else tuple(map(float, direction)),
                         settings={"max_gap_hours": max_gap_hours})


def idw_grid(x, y, values, grid, power: float = 2.0, radius: float | None = None
             ) -> np.ndarray:
    """Inverse-distance-weighted values of scattered points on a grid (our own IDW).

    Each cell centre gets ``Σ w_i v_i / Σ w_i`` with ``w_i = 1 / d_i^power`` over the points
    within ``radius`` (map units; all points if None); a cell with no point in range is NaN,
    a cell centre on a point takes its value.

    Parameters
    ----------
    x, y, values : (n,) float
        Points and their values (NaN values are dropped).
    grid : :class:`~diphorm.core.products.Grid`
        Target grid.
    power : float
        Distance exponent (> 0).
    radius : float, optional
        Search radius (map units).

    Returns
    -------
    (rows, cols) float64.
    """
    x, y, v = (np.asarray(a, np.float64) for a in (x, y, values))
    if not power > 0:
        raise ValueError(f"IDW power must be > 0, got {power}")
    if radius is not None and not radius > 0:
        raise ValueError(f"IDW radius must be > 0, got {radius}")
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(v)
    x, y, v = x[ok], y[ok], v[ok]
    X, Y = grid.centres()
    num = np.zeros(X.shape)
    den = np.zeros(X.shape)
    exact = np.full(X.shape, np.nan)
    for xi, yi, vi in zip(x, y, v):      # targets are few (tens): one pass per target
        d = np.hypot(X - xi, Y - yi)
        use = np.ones(d.shape, bool) if radius is None else d <= radius
        on = d < 1e-9
        exact[on] = vi
        with np.errstate(divide="ignore"):
            w = np.where(use & ~on, d ** (-power), 0.0)
        num += w * vi
        den += w
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(den > 0, num / den, np.nan)
    return np.where(np.isfinite(exact), exact, out)


def difference_statistics(a: np.ndarray, b: np.ndarray) -> dict:
    """Statistics of ``a − b`` where both are finite: ``n, mean_mm, std_mm, rmse_mm,
    median_mm, mad_mm, p05_mm, p95_mm`` (None when empty)."""
    d = (np.asarray(a, np.float64) - np.asarray(b, np.float64)).ravel()
    d = d[np.isfinite(d)]
    if d.size == 0:
        return {"n": 0, "mean_mm": None, "std_mm": None, "rmse_mm": None, "median_mm": None,
                "mad_mm": None, "p05_mm": None, "p95_mm": None}
    med = float(np.median(d))
    p05, p95 = np.percentile(d, [5, 95])
    return {"n": int(d.size), "mean_mm": float(d.mean()),
            "std_mm": float(d.std(ddof=1)) if d.size > 1 else 0.0,
            "rmse_mm": float(np.sqrt(np.mean(d ** 2))), "median_mm": med,
            "mad_mm": float(np.median(np.abs(d - med))), "p05_mm": float(p05),
            "p95_mm": float(p95)}


def target_period_values(rts_series, targets, t_from, t_to, direction: tuple | None = None,
                         max_gap_hours: float = 6.0):
    """Each target's displacement over ``(t_from, t_to)`` from its interpolated RTS positions.

    Returns
    -------
    DataFrame
        ``target_id, x, y, de_mm, dn_mm, dz_mm, value_mm`` (``value_mm``: the magnitude, or the
        component along ``direction``); NaN where the RTS has no observation near a date.
    """
    import pandas as pd

    from ._series import to_utc

    epoch0 = pd.Timestamp("1970-01-01", tz="UTC")
    ts = np.array([(to_utc(t) - epoch0).total_seconds() for t in (t_from, t_to)])
    rts = target_displacements(rts_series)
    rows = []
    for tid, x, y in targets[["target_id", "x", "y"]].itertuples(index=False):
        r = rts[rts["target_id"] == str(tid)]
        R = _interp_rts((r["time_utc"] - epoch0).dt.total_seconds().to_numpy(),
                        r[["de_mm", "dn_mm", "dz_mm"]].to_numpy(np.float64), ts,
                        max_gap_hours * 3600.0)
        d = R[1] - R[0]
        rows.append((str(tid), x, y, *d, float(_measure(d[None], direction)[0])))
    return pd.DataFrame(rows, columns=["target_id", "x", "y", "de_mm", "dn_mm", "dz_mm",
                                       "value_mm"])
