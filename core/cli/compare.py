"""``diphorm compare``: DIPHORM against the robotic total-station targets (paper §4.2, Fig. 14).

Examples::

    diphorm compare SITE --json                       # the site's targets and its store
    diphorm compare SITE --radius 5 --direction 180,43 --plot fig14.png
    diphorm compare --targets rts/targets.shp --series rts/series.csv \\
        --nodes node_series.csv --radius 5 --json

With SITE the targets, their series and the id field come from its ``site.toml``
``[targets]`` (``--targets``/``--series`` override them) and DIPHORM's node series from the
site's store (``diphorm run`` wrote it; ``--camera`` picks the camera, default the first with
a series). ``--nodes`` instead reads a node-series CSV (one row per node and date:
``node_id, time_utc, de_mm, dn_mm, dz_mm, status`` and the node position ``x, y, z``, or
those in ``--positions``).
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError

NAME = "compare"


def register(subparsers, common) -> None:
    p = subparsers.add_parser(
        NAME, parents=[common], help="compare DIPHORM with the RTS targets (RMSE, bias, r)",
        description=(
            "For every total-station target: its displacement from its first observation, "
            "DIPHORM's mean displacement of the nodes within --radius metres of it over the "
            "same dates (both from their first common date), compared as magnitudes or along "
            "--direction AZ,INC (azimuth clockwise from north, inclination from the downward "
            "vertical, degrees; e.g. 180,43). Prints RMSE, bias (DIPHORM − RTS), correlation r "
            "and the number of dates n per target and overall (mm). Example: diphorm compare "
            "--targets rts/targets.shp --series rts/series.csv --nodes node_series.csv "
            "--radius 5 --json"),
    )
    p.add_argument("site", nargs="?", metavar="SITE",
                   help="site folder or site.toml: its targets, their series and its store's "
                        "node series")
    p.add_argument("--targets", metavar="FILE", help="target point layer (.shp, .gpkg)")
    p.add_argument("--series", metavar="CSV",
                   help="RTS series: target_id, datetime (ISO with offset), E, N, H (m)")
    p.add_argument("--nodes", metavar="CSV",
                   help="DIPHORM node series instead of the site's store: node_id, time_utc, "
                        "de_mm, dn_mm, dz_mm, status (+ x, y, z unless --positions)")
    p.add_argument("--camera", metavar="ID",
                   help="camera whose series the store gives (default: the first with one)")
    p.add_argument("--positions", metavar="CSV", help="node positions: node_id, x, y, z (m)")
    p.add_argument("--id-field", default=None, help="id field of the target layer (id)")
    p.add_argument("--radius", type=float, default=5.0,
                   help="region around each target, metres (default 5)")
    p.add_argument("--direction", metavar="AZ,INC",
                   help="compare along this direction instead of the magnitude")
    p.add_argument("--max-gap-hours", type=float, default=6.0,
                   help="longest RTS gap interpolated across (default 6)")
    p.add_argument("--timezone", help="time zone of series times written without an offset")
    p.add_argument("--pairs", metavar="CSV", help="also write every compared date")
    p.add_argument("--plot", metavar="PNG", help="also draw the Fig. 14-style comparison")
    p.set_defaults(run=run)


def _direction(text: str | None):
    if not text:
        return None
    try:
        az, inc = (float(v) for v in text.split(","))
    except ValueError:
        raise InputError(f"--direction {text!r}: give AZ,INC in degrees, e.g. 180,43") from None
    if not (0 <= inc <= 180):
        raise InputError(f"--direction {text!r}: the inclination must be 0–180°")
    return az, inc


def _read_csv(path, what: str):
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{what} not found: {p}")
    try:
        return pd.read_csv(p, comment="#")
    except Exception as exc:  # pandas raises several parser errors
        raise InputError(f"cannot read {what} {p}: {exc}") from exc


def load_node_series(nodes_csv, positions_csv=None):
    """Read a node-series CSV (and positions) → ``(series, positions)`` DataFrames."""
    import pandas as pd

    from ..analysis import as_nodes_frame, as_series_frame

    df = _read_csv(nodes_csv, "node series")
    if "time_utc" in df.columns:
        df["time_utc"] = pd.to_datetime(df["time_utc"], utc=False)
    try:
        series = as_series_frame(df)
    except (ValueError, TypeError) as exc:
        raise InputError(f"{nodes_csv}: {exc}") from None
    if positions_csv:
        pos = _read_csv(positions_csv, "node positions")
    elif {"x", "y", "z"} <= set(df.columns):
        pos = df.groupby("node_id", as_index=False)[["x", "y", "z"]].first()
    else:
        raise InputError(f"{nodes_csv}: no x, y, z columns; give the node positions with "
                         "--positions")
    try:
        return series, as_nodes_frame(pos)
    except (ValueError, TypeError) as exc:
        raise InputError(f"node positions: {exc}") from None


def store_series(site, camera: str | None = None):
    """``(camera, series, node positions)`` of a camera from the site's store (the first
    camera with a series by default); InputError when there is none yet."""
    from ..pipeline._export import _frames
    from ..store import _monitoring as ms
    from ..store import open_site_store

    if not (Path(site.root) / "diphorm.gpkg").is_file():
        raise InputError(f"{site.root} has no store (diphorm.gpkg) yet: run `diphorm run "
                         f"{site.root}` first, or give --nodes CSV")
    with open_site_store(site, create=False) as store:
        cams = ms.cameras_with_series(store)
        if camera is not None:
            site.camera(camera)           # a ConfigError naming the site's cameras
            if camera not in cams:
                raise InputError(f"camera {camera} has no series in the store of {site.root} "
                                 "yet: run `diphorm run` first")
        elif not cams:
            raise InputError(f"the store of {site.root} has no series yet: run `diphorm run` "
                             "first, or give --nodes CSV")
        camera = camera or cams[0]
        series, nodes = _frames(store, camera)
    return camera, series, nodes


def run(args):
    from ..analysis import compare_with_targets
    from ..io.rts import read_rts_series, read_rts_targets
    from . import CommandResult

    targets, series_path, id_field, crs = args.targets, args.series, args.id_field, None
    site = None
    if args.site:
        from ..site import load_site

        site = load_site(args.site)
        crs = site.crs
        t = site.targets or {}
        targets = targets or t.get("points")
        series_path = series_path or t.get("series")
        id_field = id_field or t.get("id_field")
    if not targets or not series_path:
        raise InputError("give --targets and --series (or a SITE whose [targets] names them)")
    direction = _direction(args.direction)
    if not args.radius > 0:
        raise InputError(f"--radius must be > 0, got {args.radius}")
    tg = read_rts_targets(targets, id_field or "id", crs=crs)
    rts = read_rts_series(series_path, timezone=args.timezone or (
        site.timezone if site is not None else None))
    camera = None
    if args.nodes:
        series, positions = load_node_series(args.nodes, args.positions)
    elif site is not None:
        camera, series, positions = store_series(site, args.camera)
    else:
        raise InputError("give SITE (its store holds DIPHORM's series) or --nodes CSV")
    res = compare_with_targets(series, positions, tg, rts, radius_m=args.radius,
                               direction=direction, max_gap_hours=args.max_gap_hours)
    summary = res.to_dict()
    summary["source"] = str(args.nodes) if args.nodes else f"store ({camera})"
    summary.update(radius_m=args.radius, direction=list(direction) if direction else None)
    if camera is not None:
        summary["camera"] = camera
    if args.pairs:
        out = Path(args.pairs)
        out.parent.mkdir(parents=True, exist_ok=True)
        res.pairs.assign(time_utc=res.pairs["time_utc"].dt.strftime("%Y-%m-%dT%H:%M:%SZ")
                         ).to_csv(out, index=False, float_format="%.4f")
        summary["pairs"] = str(out)
    if args.plot:
        from ..products import plot_rts_comparison

        summary["plot"] = str(plot_rts_comparison(args.plot, res.pairs, res.metrics))

    def fmt(m):
        if not m["n"]:
            return "no common dates"
        r = "n/a" if m["r"] is None else f"{m['r']:.3f}"
        return (f"RMSE {m['rmse_mm']:.2f} mm, bias {m['bias_mm']:+.2f} mm, r {r}, "
                f"n {m['n']}")

    lines = [f"{tid}: {fmt(m)}" for tid, m in summary["targets"].items()]
    what = "magnitude" if direction is None else f"along {direction[0]:g}°/{direction[1]:g}°"
    lines.append(f"overall ({what}, radius {args.radius:g} m): {fmt(summary['overall'])}")
    return CommandResult(summary=summary, text="\n".join(lines))
