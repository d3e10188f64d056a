"""``diphorm dic``: the displacement field between two photos (paper §2.2, §3.3).

Example::

    diphorm dic ref.jpg later.jpg --patch 40 --spacing 40 --search 16 --out nodes.gpkg \\
        --plot nodes.png --json
"""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import InputError

NAME = "dic"


def register(subparsers, common) -> None:
    from ..dic._params import REFINE_METHODS, SHAPES, SIMILARITIES, DicParams

    d = DicParams()
    p = subparsers.add_parser(
        NAME, parents=[common], help="displacement field between two photos (image correlation)",
        description=(
            "Correlate a reference photo and a later photo of the same camera on a regular grid "
            "(zero-normalised cross-correlation + sub-pixel refinement) and write one row per "
            "node: x, y (px, node centre in the reference), u, v (px, along +x right and +y "
            "down), ncc, sigma (1-sigma error estimate, px) and status (ok, low_ncc, "
            "percentile, masked, edge, no_texture, outlier). Example: diphorm dic ref.jpg "
            "later.jpg --patch 40 --spacing 40 --search 16 --out nodes.gpkg --plot nodes.png"),
    )
    p.add_argument("reference", metavar="REF", help="reference photo (8/16-bit, grey or colour)")
    p.add_argument("deformed", metavar="DEF", help="later photo of the same camera, same size")
    p.add_argument("--patch", type=int, default=d.patch, help=f"patch side, px (default {d.patch})")
    p.add_argument("--spacing", type=int, default=d.spacing,
                   help=f"grid spacing, px (default {d.spacing})")
    p.add_argument("--search", type=int, default=d.search,
                   help=f"search radius, px (default {d.search})")
    p.add_argument("--mask", metavar="MASK",
                   help="area-of-interest image, same size as REF, non-zero = measure")
    from .stabilise import add_motion_options

    add_motion_options(p)  # --stable-mask, --camera, --motion-model, --max-shift
    p.add_argument("--ncc-min", type=float, default=d.ncc_min,
                   help=f"minimum NCC of an ok node (default {d.ncc_min})")
    p.add_argument("--percentile", type=float, default=d.percentile,
                   help=f"the paper's global filter: modulus percentile above which a node is "
                        f"flagged 'percentile' (paper: 99); 100 = off (default {d.percentile:g})")
    p.add_argument("--refine", choices=REFINE_METHODS, default=d.refine,
                   help=f"sub-pixel refinement (default {d.refine})")
    p.add_argument("--shape", choices=SHAPES, default=d.shape,
                   help="IC-GN shape function: translation, or affine where the displacement "
                        "changes across a patch (slide rims, scarps); only nodes whose "
                        f"neighbours show strain are refined that way (default {d.shape})")
    p.add_argument("--similarity", choices=SIMILARITIES, default=d.similarity,
                   help="what is correlated: grey levels (ncc), or the band-passed Laplacian of "
                        "their log (gradient: for photos of other hours, moving shadows, wet "
                        f"rock) (default {d.similarity})")
    p.add_argument("--median-threshold", type=float, default=d.median_threshold,
                   help="normalised median test against the 8 grid neighbours (Westerweel & "
                        "Scarano 2005): above this a node becomes 'outlier'; 0 = off "
                        f"(default {d.median_threshold:g})")
    p.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="node table to write: .csv (x,y,u,v,ncc,sigma,status) or .gpkg "
                        "(point layer in image space)")
    p.add_argument("--plot", metavar="PNG", help="also draw magnitude and arrows over REF")
    p.set_defaults(run=run)


def run(args):
    from ..dic import DicParams, match_files
    from ..io.nodes import write_nodes
    from . import CommandResult, Progress

    out = Path(args.out)
    if out.suffix.lower() not in (".csv", ".gpkg"):
        raise InputError(f"--out {out}: use a .csv or .gpkg file name")
    if args.plot and Path(args.plot).suffix.lower() not in (".png", ".jpg", ".jpeg", ".pdf",
                                                           ".svg"):
        raise InputError(f"--plot {args.plot}: use a .png, .jpg, .pdf or .svg file name")
    params = DicParams(patch=args.patch, spacing=args.spacing, search=args.search,
                       ncc_min=args.ncc_min, percentile=args.percentile, refine=args.refine,
                       workers=args.workers, shape=args.shape, similarity=args.similarity,
                       median_threshold=args.median_threshold)
    progress = Progress("dic", quiet=args.quiet or args.json)
    motion = None
    if args.stable_mask:  # camera motion on the anchors, removed from the AOI's nodes
        import sys

        from .stabilise import stabilised_dic

        result, motion = stabilised_dic(args.reference, args.deformed, params, args, progress)
        for warning in motion.warnings:
            print(f"diphorm dic: warning: {warning}", file=sys.stderr)
    else:
        result = match_files(args.reference, args.deformed, params, mask_path=args.mask,
                             progress=progress)
    write_nodes(out, result)
    if args.plot:
        from ..io.images import read_image

        plot_nodes(args.plot, read_image(args.reference), result)
    s = result.summary()
    med = s["median_ncc"]
    summary = {
        "nodes": s["nodes"],
        "ok": s["ok"],
        "median_ncc": None if not math.isfinite(med) else round(med, 4),
        "seconds": s["seconds"],
        "out": str(out),
        "counts": s["counts"],
    }
    if "affine" in result.extra:
        summary["affine_nodes"] = int(result.extra["affine"].sum())
    if args.plot:
        summary["plot"] = str(args.plot)
    if motion is not None:
        summary["camera_motion"] = motion.to_dict()
    counts = ", ".join(f"{k} {v}" for k, v in s["counts"].items() if v)
    text = (f"{s['nodes']} nodes ({counts}); median NCC "
            f"{summary['median_ncc'] if summary['median_ncc'] is not None else 'n/a'}; "
            f"{s['seconds']:.2f} s → {out}")
    if motion is not None:
        from ..stabilise import describe_motion

        text += "\ncamera motion removed: " + describe_motion(motion)
    return CommandResult(summary=summary, text=text)


def plot_nodes(path, reference, result) -> Path:
    """Draw the displacement magnitude (colour, px) and arrows of the ok nodes over the photo."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    h, w = reference.shape
    fig, ax = plt.subplots(figsize=(10, 10 * h / w + 0.8), dpi=100)
    ax.imshow(reference, cmap="gray", interpolation="nearest")
    ok = result.ok
    if ok.any():
        mag = result.magnitude()[ok]
        sc = ax.scatter(result.x[ok], result.y[ok], c=mag, s=12, cmap="viridis")
        # Arrows: scale so the longest is about two grid spacings long.
        step = result.params.spacing if result.params is not None else 40
        longest = float(np.nanmax(mag)) if np.nanmax(mag) > 0 else 1.0
        k = 2.0 * step / longest
        ax.quiver(result.x[ok], result.y[ok], result.u[ok] * k, result.v[ok] * k, mag,
                  angles="xy", scale_units="xy", scale=1.0, cmap="viridis", width=0.002)
        fig.colorbar(sc, ax=ax, fraction=0.03, label="displacement magnitude (px)")
        ax.set_title(f"{int(ok.sum())} ok nodes; arrows × {k:.1f}")
    else:
        ax.set_title("no ok nodes")
    bad = ~ok & (np.asarray(result.status) != "masked")  # masked nodes were never measured
    if bad.any():
        ax.plot(result.x[bad], result.y[bad], "x", color="red", ms=3, label="rejected")
        ax.legend(loc="lower right")
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_xlabel("x (px)")
    ax.set_ylabel("y (px)")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path
