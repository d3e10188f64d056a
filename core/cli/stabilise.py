"""``diphorm stabilise``: the camera motion of a series of photos, on stable anchors (§2.2, §3.3).

Example::

    diphorm stabilise ref.jpg later_photos/ --camera cam1.json --stable-mask stable.png \\
        --out motion.csv --plot motion.png --json

    diphorm stabilise SITE --out motion.csv --plot motion.png    # the record, from the store
"""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError

NAME = "stabilise"
PHOTO_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff")


#: :data:`diphorm.core.stabilise.MODELS`, repeated so that building the parser imports nothing
#: heavy (tests/stabilise checks they agree).
MODELS = ("rotation", "homography", "similarity", "translation")


def add_motion_options(p, with_stable_mask: bool = True) -> None:
    """The options shared by ``dic`` and ``stabilise``: camera, model, limits."""
    if with_stable_mask:
        p.add_argument("--stable-mask", metavar="MASK",
                       help="stable-anchor image (bedrock, walls), same size as REF, non-zero = "
                            "stable: the camera motion measured there is removed from u, v")
    p.add_argument("--camera", metavar="CAMERA",
                   help="camera file (DIPHORM JSON, OpenCV, Metashape) whose K the undistorted "
                        "photos keep; needed by the rotation model")
    p.add_argument("--motion-model", choices=MODELS, default=None,
                   help="camera-motion model fitted on the stable anchors (default: rotation "
                        "with --camera, translation without)")
    p.add_argument("--max-shift", type=float, default=10.0,
                   help="camera motion (px, anywhere in the image) above which a "
                        "'recalibrate' warning is given (default 10)")


def _camera(path):
    if not path:
        return None
    from ..camera import import_camera

    return import_camera(path)


def stabilise_params(args):
    from ..stabilise import StabiliseParams

    model = args.motion_model or ("rotation" if args.camera else "translation")
    if model == "rotation" and not args.camera:
        raise InputError("--motion-model rotation needs --camera (the K of the undistorted "
                         "photos); or choose homography, similarity or translation")
    return StabiliseParams(model=model, max_shift_px=args.max_shift)


def stabilised_dic(ref_path, def_path, params, args, progress=None):
    """``dic`` with ``--stable-mask``: the motion on the anchors, then the AOI nodes with it
    removed. Returns ``(DicResult, CameraMotion)``."""
    from ..stabilise import stabilised_match_files

    return stabilised_match_files(ref_path, def_path, params, args.stable_mask, args.mask,
                                  _camera(args.camera), stabilise_params(args), progress)


def register(subparsers, common) -> None:
    from ..dic import DicParams

    d = DicParams()
    p = subparsers.add_parser(
        NAME, parents=[common], help="camera motion of a series of photos (stable anchors)",
        description=(
            "Measure how the camera turned between a reference photo and each later photo, on "
            "the stable anchors (bedrock, walls): correlate the anchors (after a coarse search "
            "on reduced photos, so shakes of tens of px are found), fit the motion model "
            "(rotation K R K^-1 by default: angles in degrees), and write one row per photo "
            "(model parameters and their sigma, anchors used/rejected, residual RMS, "
            "'recalibrate' warnings), a plot of the motion over time and the drift warnings. "
            "Photos must be undistorted with the camera given. Example: diphorm stabilise "
            "ref.jpg later/ --camera cam1.json --stable-mask stable.png --out motion.csv "
            "--plot motion.png"))
    p.add_argument("reference", metavar="REF|SITE",
                   help="reference photo (undistorted); or a site folder / site.toml: the "
                        "motion of its record, as the daily run measured it")
    p.add_argument("later", metavar="LATER", nargs="*",
                   help="later photos of the same camera, or folders of them")
    add_motion_options(p, with_stable_mask=False)
    p.add_argument("--stable-mask", metavar="MASK",
                   help="stable-anchor image, same size as REF, non-zero = stable (photos)")
    p.add_argument("--site-camera", metavar="ID", help="with SITE: the camera (default: first)")
    p.add_argument("--patch", type=int, default=d.patch, help=f"anchor patch, px ({d.patch})")
    p.add_argument("--spacing", type=int, default=d.spacing,
                   help=f"anchor grid spacing, px ({d.spacing})")
    p.add_argument("--search", type=int, default=d.search,
                   help=f"search radius around the coarse estimate, px ({d.search})")
    p.add_argument("--timezone", default="UTC",
                   help="time zone of the photos' EXIF times (default UTC), for the drift check")
    p.add_argument("--drift-deg-per-day", type=float, default=None,
                   help="steady turn (°/day) that raises the drift warning (default 0.005)")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="motion table to write: .csv (one row per photo) or .json")
    p.add_argument("--plot", metavar="PNG", help="also plot the motion over time")
    p.add_argument("--stabilised-dir", metavar="DIR",
                   help="also write each later photo remapped into the reference geometry "
                        "(for viewing and animation)")
    p.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    p.set_defaults(run=run)


def _photos(items, reference) -> list:
    out = []
    ref = Path(reference).resolve()
    for item in items:
        q = Path(item)
        if q.is_dir():
            out += sorted(f for f in q.iterdir() if f.suffix.lower() in PHOTO_SUFFIXES
                          and f.resolve() != ref)
        elif q.is_file():
            out.append(q)
        else:
            raise InputError(f"photo or folder not found: {q}")
    if not out:
        raise InputError(f"no later photos ({', '.join(PHOTO_SUFFIXES)}) in {', '.join(items)}")
    return out


def _is_site(arg) -> bool:
    q = Path(arg)
    return (q.is_dir() and (q / "site.toml").is_file()) or q.suffix.lower() == ".toml"


def run_site_form(args):
    """``diphorm stabilise SITE``: the camera motion of the record, from the store."""
    from ..pipeline._motion import site_motion_series
    from ..site import load_site
    from ..stabilise import plot_motion_series, write_motion_table
    from ..store import open_site_store
    from . import CommandResult

    site = load_site(args.reference, check_files=False)
    cam = site.camera(args.site_camera).id if args.site_camera else site.cameras[0].id
    with open_site_store(site, create=False) as store:
        records, warnings = site_motion_series(site, store, cam)
    out = Path(args.out)
    write_motion_table(out, records, extra={"drift_warnings": warnings, "camera": cam})
    if args.plot:
        plot_motion_series(args.plot, records, title=f"{site.name} — {cam}")
    ok = [r for r in records if r.motion]
    summary = {"camera": cam, "photos": len(records), "stabilised": len(ok),
               "drift_warnings": warnings, "out": str(out)}
    if args.plot:
        summary["plot"] = str(args.plot)
    text = (f"{cam}: camera motion of {len(ok)} of {len(records)} selected photos relative to "
            f"the record's first → {out}; {len(warnings)} drift warning(s)")
    for w in warnings:
        text += f"\n  warning: {w}"
    return CommandResult(summary=summary, text=text)


def run(args):
    import sys

    if not args.later:
        if _is_site(args.reference):
            return run_site_form(args)
        raise InputError("give later photos (files or folders) after REF, or a site folder "
                         "alone for the motion of its record")
    if not args.stable_mask:
        raise InputError("--stable-mask is needed to measure the motion of photos")

    from ..dic import DicParams
    from ..stabilise import DriftLimits, plot_motion_series, stabilise_series, write_motion_table
    from . import CommandResult, Progress

    out = Path(args.out)
    if out.suffix.lower() not in (".csv", ".json"):
        raise InputError(f"--out {out}: use a .csv or .json file name")
    if args.plot and Path(args.plot).suffix.lower() not in (".png", ".pdf", ".svg"):
        raise InputError(f"--plot {args.plot}: use a .png, .pdf or .svg file name")
    photos = _photos(args.later, args.reference)
    sp = stabilise_params(args)
    dp = DicParams(patch=args.patch, spacing=args.spacing, search=args.search,
                   workers=args.workers)
    limits = DriftLimits(**({} if args.drift_deg_per_day is None
                            else {"drift_deg_per_day": args.drift_deg_per_day}))
    series = stabilise_series(args.reference, photos, _camera(args.camera), args.stable_mask,
                              sp, dp, limits, timezone=args.timezone,
                              stabilised_dir=args.stabilised_dir,
                              progress=Progress("stabilise", quiet=args.quiet or args.json))
    write_motion_table(out, series.records, extra={"drift_warnings": series.drift_warnings,
                                                   "settings": series.settings})
    if args.plot and series.stabilised:
        plot_motion_series(args.plot, series.records)
    for r in series.stabilised:
        for w in r.motion["warnings"]:
            print(f"diphorm stabilise: warning: {r.photo}: {w}", file=sys.stderr)
    for w in series.drift_warnings:
        print(f"diphorm stabilise: warning: {w}", file=sys.stderr)
    summary = series.summary()
    summary["out"] = str(out)
    if args.plot and series.stabilised:
        summary["plot"] = str(args.plot)
    med, big = summary["median_residual_rms_px"], summary["max_shift_px"]
    text = (f"{summary['stabilised']} of {summary['photos']} photos stabilised ({sp.model} "
            f"model); median anchor residual {med if med is not None else float('nan'):.3f} "
            f"px; largest motion {big if big is not None else float('nan'):.2f} px; "
            f"{len(summary['recalibrate'])} to recalibrate; {len(series.drift_warnings)} drift "
            f"warning(s) → {out}")
    return CommandResult(summary=summary, text=text)
