"""Node tables of an image correlation: CSV and GeoPackage point layers.

CSV columns are exactly ``x,y,u,v,ncc,sigma,status`` (px, px, px, px, –, px, text); a value
that was not measured (NaN) is an empty field, which QGIS and pandas read as NULL/NaN. The
GeoPackage is a point layer in *image space*: a node at pixel ``(x, y)`` is the point
:func:`~diphorm.core.io.rasters.pixel_to_map` ``(x, y) = (x + 0.5, −(y + 0.5))``, so the layer
overlays the reference photo opened as a raster in QGIS; it has the same attributes and no CRS.
Both writers write a temporary file next to the target and rename it (atomic).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = [
    "NODE_COLUMNS",
    "read_nodes_csv",
    "read_nodes_gpkg",
    "write_nodes",
    "write_nodes_csv",
    "write_nodes_gpkg",
]

#: Columns of a node table, in file order.
NODE_COLUMNS = ("x", "y", "u", "v", "ncc", "sigma", "status")
_FORMATS = {"x": "%.2f", "y": "%.2f", "u": "%.5f", "v": "%.5f", "ncc": "%.5f",
            "sigma": "%.5f"}


def _tmp_name(path: Path) -> Path:
    return path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")


def _columns(result) -> dict:
    return {"x": np.asarray(result.x, float), "y": np.asarray(result.y, float),
            "u": np.asarray(result.u, float), "v": np.asarray(result.v, float),
            "ncc": np.asarray(result.ncc, float), "sigma": np.asarray(result.sigma, float),
            "status": np.asarray(result.status, dtype=str)}


def write_nodes_csv(path, result) -> Path:
    """Write a :class:`~diphorm.core.dic.DicResult` as CSV ``x,y,u,v,ncc,sigma,status``.

    Parameters
    ----------
    path : str or Path
        Target file (parent folders are created).
    result : DicResult
        Anything with arrays ``x, y, u, v, ncc, sigma`` (px) and ``status`` (names).

    Returns
    -------
    Path
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = _columns(result)
    tmp = _tmp_name(path)
    try:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            fh.write(",".join(NODE_COLUMNS) + "\n")
            fh.write(_csv_body(cols))
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _csv_body(cols: dict) -> str:
    """All rows as one string, formatted by a single C-level ``%`` over every field (no Python
    per row); a non-finite number becomes an empty field."""
    n = cols["x"].size
    if n == 0:
        return ""
    table = np.empty((n, len(NODE_COLUMNS)), dtype=object)
    for j, name in enumerate(NODE_COLUMNS):
        table[:, j] = cols[name]
    row = ",".join(_FORMATS.get(name, "%s") for name in NODE_COLUMNS) + "\n"
    text = (row * n) % tuple(table.ravel().tolist())
    # x and y are always finite (first two fields): every NaN/inf follows a comma. Status names
    # contain no such words.
    for token in (",nan", ",-inf", ",inf"):
        text = text.replace(token, ",")
    return text


def _grid_shape(x: np.ndarray, y: np.ndarray) -> tuple:
    """(rows, cols) if the nodes are a full row-major grid, else (1, N)."""
    ux, uy = np.unique(x), np.unique(y)
    n = x.size
    if n and ux.size * uy.size == n:
        xx, yy = np.meshgrid(ux, uy)
        if np.array_equal(xx.ravel(), x) and np.array_equal(yy.ravel(), y):
            return (uy.size, ux.size)
    return (1, n)


def _result_from_columns(cols: dict, source: Path):
    from ..dic import DicResult, status_codes

    try:
        codes = status_codes(cols["status"])
    except ValueError as exc:
        raise InputError(f"{source}: {exc}") from exc
    x, y = cols["x"], cols["y"]
    return DicResult(x=x, y=y, u=cols["u"], v=cols["v"], ncc=cols["ncc"], sigma=cols["sigma"],
                     status_code=codes, shape=_grid_shape(x, y), params=None)


def read_nodes_csv(path):
    """Read a node CSV written by :func:`write_nodes_csv` (or by hand with the same header).

    Parameters
    ----------
    path : str or Path
        A CSV whose header contains ``x,y,u,v,ncc,sigma,status`` (any order, extra columns
        ignored). Empty numeric fields are NaN.

    Returns
    -------
    DicResult
        Arrays ``x, y, u, v, ncc, sigma`` (float64, px), ``status``; ``shape`` is the grid
        ``(rows, cols)`` when the nodes form a full row-major grid, else ``(1, N)``;
        ``params`` is None.

    Raises
    ------
    InputError
        Missing file, missing column, a non-numeric value or an unknown status (the message
        names the file, the column and the line).
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"node table not found: {path}")
    import csv

    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        missing = [c for c in NODE_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(f"{path}: missing column(s) {', '.join(missing)}; expected header "
                             f"{','.join(NODE_COLUMNS)}")
        data = {c: [] for c in NODE_COLUMNS}
        for line, row in enumerate(reader, start=2):
            for c in NODE_COLUMNS[:-1]:
                text = (row[c] or "").strip()
                try:
                    data[c].append(float(text) if text else np.nan)
                except ValueError:
                    raise InputError(f"{path}, line {line}: column {c} is not a number: "
                                     f"{text!r}") from None
            data["status"].append((row["status"] or "").strip())
    cols = {c: np.asarray(data[c], dtype=float) for c in NODE_COLUMNS[:-1]}
    for c in ("x", "y"):
        if not np.isfinite(cols[c]).all():
            raise InputError(f"{path}: column {c} has empty values; every node needs x and y")
    cols["status"] = np.asarray(data["status"], dtype=str)
    return _result_from_columns(cols, path)


def _mark_cartesian(path: Path, layer: str) -> None:
    # Without a CRS, fiona writes srs_id 0 ("undefined geographic") and pyogrio a custom 99999;
    # image space is the GeoPackage's "undefined Cartesian SRS", id −1 (present in every file).
    import sqlite3

    con = sqlite3.connect(str(path))
    try:
        with con:
            con.execute("UPDATE gpkg_contents SET srs_id = -1 WHERE table_name = ?", (layer,))
            con.execute("UPDATE gpkg_geometry_columns SET srs_id = -1 WHERE table_name = ?",
                        (layer,))
    finally:
        con.close()


def write_nodes_gpkg(path, result, layer: str = "nodes") -> Path:
    """Write the nodes as a GeoPackage point layer in image-space map coordinates.

    Geometry: ``(x + 0.5, −(y + 0.5))`` (:func:`~diphorm.core.io.rasters.pixel_to_map`), no
    CRS; attributes ``x, y, u, v, ncc, sigma`` (float, px; NULL where not measured) and
    ``status`` (text). Works with geopandas 0.12 + fiona and geopandas ≥ 1 + pyogrio.
    The file is replaced as a whole (temporary name, then rename).
    """
    import geopandas as gpd

    from .layers import to_gpkg  # (sqlite3: not for a CSV)
    from .rasters import pixel_to_map

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = _columns(result)
    mx, my = pixel_to_map(cols["x"], cols["y"])
    frame = gpd.GeoDataFrame({c: cols[c] for c in NODE_COLUMNS},
                             geometry=gpd.points_from_xy(mx, my), crs=None)
    tmp = _tmp_name(path)
    try:
        if tmp.exists():
            tmp.unlink()
        with warnings.catch_warnings():  # "no CRS" is intended: image space
            warnings.simplefilter("ignore", UserWarning)
            to_gpkg(frame, tmp, layer)
        _mark_cartesian(tmp, layer)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def read_nodes_gpkg(path, layer: str = "nodes"):
    """Read a node layer written by :func:`write_nodes_gpkg` → :class:`DicResult` (see
    :func:`read_nodes_csv` for ``shape`` and ``params``)."""
    import geopandas as gpd

    path = Path(path)
    if not path.is_file():
        raise InputError(f"node layer not found: {path}")
    try:
        frame = gpd.read_file(path, layer=layer)
    except Exception as exc:  # fiona and pyogrio raise different types
        raise InputError(f"cannot read layer {layer!r} of {path}: {exc}") from exc
    missing = [c for c in NODE_COLUMNS if c not in frame.columns]
    if missing:
        raise InputError(f"{path}, layer {layer}: missing attribute(s) {', '.join(missing)}")
    cols = {c: frame[c].to_numpy(dtype=float, na_value=np.nan) for c in NODE_COLUMNS[:-1]}
    cols["status"] = frame["status"].astype(str).to_numpy()
    return _result_from_columns(cols, path)


def write_nodes(path, result) -> Path:
    """Write by extension: ``.csv`` → :func:`write_nodes_csv`, ``.gpkg`` → :func:`write_nodes_gpkg`.

    Raises
    ------
    InputError
        For any other extension.
    """
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        return write_nodes_csv(path, result)
    if suffix == ".gpkg":
        return write_nodes_gpkg(path, result)
    raise InputError(f"cannot write nodes to {path}: use a .csv or .gpkg file name")
