"""Node series and node positions as validated DataFrames, and the displacement of a period.

A node series is the long table the monitoring run writes (one row per node, camera and date):
``node_id, camera, time_utc, de_mm, dn_mm, dz_mm, mag_mm, sigma_mm, vel_mm_d, ncc, theta_deg,
gsd_m, status, interpolated, epoch``, where ``de/dn/dz_mm`` are the cumulative displacement
(east, north, up; mm) since the start of the record or of the surface epoch, at ``time_utc``
(timezone-aware, UTC). Node positions are ``node_id, x, y, z`` (site CRS, m, float64; the
node on the reference surface) and ``col, row`` (px, node centre in the undistorted
reference image).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "NODE_COLUMNS",
    "PERIOD_COLUMNS",
    "SERIES_COLUMNS",
    "USABLE_STATUSES",
    "as_nodes_frame",
    "as_series_frame",
    "period_displacement",
    "to_utc",
]

#: Columns a node series must have (others are kept).
SERIES_COLUMNS = ("node_id", "time_utc", "de_mm", "dn_mm", "dz_mm", "status")
#: Optional columns, filled with NaN / defaults when absent.
_OPTIONAL = {"camera": "", "mag_mm": np.nan, "sigma_mm": np.nan, "vel_mm_d": np.nan,
             "ncc": np.nan, "theta_deg": np.nan, "gsd_m": np.nan, "interpolated": False,
             "epoch": ""}
#: Columns of a node-position table.
NODE_COLUMNS = ("node_id", "x", "y", "z")
#: Statuses whose values are measurements (or their temporal interpolation) to use;
#: ``transient`` is a date whose patch changed on that photo alone (snow…), interpolated — NaN,
#: and so unused, before a record's first clear date.
USABLE_STATUSES = ("ok", "interpolated", "transient")
#: Columns of :func:`period_displacement`.
PERIOD_COLUMNS = ("node_id", "camera", "date_from", "date_to", "days", "de_mm", "dn_mm",
                  "dz_mm", "dh_mm", "mag_mm", "vel_mm_d", "ncc", "theta_deg", "gsd_m",
                  "sigma_mm", "status", "epoch")


def to_utc(t) -> "pd.Timestamp":  # noqa: F821 - pandas imported lazily
    """A datetime / ISO string / Timestamp → a UTC ``pandas.Timestamp``; naive times are refused."""
    import pandas as pd

    ts = pd.Timestamp(t)
    if ts.tzinfo is None:
        raise ValueError(f"time {t!r} has no time zone: give an aware datetime or a 'Z' suffix")
    return ts.tz_convert("UTC")


def _frame(data, name: str):
    import pandas as pd

    if isinstance(data, pd.DataFrame):
        return data.copy()
    if isinstance(data, dict):
        return pd.DataFrame({k: np.asarray(v) for k, v in data.items()})
    raise TypeError(f"{name} must be a pandas DataFrame or a dict of arrays, got "
                    f"{type(data).__name__}")


def as_series_frame(series):
    """Validate a node series → DataFrame sorted by node, camera, time.

    Parameters
    ----------
    series : DataFrame or dict of arrays
        Columns :data:`SERIES_COLUMNS` at least; ``time_utc`` timezone-aware (any zone,
        converted to UTC) or ISO strings with an offset.

    Raises
    ------
    ValueError
        A missing column or naive times (the message names them).
    """
    import pandas as pd

    df = _frame(series, "series")
    missing = [c for c in SERIES_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"node series lacks column(s) {', '.join(missing)}")
    for c, v in _OPTIONAL.items():
        if c not in df.columns:
            df[c] = v
    t = pd.to_datetime(df["time_utc"], utc=False)
    if getattr(t.dt, "tz", None) is None:
        raise ValueError("node series: time_utc has no time zone; store UTC-aware times")
    df["time_utc"] = t.dt.tz_convert("UTC")
    df["node_id"] = df["node_id"].astype(np.int64)
    df["camera"] = df["camera"].astype(str)
    df["status"] = df["status"].astype(str)
    df["epoch"] = df["epoch"].astype(str)
    for c in ("de_mm", "dn_mm", "dz_mm", "mag_mm", "sigma_mm", "vel_mm_d", "ncc", "theta_deg",
              "gsd_m"):
        df[c] = pd.to_numeric(df[c], errors="coerce").astype(np.float64)
    bad_mag = ~np.isfinite(df["mag_mm"].to_numpy())
    if bad_mag.any():
        d = df.loc[bad_mag, ["de_mm", "dn_mm", "dz_mm"]].to_numpy()
        df.loc[bad_mag, "mag_mm"] = np.sqrt((d ** 2).sum(axis=1))
    return df.sort_values(["node_id", "camera", "time_utc"], kind="stable").reset_index(drop=True)


def as_nodes_frame(nodes):
    """Validate node positions → DataFrame with float64 ``x, y, z`` (and ``col, row`` if given)."""
    df = _frame(nodes, "nodes")
    missing = [c for c in NODE_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"node positions lack column(s) {', '.join(missing)}")
    df["node_id"] = df["node_id"].astype(np.int64)
    for c in ("x", "y", "z", "col", "row"):
        if c in df.columns:
            df[c] = df[c].astype(np.float64)
    if df["node_id"].duplicated().any():
        raise ValueError("node positions: node_id is not unique")
    return df.reset_index(drop=True)


def period_displacement(series, t_from, t_to):
    """Displacement of every node over the period ``(t_from, t_to]``.

    For each node (and camera) the end value is its last usable row (status in
    :data:`USABLE_STATUSES`) with ``t_from < time ≤ t_to``, the start value its last usable
    row with ``time ≤ t_from`` in the same surface epoch. Without such a start row (the period
    begins before the node's record or in an earlier epoch) the start is the zero of the
    cumulative series: ``date_from`` is then the node's first date in the end row's epoch.
    A node without a usable end row keeps its row with NaN values and the status of its last
    row in the period (``no_data`` when it has none).

    Returns
    -------
    DataFrame
        :data:`PERIOD_COLUMNS`: ``date_from, date_to`` (UTC), ``days``, ``de/dn/dz_mm`` (end −
        start), ``dh_mm`` (horizontal), ``mag_mm`` (3D), ``vel_mm_d = mag_mm / days``; ``ncc,
        theta_deg, gsd_m, sigma_mm, status, epoch`` of the end row (``sigma_mm`` is the end
        row's 1σ, a conservative bound for the difference).
    """
    import pandas as pd

    df = as_series_frame(series)
    t_from, t_to = to_utc(t_from), to_utc(t_to)
    if not t_to > t_from:
        raise ValueError(f"period end {t_to} is not after its start {t_from}")
    keys = ["node_id", "camera"]
    usable = df["status"].isin(USABLE_STATUSES).to_numpy() & np.isfinite(
        df[["de_mm", "dn_mm", "dz_mm"]].to_numpy()).all(axis=1)
    inside = ((df["time_utc"] > t_from) & (df["time_utc"] <= t_to)).to_numpy()
    end = df[usable & inside].groupby(keys, sort=False).tail(1)
    start = df[usable & (df["time_utc"] <= t_from).to_numpy()]
    first = df.groupby(keys + ["epoch"], sort=False)["time_utc"].min().rename("epoch_start")
    # the last usable row before the period, per node, camera and epoch
    start = start.groupby(keys + ["epoch"], sort=False).tail(1)
    start = start[keys + ["epoch", "time_utc", "de_mm", "dn_mm", "dz_mm"]].rename(
        columns={"time_utc": "t0", "de_mm": "de0", "dn_mm": "dn0", "dz_mm": "dz0"})
    out = end.merge(start, on=keys + ["epoch"], how="left")
    out = out.merge(first.reset_index(), on=keys + ["epoch"], how="left")
    no_start = out["t0"].isna().to_numpy()
    for c in ("de0", "dn0", "dz0"):
        out[c] = out[c].fillna(0.0)
    out["date_from"] = out["t0"].where(~no_start, out["epoch_start"])
    out["date_to"] = out["time_utc"]
    de = out["de_mm"].to_numpy() - out["de0"].to_numpy()
    dn = out["dn_mm"].to_numpy() - out["dn0"].to_numpy()
    dz = out["dz_mm"].to_numpy() - out["dz0"].to_numpy()
    days = (out["date_to"] - out["date_from"]).dt.total_seconds().to_numpy() / 86400.0
    res = pd.DataFrame({
        "node_id": out["node_id"].to_numpy(), "camera": out["camera"].to_numpy(),
        "date_from": out["date_from"].to_numpy(), "date_to": out["date_to"].to_numpy(),
        "days": days, "de_mm": de, "dn_mm": dn, "dz_mm": dz, "dh_mm": np.hypot(de, dn),
        "mag_mm": np.sqrt(de * de + dn * dn + dz * dz),
    })
    with np.errstate(divide="ignore", invalid="ignore"):
        res["vel_mm_d"] = np.where(days > 0, res["mag_mm"].to_numpy() / days, np.nan)
    for c in ("ncc", "theta_deg", "gsd_m", "sigma_mm", "status", "epoch"):
        res[c] = out[c].to_numpy()
    # nodes without a usable end row: keep them, with the status of their last row in the period
    seen = set(zip(res["node_id"], res["camera"]))
    rest = df[inside].groupby(keys, sort=False).tail(1)
    rest = rest[[k not in seen for k in zip(rest["node_id"], rest["camera"])]]
    all_nodes = df.groupby(keys, sort=False).tail(1)
    known = seen | set(zip(rest["node_id"], rest["camera"]))
    none = all_nodes[[k not in known for k in zip(all_nodes["node_id"], all_nodes["camera"])]]
    extra = []
    for part, status in ((rest, None), (none, "no_data")):
        if len(part) == 0:
            continue
        e = pd.DataFrame({"node_id": part["node_id"].to_numpy(),
                          "camera": part["camera"].to_numpy()})
        e["date_from"] = pd.Series([t_from] * len(part), dtype=res["date_from"].dtype
                                   if len(res) else "datetime64[ns, UTC]").to_numpy()
        e["date_to"] = (part["time_utc"].to_numpy() if status is None
                        else pd.Series([t_to] * len(part)).to_numpy())
        for c in ("days", "de_mm", "dn_mm", "dz_mm", "dh_mm", "mag_mm", "vel_mm_d", "ncc",
                  "theta_deg", "gsd_m", "sigma_mm"):
            e[c] = np.nan
        e["status"] = part["status"].to_numpy() if status is None else status
        e["epoch"] = part["epoch"].to_numpy()
        extra.append(e)
    if extra:
        res = pd.concat([res] + extra, ignore_index=True)
    for c in ("date_from", "date_to"):
        res[c] = pd.to_datetime(res[c], utc=True)
    return res.sort_values(keys, kind="stable").reset_index(drop=True)[list(PERIOD_COLUMNS)]
