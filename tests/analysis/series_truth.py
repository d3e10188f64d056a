"""Constructed node series with a known displacement field (shared by the analysis and
products tests).

Nodes on a regular grid of a tilted plane in UTM-like coordinates (large eastings, so float32
would lose millimetres); the cumulative displacement of node ``(x, y)`` at day ``t`` is
``field(x, y) · f(t)``, with ``field`` linear in x, y — so a linear interpolation between
nodes is exact, and any error of a raster is the product's, not the test's.
"""

from __future__ import annotations

import datetime as dt

import numpy as np
import pandas as pd

CRS = "EPSG:32633"
X0, Y0, Z0 = 285_000.0, 5_146_000.0, 700.0
T0 = dt.datetime(2023, 10, 10, 11, 30, tzinfo=dt.timezone.utc)


def nodes_grid(nx: int = 12, ny: int = 9, spacing: float = 4.0) -> pd.DataFrame:
    """Node positions on a plane dipping to the south (z falls with y… rises with y)."""
    xs = X0 + spacing * np.arange(nx)
    ys = Y0 + spacing * np.arange(ny)
    XX, YY = np.meshgrid(xs, ys)
    x, y = XX.ravel(), YY.ravel()
    z = Z0 + 0.3 * (y - Y0) + 0.05 * (x - X0)
    col = 20.0 * np.tile(np.arange(nx), ny) + 10.0
    row = 20.0 * np.repeat(np.arange(ny)[::-1], nx) + 10.0
    return pd.DataFrame({"node_id": np.arange(x.size, dtype=np.int64) + 1, "x": x, "y": y,
                         "z": z, "col": col, "row": row})


def field_mm(x, y) -> np.ndarray:
    """Displacement per unit of f(t) (mm), (n, 3) east, north, up: linear in x, y."""
    dx, dy = np.asarray(x) - X0, np.asarray(y) - Y0
    return np.column_stack([2.0 + 0.10 * dx, -5.0 - 0.05 * dy + 0.02 * dx, -3.0 - 0.04 * dy])


def make_series(nodes: pd.DataFrame, days, f=lambda t: t / 10.0, camera: str = "cam1",
                status_of=None) -> pd.DataFrame:
    """Long node series at ``T0 + days``: cumulative displacement ``field · f(day)``."""
    rows = []
    F = field_mm(nodes["x"].to_numpy(), nodes["y"].to_numpy())
    for d in days:
        t = T0 + dt.timedelta(days=float(d))
        D = F * f(float(d))
        st = np.array(["ok"] * len(nodes), dtype=object)
        if status_of is not None:
            st = status_of(float(d), nodes, st)
        frame = pd.DataFrame({
            "node_id": nodes["node_id"].to_numpy(), "camera": camera, "time_utc": t,
            "de_mm": D[:, 0], "dn_mm": D[:, 1], "dz_mm": D[:, 2],
            "mag_mm": np.linalg.norm(D, axis=1), "sigma_mm": 0.5, "vel_mm_d": np.nan,
            "ncc": 0.9, "theta_deg": 40.0, "gsd_m": 0.02, "status": st,
            "interpolated": st == "interpolated", "epoch": "e0"})
        rej = ~np.isin(st, ["ok", "interpolated"])
        frame.loc[rej, ["de_mm", "dn_mm", "dz_mm", "mag_mm"]] = np.nan
        rows.append(frame)
    out = pd.concat(rows, ignore_index=True)
    out["time_utc"] = pd.to_datetime(out["time_utc"], utc=True)
    return out
