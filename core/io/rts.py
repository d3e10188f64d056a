"""Robotic total station (RTS) targets: the point layer and the observation series.

Targets: a point layer (shapefile, GeoPackage… anything geopandas reads) in the site CRS with
an id field. Series: a CSV with one row per target and observation: ``target_id`` (or ``id``),
``datetime`` (or ``time_utc``; ISO-8601 with an offset or ``Z``), ``E, N, H`` (or ``x, y,
z``; site CRS, m). Times without an offset are refused unless a time zone is given.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["read_rts_series", "read_rts_targets"]

_ALIASES = {"target_id": ("target_id", "id", "target"),
            "time_utc": ("datetime", "time_utc", "time", "date"),
            "E": ("E", "x", "easting"), "N": ("N", "y", "northing"), "H": ("H", "z", "height")}


def read_rts_targets(path, id_field: str = "id", crs: str | None = None):
    """Read the target layer → DataFrame ``target_id, x, y, z`` (float64, site CRS, m).

    Raises
    ------
    InputError
        Missing file or id field, non-point geometry, or a CRS different from ``crs``.
    """
    import geopandas as gpd
    import pandas as pd

    from ..crs import same_crs

    p = Path(path)
    if not p.exists():
        raise InputError(f"RTS target layer not found: {p}")
    try:
        gdf = gpd.read_file(p)
    except Exception as exc:  # fiona and pyogrio raise different types
        raise InputError(f"cannot read the RTS target layer {p}: {exc}") from exc
    if id_field not in gdf.columns:
        raise InputError(f"{p}: no field {id_field!r} (fields: {', '.join(map(str, gdf.columns))})"
                         "; set targets.id_field in site.toml")
    if crs is not None and gdf.crs is not None and not same_crs(gdf.crs.to_wkt(), crs):
        raise InputError(f"{p}: targets are in {gdf.crs.to_string()}, the site in {crs}; "
                         "reproject the layer")
    if not (gdf.geometry.geom_type == "Point").all():
        raise InputError(f"{p}: every target must be a point")
    z = [g.z if g.has_z else np.nan for g in gdf.geometry]
    return pd.DataFrame({"target_id": gdf[id_field].astype(str).to_numpy(),
                         "x": gdf.geometry.x.to_numpy(np.float64),
                         "y": gdf.geometry.y.to_numpy(np.float64),
                         "z": np.asarray(z, np.float64)})


def _column(df, key: str, path: Path) -> str:
    for name in _ALIASES[key]:
        if name in df.columns:
            return name
    raise InputError(f"{path}: no column {' / '.join(_ALIASES[key])}")


def read_rts_series(path, timezone: str | None = None):
    """Read an RTS series CSV → DataFrame ``target_id, time_utc (UTC), E, N, H`` (m).

    Parameters
    ----------
    path : str or Path
        The CSV.
    timezone : str, optional
        IANA zone of times written without an offset (else such times are an error).
    """
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise InputError(f"RTS series not found: {p}")
    df = pd.read_csv(p, comment="#", dtype={c: str for c in _ALIASES["target_id"]})
    cols = {k: _column(df, k, p) for k in _ALIASES}
    text = df[cols["time_utc"]].astype(str)
    try:
        t = pd.to_datetime(text, utc=False, format="ISO8601")
    except (TypeError, ValueError):
        try:
            t = pd.to_datetime(text, utc=False)
        except (TypeError, ValueError) as exc:
            raise InputError(f"{p}: column {cols['time_utc']} has a time that is not "
                             f"ISO-8601: {exc}") from None
    if getattr(t.dt, "tz", None) is None:
        if timezone is None:
            raise InputError(f"{p}: times in {cols['time_utc']} have no offset; write them in "
                             "UTC with a 'Z' or give the time zone")
        t = t.dt.tz_localize(timezone)
    out = pd.DataFrame({"target_id": df[cols["target_id"]].astype(str).to_numpy(),
                        "time_utc": t.dt.tz_convert("UTC")})
    for k in ("E", "N", "H"):
        v = pd.to_numeric(df[cols[k]], errors="coerce").to_numpy(np.float64)
        if np.isnan(v).any():
            line = int(np.flatnonzero(np.isnan(v))[0]) + 2
            raise InputError(f"{p}, line {line}: column {cols[k]} is not a number")
        out[k] = v
    return out.sort_values(["target_id", "time_utc"], kind="stable").reset_index(drop=True)
