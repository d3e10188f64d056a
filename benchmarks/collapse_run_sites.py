"""Collapse detection as the monitoring run does it, on synthetic sites after ``diphorm run``.

For each SITE (a synthetic site with its store): the run's selected photos of the camera,
their quality ratings from the store, and ``camera_collapse_events`` of
``diphorm.core.pipeline._warning`` (what ``diphorm run`` calls; nothing is written). Each
event is compared with the truth: the true time of the collapse (``truth/site_truth.json``)
and the true scar, where the depth maps of epochs e0 and e1 (``truth/depth``) differ by more
than 0.5 m, on the undistorted photo's grid. Prints one row per event (bracket, IoU with the
scar, whether it brackets the true collapse) and a summary per site; the collapses the run
itself recorded in the store are kept in the JSON beside them.

With ``--photos all`` every ingested photo of the record is given (several a day, snow, fog,
rain and shadow included) with its rating from the store: the detector must skip the passing
states itself; ``--photos unrated`` gives them all without ratings (a stress test of the
comparison alone). Writes ``collapse_run_sites_<photos>.json`` into OUT.

    python benchmarks/collapse_run_sites.py OUT SITE [SITE ...] [--photos all]

Make a site with ``diphorm sample DIR --size small --seed 1`` and ``diphorm run DIR``.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import time
from pathlib import Path

import numpy as np


def _utc(s):
    return dt.datetime.strptime(s, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=dt.timezone.utc)


def true_scar(site_root: Path, with_xyz: bool = False):
    """Pixels (undistorted grid) where the collapse lowered the surface by more than 0.5 m
    (and epoch 0's XYZ per pixel, (H, W, 3), with ``with_xyz``)."""
    from diphorm.core.io.rasters import read_raster

    e0, _ = read_raster(site_root / "truth/depth/e0/xyz.tif")
    e1, _ = read_raster(site_root / "truth/depth/e1/xyz.tif")
    with np.errstate(invalid="ignore"):
        scar = np.nan_to_num(np.linalg.norm(e1 - e0, axis=0), nan=0.0) > 0.5
    return (scar, np.moveaxis(e0, 0, -1).astype(np.float64)) if with_xyz else scar


def site_events(root: Path, photos_kind: str = "selected") -> dict:
    from diphorm.core.pipeline import SelectedPhoto
    from diphorm.core.pipeline._run import _selected_photos
    from diphorm.core.pipeline._warning import camera_collapse_events
    from diphorm.core.site import load_site
    from diphorm.core.store import _acquisition as acq
    from diphorm.core.store import open_site_store

    site = load_site(root)
    truth = json.loads((root / "truth/site_truth.json").read_text())
    tc = _utc(truth["collapse_utc"]) if truth.get("collapse_utc") else None
    from diphorm.core.analysis import CollapseEvent, locate_collapse

    scar, xyz = true_scar(root, with_xyz=True)
    true_world = locate_collapse(CollapseEvent(0, None, None, 0, 0.0, (0, 0, 0, 0), (0, 0), 0.0,
                                               0, scar), xyz)
    out = {"site": root.name, "true_area_m2": true_world.get("area_m2"),
           "photos_given": photos_kind,
           "collapse_utc": truth.get("collapse_utc"),
           "scar_px": int(scar.sum()), "events": []}
    with open_site_store(site, create=False) as store:
        selected, _ = acq.load_selection(store)
        for cam_id, photos in _selected_photos(site, [
                {**s, "image": s["name"]} for s in selected]).items():
            photos = sorted(photos, key=lambda p: p.time_utc)
            if photos_kind != "selected":
                photos = [SelectedPhoto(camera=cam_id, day=r["local_day"], image=r["name"],
                                        path=site.root / r["path"],
                                        time_utc=_utc(r["time_utc"]))
                          for r in acq.rated_images(store, cam_id)]
            t0 = time.perf_counter()
            events = camera_collapse_events(site, store, cam_id, photos, last=len(photos),
                                            use_ratings=photos_kind != "unrated",
                                            all_photos=photos_kind != "selected")
            out["seconds"] = round(time.perf_counter() - t0, 1)
            out["photos"] = len(photos)
            for e in events:
                iou = float((e.mask & scar).sum() / max(1, (e.mask | scar).sum()))
                hit = tc is not None and e.time_before_utc < tc <= e.time_after_utc
                d = e.to_dict()
                d.update(camera=cam_id, iou_with_scar=round(iou, 3), brackets_true=hit)
                w = d["world"]
                if w.get("centroid_xyz") and true_world.get("centroid_xyz"):
                    d["centroid_error_m"] = round(float(np.linalg.norm(
                        np.subtract(w["centroid_xyz"][:2], true_world["centroid_xyz"][:2]))), 2)
                out["events"].append(d)
            out["recorded_by_run"] = [dict(r) for r in store.query(
                "SELECT time_before_utc, time_after_utc, area_px, area_m2 FROM collapses "
                "WHERE camera = ?", (cam_id,))]
    found = [d for d in out["events"] if d["brackets_true"] and d["iou_with_scar"] > 0.1]
    out["found"] = bool(found)
    out["iou"] = max((d["iou_with_scar"] for d in found), default=0.0)
    out["false_events"] = len(out["events"]) - len(found)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out")
    ap.add_argument("sites", nargs="+")
    ap.add_argument("--photos", choices=("selected", "all", "unrated"), default="selected")
    a = ap.parse_args(argv)
    rows = []
    for s in a.sites:
        r = site_events(Path(s), a.photos)
        rows.append(r)
        for d in r["events"]:
            print(f"  {r['site']}: {d['time_before_utc']} → {d['time_after_utc']}  "
                  f"{d['area_px']:>7} px  {d['world'].get('area_m2')} m² (true "
                  f"{r['true_area_m2']})  IoU {d['iou_with_scar']:.3f}  centroid off "
                  f"{d.get('centroid_error_m')} m  brackets the truth: {d['brackets_true']}")
    print(f"\n{'site':<12}{'photos':>7}{'true collapse (UTC)':>22}{'found':>7}{'IoU':>7}"
          f"{'false':>7}{'s':>7}")
    for r in rows:
        print(f"{r['site']:<12}{r.get('photos', 0):>7}{r['collapse_utc'] or '-':>22}"
              f"{str(r['found']):>7}{r['iou']:>7.3f}{r['false_events']:>7}"
              f"{r.get('seconds', 0):>7}")
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / f"collapse_run_sites_{a.photos}.json").write_text(json.dumps(rows, indent=2,
                                                                    default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
