"""``diphorm run`` and ``diphorm evaluate``: the daily monitoring run of a site, and its check
against the truth of a synthetic site.

Example::

    diphorm run sample_project/site --json
    diphorm evaluate sample_project/site
"""

from __future__ import annotations

import datetime as dt
import logging
import os
import sys
from pathlib import Path

from ..errors import ConfigError

NAMES = ("run", "evaluate", "export")


def _day(text: str) -> dt.date:
    try:
        return dt.date.fromisoformat(text)
    except ValueError:
        raise ConfigError(f"not a date: {text!r} (use YYYY-MM-DD)") from None


def _site_and_period(p, what: str) -> None:
    """SITE, --from, --to, --camera: the arguments of run and export."""
    from ._sitearg import add_site_argument

    add_site_argument(p)
    p.add_argument("--from", dest="date_from", metavar="DATE", type=_day,
                   help=f"first local day {what} (YYYY-MM-DD)")
    p.add_argument("--to", dest="date_to", metavar="DATE", type=_day,
                   help=f"last local day {what} (YYYY-MM-DD)")
    p.add_argument("--camera", metavar="ID", help="only this camera")


def register(subparsers, common) -> None:
    from ..timeseries import PAIRINGS

    p = subparsers.add_parser(
        "run", parents=[common], help="the daily monitoring run of a site (incremental)",
        description=(
            "Run the whole monitoring chain of a site (paper §2.2): ingest the new photos of "
            "every [[sources]] entry, rate their quality, select the best photo of each day, "
            "then for each camera correlate the pairs of selected photos (undistorted, camera "
            "motion removed on the stable anchors), project them on the depth map of the "
            "surface epoch valid at each date, and update the cumulative 3D time series of "
            "every node in the site's store (diphorm.gpkg, or its PostGIS schema: [store] in "
            "site.toml, --store). Incremental: what the store holds "
            "is not done again, so a second run does nothing and a killed run is completed by "
            "the next one. Days without a usable photo, failed pairs and warnings are listed "
            "in the summary and in SITE/logs/run.log. The pairs run on a local process pool "
            "or on a dask cluster (--executor dask [--scheduler tcp://host:8786]); the store "
            "is written by this process alone. Examples: diphorm run site/ --json; diphorm "
            "run site/ --executor dask --workers 2; diphorm run site/ --scheduler "
            "tcp://centre:8786"),
    )
    _site_and_period(p, "to process")
    p.add_argument("--pairing", choices=PAIRINGS,
                   help="pairs of the series: consecutive photos (the paper), each against "
                        "the epoch's reference photo, or a redundant network of each photo "
                        "with its previous K (default: the site's run.pairing, else network)")
    p.add_argument("--k", type=int, metavar="K",
                   help="photos per photo of the network pairing (default: run.k, else 3)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (default: 2, or the cores if fewer); with "
                        "--executor dask and no scheduler, the LocalCluster's workers")
    p.add_argument("--executor", choices=("local", "dask"),
                   help="where the pairs are computed: a local process pool, or a dask "
                        "cluster (dask.distributed: the scheduler at --scheduler, else a "
                        "LocalCluster of --workers processes for this run) (default: the "
                        "site's run.executor, else local)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="address of a running dask scheduler, e.g. tcp://host:8786 (implies "
                        "--executor dask; its workers must see the site folder at the same "
                        "path; default: the site's run.scheduler)")
    p.add_argument("--no-products", action="store_true",
                   help="do not write the products after the run (those of diphorm "
                        "export but the node series file: the store's layer node_series "
                        "is the live series)")
    p.add_argument("--dry-run", action="store_true",
                   help="say what would be computed from the store's current selection; "
                        "write nothing")
    p.set_defaults(run=run_command)

    e = subparsers.add_parser(
        "evaluate", parents=[common], help="a synthetic site's record against its truth",
        description=(
            "For a site that carries a truth ([truth] in site.toml: the synthetic ones): "
            "per RTS target the RMSE and bias of DIPHORM's cumulative 3D displacement against "
            "the target's true displacement, with the local GSD; per ROI the mean velocity of "
            "each phase (before/after the collapse) against the truth, with the error of its "
            "mean displacement, the 10 % tolerance and the RMS error of the ROI mean over the "
            "phase's dates in pixels of the nodes' GSD; the apparent motion of "
            "the stable control zone at the end of the record (anchors excluded). Example: "
            "diphorm evaluate site/ --json"),
    )
    e.add_argument("site", metavar="SITE", help="the site folder or its site.toml")
    e.add_argument("--camera", metavar="ID", help="camera (default: the first)")
    e.add_argument("--radius", type=float, metavar="M",
                   help="radius around a target whose nodes are averaged, m (default: the "
                        "larger of 5 m and one grid spacing on the ground)")
    e.add_argument("--weights", choices=("sigma", "equal"), default="sigma",
                   help="how the nodes near a target are averaged: sigma (default) weighs "
                        "each by its inverse distance times the inverse variance of its series "
                        "over the compared period; equal: the inverse distance only")
    e.set_defaults(run=evaluate_command)
    register_export(subparsers, common)


class _Log:
    """The run's log file ``SITE/logs/run.log`` (appended), attached while the run lasts."""

    def __init__(self, site):
        self.path = Path(site.root) / "logs" / "run.log"
        self.handler = None

    def __enter__(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.handler = logging.FileHandler(self.path, encoding="utf-8")
        self.handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: "
                                                    "%(message)s"))
        root = logging.getLogger("diphorm")
        root.addHandler(self.handler)
        root.setLevel(logging.INFO)
        return self

    def __exit__(self, *exc):
        logging.getLogger("diphorm").removeHandler(self.handler)
        self.handler.close()


def run_command(args):
    from ..pipeline import RunOptions, run_site
    from ..store import site_store_location
    from . import CommandResult, Progress
    from ._sitearg import load_site_arg

    # missing files (a surface, a mask) must not stop the other days and cameras: the run
    # reports each one where it is needed
    site = load_site_arg(args, check_files=False)
    # progress goes to stderr, so it is shown with --json too (only --quiet silences it)
    quiet = args.quiet
    bar = Progress("run", quiet=quiet)
    interactive = not quiet and sys.stderr.isatty()

    def say(text):
        logging.getLogger("diphorm.run").info(text)
        if not quiet:
            sys.stderr.write(("\r\033[K" if interactive else "") + f"run: {text}\n")
            sys.stderr.flush()

    opts = RunOptions(date_from=args.date_from, date_to=args.date_to, camera=args.camera,
                      dry_run=args.dry_run, pairing=args.pairing, k=args.k,
                      workers=args.workers, executor=args.executor, scheduler=args.scheduler,
                      command=" ".join(["diphorm", *sys.argv[1:]]),
                      products=not args.no_products)
    with _Log(site):
        report = run_site(site, opts, progress=bar, progress_text=say)
    s = report.to_dict()
    lines = [f"{site.name}: {s['days']} day(s), {s['pairs']} pair(s) computed"
             + (f" ({s['pairs_planned']} planned, dry run)" if args.dry_run else "")
             + f" in {s['seconds']:.1f} s"]
    for cid, c in s["cameras"].items():
        lines.append(f"  {cid}: {c.get('photos', 0)} selected photos, pairing "
                     f"{c.get('pairing')}, {c.get('pairs_computed', 0)} pairs computed "
                     f"({c.get('pairs_failed', 0)} failed or rejected), "
                     f"{c.get('nodes_measured', '–')} nodes measured")
    if s["gaps"]:
        lines.append(f"  gaps ({len(s['gaps'])}):")
        lines += [f"    {g['camera']} {g['day']}: {g['reason']}" for g in s["gaps"][:20]]
        if len(s["gaps"]) > 20:
            lines.append(f"    … and {len(s['gaps']) - 20} more (see the store's run_events)")
    for f in s["failed"]:
        lines.append(f"  failed: {f.get('camera', '')} {f.get('epoch', '')}: {f['reason']}")
    for w in s["warnings"]:
        lines.append(f"  warning: {w.get('camera', '')}: {w['warning']}")
    lines.append(f"  store: {site_store_location(site)}; log: "
                 f"{Path(site.root) / 'logs' / 'run.log'}")
    return CommandResult(summary=s, text="\n".join(lines))


def evaluate_command(args):
    from ..pipeline import evaluate_site
    from ..store import open_site_store
    from . import CommandResult
    from ._sitearg import load_site_arg

    site = load_site_arg(args)
    with open_site_store(site, create=False) as store:
        r = evaluate_site(site, store, camera=args.camera, radius_m=args.radius,
                          weights=args.weights)
    return CommandResult(summary=r, text=format_evaluation(r))


def format_evaluation(r: dict) -> str:
    """The tables a person reads: targets, ROIs, stable zone."""
    out = [f"DIPHORM against the truth — camera {r['camera']}, {r['dates']} dates "
           f"({r['from'][:10]} … {r['to'][:10]})", "",
           "RTS target  survived  nodes  GSD mm   RMSE mm  RMSE/GSD  bias mm  bias/GSD  "
           "true final mm"]
    for tid, t in r["targets"].items():
        if "rmse_mm" not in t:
            out.append(f"{tid:<11} {'yes' if t['survived'] else 'no':<8}  {t['nodes']:>5}  "
                       f"{t.get('note', '')}")
            continue
        out.append(f"{tid:<11} {'yes' if t['survived'] else 'no':<8}  {t['nodes']:>5}  "
                   f"{t['gsd_mm']:>6.0f}  {t['rmse_mm']:>8.1f}  {t['rmse_gsd']:>8.3f}  "
                   f"{t['bias_mm']:>7.1f}  {t['bias_gsd']:>8.3f}  {t['true_final_mm']:>13.1f}")
    out += ["", "ROI   zone      phase                      nodes  v mm/day  true mm/day  "
                "error %  err px  10% px  scatter px"]
    for rid, roi in r["rois"].items():
        if not roi["phases"]:
            out.append(f"{rid:<5} {roi['zone']:<9} (no measured node)")
        for ph in roi["phases"]:
            err = "" if ph["error_pct"] is None else f"{ph['error_pct']:.1f}"
            out.append(f"{rid:<5} {roi['zone']:<9} {ph['from'][:10]} … {ph['to'][:10]}  "
                       f"{ph['nodes']:>5}  {ph['velocity_mm_d']:>8.2f}  "
                       f"{ph['true_velocity_mm_d']:>11.2f}  {err:>7}  {ph['error_px']:>6.4f}  "
                       f"{ph['tolerance_px']:>6.4f}  {ph['scatter_px']:>10.4f}")
    out += ["(px: displacement over the phase ÷ the nodes' GSD; err: the ROI mean's error, "
            "10%: the issue's tolerance, scatter: the RMS error of the ROI mean over the "
            "phase's dates — a tolerance below it is below what the ROI resolves)"]
    out += ["", f"stable control zone (anchors excluded): apparent motion at the end "
                f"{r['stable_mm'] if r['stable_mm'] is not None else '–'} mm = "
                f"{r['stable_px'] if r['stable_px'] is not None else '–'} px"]
    return "\n".join(out)


def register_export(subparsers, common) -> None:
    from ..pipeline import EXPORTS

    x = subparsers.add_parser(
        "export", parents=[common], help="products of a site's record (rasters, arrows, ROIs…)",
        description=(
            "Write the products of the record in the site's store for a period (the whole "
            "record by default): the map-view GeoTIFF (dE, dN, dZ, horizontal, magnitude in mm, "
            "velocity in mm/day) on the reference DEM's grid and the image-view raster and "
            "contours over the photo; the arrow layer; the node time-series layer for the "
            "QGIS temporal controller (a file to hand over; `diphorm run` leaves it out: in "
            "QGIS the store's layer node_series is the live series); ROI statistics, curves "
            "with their phase velocities and monthly violins; the comparison with the RTS "
            "targets; and the report (HTML + PDF). Example: diphorm export site/ --from "
            "2023-10-10 --to 2023-10-31 --what raster,arrows,report"),
    )
    _site_and_period(x, "of the period")
    x.add_argument("--what", default=",".join(EXPORTS),
                   help=f"comma-separated products (default all: {','.join(EXPORTS)})")
    x.add_argument("--out", metavar="DIR", help="folder (default SITE/products)")
    x.add_argument("--workers", type=int, metavar="N",
                   help="processes: 2 (default, or 1 with one core) has a second process draw "
                        "the figures and write the layers while this one reads the store; 1 "
                        "does everything in this process (the files are the same)")
    x.set_defaults(run=export_command)


def export_command(args):
    from ..pipeline import export_site
    from ..store import open_site_store
    from . import CommandResult, Progress
    from ._sitearg import load_site_arg

    site = load_site_arg(args, check_files=False)
    what = [w.strip() for w in args.what.split(",") if w.strip()]
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers must be ≥ 1, got {args.workers}")
    processes = args.workers or min(2, os.cpu_count() or 1)
    with open_site_store(site, create=False) as store:
        res = export_site(site, store, out_dir=args.out, what=what, date_from=args.date_from,
                          date_to=args.date_to, camera=args.camera,
                          progress=Progress("export", quiet=args.quiet or args.json),
                          processes=processes)
    lines = []
    for cam, files in res.items():
        lines.append(f"{cam}:")
        lines += [f"  {k}: {v}" for k, v in files.items()]
    return CommandResult(summary={"products": res}, text="\n".join(lines))
