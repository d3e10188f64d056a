"""Calibration of a fixed camera from GCPs (paper §2.1), and intrinsics from chessboard photos.

From GCPs: the pose comes from PnP (RANSAC on the GCPs when there are enough of them), then a
Levenberg–Marquardt-type least-squares adjustment (``scipy.optimize.least_squares``) of the pose
and, on request, of the intrinsics ``f, cx, cy, k1, k2, p1, p2, k3`` (one or several photos of
the same camera share the intrinsics, each photo has its own pose). GCPs whose residual exceeds
a robust threshold are rejected and the adjustment is repeated. Parameter uncertainties (1σ) come
from the covariance ``s² (JᵀJ)⁻¹`` at the solution, ``s²`` the a-posteriori variance of unit
weight (pixels²).

World coordinates are shifted to the GCPs' centroid before any arithmetic (UTM-size numbers keep
their millimetres); pixels are ``(x, y) = (col, row)``, top-left pixel centre ``(0, 0)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import CalibrationError, InputError
from ..io.gcps import GcpSet
from ._diagnostics import check_gcp_geometry, gcp_residuals, rmse_px, view_angles_deg
from ._model import Camera

__all__ = [
    "INTRINSIC_NAMES",
    "CalibrationResult",
    "ChessboardResult",
    "calibrate_chessboard",
    "calibrate_from_gcps",
    "intrinsics_from_exif",
    "intrinsics_from_focal",
    "parse_refine",
    "photo_size",
    "scale_intrinsics",
    "start_intrinsics",
]

#: Intrinsic parameters that :func:`calibrate_from_gcps` can refine.
INTRINSIC_NAMES = ("f", "cx", "cy", "k1", "k2", "p1", "p2", "k3")
_DIST_INDEX = {"k1": 0, "k2": 1, "p1": 2, "p2": 3, "k3": 4}
#: Minimum GCPs (over all photos) when intrinsics are refined.
MIN_GCPS_REFINE = 6
#: Minimum GCPs per photo for a pose.
MIN_GCPS_POSE = 4


@dataclass
class CalibrationResult:
    """Outcome of :func:`calibrate_from_gcps`.

    Attributes
    ----------
    camera : Camera
        The calibrated camera of the first photo (``cameras[0]``).
    cameras : list of Camera
        One per photo (same intrinsics, own pose).
    residuals : list of GcpResidual
        Every GCP of every photo, rejected ones with ``inlier=False``.
    rmse_px : float
        Reprojection RMSE of the inliers, pixels.
    sigma : dict
        1σ uncertainties: ``f_px, cx_px, cy_px, k1 …`` for refined intrinsics, and per photo
        (suffix ``_<view>`` when more than one) ``centre_x_m, centre_y_m, centre_z_m,
        azimuth_deg, elevation_deg, roll_deg``.
    covariance : ndarray
        Covariance of the adjusted parameters (``parameter_names``; rotations in radians about
        the camera axes, centres in metres, intrinsics in px or unitless).
    refined : tuple of str
        Intrinsics that were adjusted.
    outliers : list of str
        Ids of rejected GCPs.
    warnings : list of str
        Things a user should look at (coplanar GCPs, duplicates, rejected GCPs, a guessed
        focal length…).
    """

    camera: Camera
    cameras: list
    residuals: list
    rmse_px: float
    sigma: dict
    covariance: np.ndarray
    parameter_names: list
    refined: tuple = ()
    outliers: list = field(default_factory=list)
    warnings: list = field(default_factory=list)

    def summary(self) -> dict:
        """JSON-able summary (the ``diphorm calibrate --json`` output)."""
        az, el, roll = view_angles_deg(self.camera.R)
        return {
            "rmse_px": self.rmse_px,
            "camera_centre": self.camera.centre.tolist(),
            "view_direction_deg": [az, el],
            "roll_deg": roll,
            "K": self.camera.K.tolist(),
            "dist": self.camera.dist.tolist(),
            "refined": list(self.refined),
            "sigma": self.sigma,
            "outliers": self.outliers,
            "warnings": self.warnings,
            "residuals": {
                (r.id if len(self.cameras) == 1 else f"{r.view}:{r.id}"): {
                    "du_px": r.du_px, "dv_px": r.dv_px, "err_px": r.err_px, "err_m": r.err_m,
                    "inlier": r.inlier,
                }
                for r in self.residuals
            },
        }


def parse_refine(refine) -> tuple:
    """``"f,cx,k1"`` or a sequence → validated tuple of intrinsic names (in canonical order)."""
    if refine is None:
        return ()
    items = refine.split(",") if isinstance(refine, str) else list(refine)
    names = [str(s).strip().lower() for s in items if str(s).strip()]
    bad = [n for n in names if n not in INTRINSIC_NAMES]
    if bad:
        raise InputError(
            f"cannot refine {', '.join(bad)}: choose among {', '.join(INTRINSIC_NAMES)}"
        )
    return tuple(n for n in INTRINSIC_NAMES if n in names)


def intrinsics_from_focal(width: int, height: int, focal_mm: float,
                          sensor_width_mm: float) -> np.ndarray:
    """K from the lens focal length and the sensor width (principal point at the image centre).

    ``f_px = focal_mm · width / sensor_width_mm`` (square pixels). An APS-C Canon sensor is
    22.3 mm wide, a Nikon/Sony APS-C 23.5 mm, full frame 36 mm.
    """
    if not (focal_mm and focal_mm > 0 and sensor_width_mm and sensor_width_mm > 0):
        raise InputError(
            f"focal length ({focal_mm} mm) and sensor width ({sensor_width_mm} mm) must be > 0"
        )
    f = focal_mm * width / sensor_width_mm
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0, 0, 1.0]])


def intrinsics_from_exif(image_path, width: int, height: int) -> tuple[np.ndarray, str] | None:
    """K from the photo's EXIF, or None when it lacks what is needed.

    Uses ``FocalLength`` with ``FocalPlaneXResolution`` (pixels per unit of the sensor plane,
    for a photo ``PixelXDimension`` wide — the file's own width when absent), or
    ``FocalLengthIn35mmFilm`` (36 mm wide frame). Returns ``(K, how)``.
    """
    try:
        from PIL import Image
    except ImportError:  # pragma: no cover - Pillow comes with matplotlib
        return None
    import warnings

    try:
        with warnings.catch_warnings(), Image.open(image_path) as im:
            warnings.simplefilter("ignore")  # Pillow warns on slightly malformed maker EXIF
            exif = im.getexif()
            sub = exif.get_ifd(0x8769) if hasattr(exif, "get_ifd") else {}
            tags = {**dict(exif), **dict(sub)}
            exif_w = im.size[0]
    except Exception:  # noqa: BLE001 - no EXIF is a normal case
        return None
    focal = tags.get(0x920A)  # FocalLength, mm
    fpx_res, unit = tags.get(0xA20E), tags.get(0xA210, 2)  # FocalPlaneXResolution, unit
    f35 = tags.get(0xA405)  # FocalLengthIn35mmFilm
    # FocalPlaneXResolution refers to the photo as the camera wrote it (PixelXDimension wide);
    # a resized copy keeps that EXIF, so scale by the width actually calibrated
    ref_w = tags.get(0xA002) or exif_w
    scale = width / float(ref_w) if ref_w else 1.0
    if focal and fpx_res:
        per_mm = float(fpx_res) / {2: 25.4, 3: 10.0, 4: 1.0, 5: 1e-3}.get(int(unit), 25.4)
        f_px = float(focal) * per_mm * scale
        how = f"EXIF FocalLength {float(focal):g} mm and FocalPlaneXResolution"
    elif f35:
        f_px = float(f35) * width / 36.0
        how = f"EXIF FocalLengthIn35mmFilm {float(f35):g} mm"
    else:
        return None
    K = np.array([[f_px, 0.0, (width - 1) / 2.0], [0.0, f_px, (height - 1) / 2.0], [0, 0, 1.0]])
    return K, how


def photo_size(path) -> tuple[int, int]:
    """``(width, height)`` of a photo in pixels, without decoding it when Pillow can."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"image not found: {p}")
    try:
        from PIL import Image

        with Image.open(p) as im:
            return int(im.size[0]), int(im.size[1])
    except Exception:  # noqa: BLE001 - fall back to OpenCV for what Pillow cannot open
        from ..io.images import read_image

        a = read_image(p, grey=True)
        return a.shape[1], a.shape[0]


def scale_intrinsics(camera: Camera, width: int, height: int) -> np.ndarray:
    """K of ``camera`` for another image size of the same aspect ratio.

    Scales about the image *corner* (pixel centres move: ``c' = (c + 0.5)·s − 0.5``).
    """
    sx, sy = width / camera.width, height / camera.height
    if abs(sx - sy) > 1e-3 * max(sx, sy):
        raise InputError(
            f"intrinsics are for {camera.width}×{camera.height} px, the photo is"
            f" {width}×{height}: different aspect ratio (cropped photo?); use intrinsics of"
            " this image size"
        )
    K = camera.K.copy()
    K[0, :] *= sx
    K[1, :] *= sy
    K[0, 2] = (camera.K[0, 2] + 0.5) * sx - 0.5
    K[1, 2] = (camera.K[1, 2] + 0.5) * sy - 0.5
    return K


def start_intrinsics(width: int, height: int, *, intrinsics=None, focal_mm=None,
                     sensor_width_mm=None, image=None, crs: str | None = None):
    """Start intrinsics for a GCP calibration, from what a geologist usually has.

    In order: ``intrinsics`` (any camera file :func:`import_camera` reads: a Metashape or
    OpenCV calibration, a chessboard result, a previous DIPHORM camera; scaled to the photo
    size when that differs with the same aspect ratio), ``focal_mm`` with ``sensor_width_mm``,
    the photo's EXIF focal length, and else nothing (the focal length is then estimated from
    the GCPs by :func:`calibrate_from_gcps`).

    Returns
    -------
    (K or None, dist or None, how) — ``how`` says where they came from.

    Raises
    ------
    InputError
        The intrinsics file is in another CRS than ``crs`` (its pose would not match), only
        one of focal/sensor width is given.
    """
    from ._diagnostics import same_crs
    from ._formats import import_camera

    if intrinsics:
        cam = import_camera(intrinsics)
        if cam.crs and crs and not same_crs(cam.crs, crs):
            raise InputError(
                f"{intrinsics} is in CRS {cam.crs}, the GCPs in {crs}: give GCPs and camera in"
                " the same CRS (or reproject the GCPs)"
            )
        K = cam.K if (cam.width, cam.height) == (width, height) else \
            scale_intrinsics(cam, width, height)
        return K, cam.dist, f"intrinsics from {intrinsics}"
    if (focal_mm is None) != (sensor_width_mm is None):
        raise InputError("--focal-mm and --sensor-width-mm go together (f_px = focal · width /"
                         " sensor width)")
    if focal_mm is not None:
        K = intrinsics_from_focal(width, height, focal_mm, sensor_width_mm)
        return K, None, f"focal {focal_mm:g} mm on a {sensor_width_mm:g} mm sensor"
    if image is not None:
        exif = intrinsics_from_exif(image, width, height)
        if exif is not None:
            return exif[0], None, exif[1]
    return None, None, "focal length estimated from the GCPs (DLT)"


# ---------------------------------------------------------------------- start values


def _dlt_focal(X: np.ndarray, uv: np.ndarray) -> float:
    """Focal length (px) of the direct linear transform of ≥ 6 non-coplanar GCPs."""
    from scipy.linalg import rq

    def norm_tf(a):
        m = a.mean(axis=0)
        s = math.sqrt(a.shape[1]) / np.mean(np.linalg.norm(a - m, axis=1))
        T = np.eye(a.shape[1] + 1)
        T[:-1, :-1] *= s
        T[:-1, -1] = -s * m
        return T

    T3, T2 = norm_tf(X), norm_tf(uv)
    Xh = np.column_stack([X, np.ones(len(X))]) @ T3.T
    uh = np.column_stack([uv, np.ones(len(uv))]) @ T2.T
    rows = []
    for (x, y, w), Xi in zip(uh, Xh):
        rows.append(np.concatenate([np.zeros(4), -w * Xi, y * Xi]))
        rows.append(np.concatenate([w * Xi, np.zeros(4), -x * Xi]))
    _, _, vt = np.linalg.svd(np.asarray(rows))
    P = np.linalg.inv(T2) @ vt[-1].reshape(3, 4) @ T3
    K, _ = rq(P[:, :3])
    K = K / K[2, 2]
    return float((abs(K[0, 0]) + abs(K[1, 1])) / 2.0)


def _rotation(rotvec: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(rotvec).as_matrix()


def _initial_pose(X: np.ndarray, uv: np.ndarray, K: np.ndarray, dist: np.ndarray,
                  threshold_px: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World→camera ``R``, centre ``C`` (local frame) and inlier mask by PnP (RANSAC when
    N ≥ 6; all GCPs are inliers otherwise)."""
    import cv2

    obj = np.ascontiguousarray(X.reshape(-1, 1, 3))
    img = np.ascontiguousarray(uv.reshape(-1, 1, 2))
    ok, rvec, tvec = False, None, None
    inliers = np.ones(len(X), bool)
    if len(X) >= 6:
        try:
            ok, rvec, tvec, idx = cv2.solvePnPRansac(
                obj, img, K, dist, iterationsCount=1000, reprojectionError=threshold_px,
                confidence=0.999, flags=cv2.SOLVEPNP_EPNP)
        except cv2.error:
            ok = False
        if ok and idx is not None and len(idx) >= max(MIN_GCPS_POSE, len(X) // 2):
            inliers = np.zeros(len(X), bool)
            inliers[np.asarray(idx).ravel()] = True
        else:
            ok = False
    if not ok:
        try:
            ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_SQPNP)
        except cv2.error as exc:
            raise CalibrationError(f"PnP failed on these GCPs: {exc}") from exc
    if not ok:
        raise CalibrationError("PnP found no camera pose for these GCPs; check their u, v and x,"
                               " y, z (same GCP order, same CRS)")
    R = cv2.Rodrigues(rvec)[0]
    return R, -R.T @ tvec.ravel(), inliers


# ---------------------------------------------------------------------- adjustment


class _Model:
    """Parameter vector ↔ cameras: [refined intrinsics..., per view: δrot (3), centre (3)]."""

    def __init__(self, K0, dist0, R0s, width, height, refine):
        self.K0 = np.asarray(K0, float)
        self.dist0 = np.asarray(dist0, float)
        self.R0s = [np.asarray(R, float) for R in R0s]
        self.width, self.height = width, height
        self.refine = refine
        self.aspect = self.K0[1, 1] / self.K0[0, 0]

    def names(self) -> list:
        out = list(self.refine)
        for v in range(len(self.R0s)):
            out += [f"rot_x_{v}", f"rot_y_{v}", f"rot_z_{v}",
                    f"centre_x_{v}", f"centre_y_{v}", f"centre_z_{v}"]
        return out

    def pack(self, Cs) -> np.ndarray:
        intr = []
        for n in self.refine:
            if n == "f":
                intr.append(self.K0[0, 0])
            elif n == "cx":
                intr.append(self.K0[0, 2])
            elif n == "cy":
                intr.append(self.K0[1, 2])
            else:
                intr.append(self.dist0[_DIST_INDEX[n]])
        poses = [np.concatenate([np.zeros(3), C]) for C in Cs]
        return np.concatenate([np.asarray(intr, float)] + poses)

    def intrinsics(self, p):
        K = self.K0.copy()
        dist = self.dist0.copy()
        for n, val in zip(self.refine, p[: len(self.refine)]):
            if n == "f":
                K[0, 0], K[1, 1] = val, val * self.aspect
            elif n == "cx":
                K[0, 2] = val
            elif n == "cy":
                K[1, 2] = val
            else:
                dist[_DIST_INDEX[n]] = val
        return K, dist

    def pose(self, p, v):
        q = p[len(self.refine) + 6 * v: len(self.refine) + 6 * v + 6]
        return _rotation(q[:3]) @ self.R0s[v], q[3:]

    def camera(self, p, v, origin=None, **kw) -> Camera:
        K, dist = self.intrinsics(p)
        R, C = self.pose(p, v)
        if origin is not None:
            C = C + origin
        return Camera.from_centre(K, dist, R, C, self.width, self.height, **kw)


def _adjust(model: _Model, p0, Xs, uvs, masks):
    from scipy.optimize import least_squares

    def fun(p):
        out = []
        for v, (X, uv, m) in enumerate(zip(Xs, uvs, masks)):
            xy, _ = model.camera(p, v).project(X[m])
            r = xy - uv[m]
            r[~np.isfinite(r)] = 1e4  # behind the camera: a large, finite residual
            out.append(r.ravel())
        return np.concatenate(out)

    res = least_squares(fun, p0, method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12,
                        gtol=1e-12, max_nfev=200 * (len(p0) + 1))
    return res


def calibrate_from_gcps(
    gcps: GcpSet | Sequence[GcpSet],
    width: int,
    height: int,
    *,
    K=None,
    dist=None,
    refine=(),
    crs: str | None = None,
    label: str = "camera",
    outlier_px: float = 3.0,
    reject_outliers: bool = True,
    metadata: dict | None = None,
    progress: Callable[[float], None] | None = None,
) -> CalibrationResult:
    """Calibrate a camera from GCPs seen on one or several photos of it.

    Parameters
    ----------
    gcps : GcpSet or sequence of GcpSet
        World ``xyz`` (site CRS, metres) and pixel ``uv`` (original photo, ``(col, row)``) of
        the GCPs, one set per photo. Several photos share the intrinsics, each has its pose.
    width, height : int
        Image size in pixels.
    K : array_like (3, 3), optional
        Start (or fixed) intrinsics. Without it a focal length is estimated from the GCPs by a
        direct linear transform (≥ 6 non-coplanar GCPs) and ``f`` is refined.
    dist : array_like, optional
        Start (or fixed) OpenCV distortion ``(k1, k2, p1, p2[, k3[, k4, k5, k6]])``; default 0.
    refine : str or sequence of str
        Intrinsics to adjust, among ``f, cx, cy, k1, k2, p1, p2, k3``.
    crs : str, optional
        CRS of the GCPs' world coordinates, stored in the camera.
    outlier_px : float
        Smallest residual (px) that can make a GCP an outlier; the threshold is
        ``max(outlier_px, 3.5 × robust RMSE)``.
    reject_outliers : bool
        Reject GCPs beyond that threshold (needs some redundancy).

    Raises
    ------
    CalibrationError
        Too few GCPs (4 per photo; 6 in total with refinement), GCPs outside the image,
        collinear, coplanar with refinement, behind the camera, or too many outliers.
    """
    sets = [gcps] if isinstance(gcps, GcpSet) else list(gcps)
    if not sets:
        raise CalibrationError("no GCPs given")
    refine = parse_refine(refine)
    warnings: list = []
    report = progress or (lambda _p: None)
    if K is None and "f" not in refine:
        refine = parse_refine(("f",) + refine)
        warnings.append("no start intrinsics: focal length estimated from the GCPs (DLT) and"
                        " refined; give --intrinsics or --focal-mm/--sensor-width-mm if known")
    n_total = sum(len(s) for s in sets)
    for s in sets:
        if len(s) < MIN_GCPS_POSE:
            raise CalibrationError(
                f"{Path(s.source).name}: {len(s)} GCP(s); a camera pose needs at least"
                f" {MIN_GCPS_POSE} — add GCPs spread over the image"
            )
    n_params = len(refine) + 6 * len(sets)
    if refine and (n_total < MIN_GCPS_REFINE or 2 * n_total <= n_params):
        need = max(MIN_GCPS_REFINE, n_params // 2 + 1)
        raise CalibrationError(
            f"refining {', '.join(refine)} needs at least {need} GCPs, got {n_total}: add GCPs"
            " or refine fewer parameters (or none, with known --intrinsics)"
        )
    for s in sets:
        names = [s.where(i) for i in range(len(s))]
        # A plane of GCPs is refused only without start intrinsics (the DLT needs depth);
        # with them, whether the focal length is determined is decided after the adjustment
        # from its covariance (a tilted plane seen obliquely fixes f, one seen head-on not).
        warnings += check_gcp_geometry(s.ids, s.xyz, s.uv, width, height, names=names,
                                       planar_ok=K is not None or len(sets) > 1)
    origin = np.mean(np.vstack([s.xyz for s in sets]), axis=0)
    Xs = [s.xyz - origin for s in sets]
    uvs = [s.uv for s in sets]
    dist0 = np.zeros(4) if dist is None else np.asarray(dist, float).ravel()
    if "k3" in refine and dist0.size == 4:
        dist0 = np.concatenate([dist0, [0.0]])
    if K is None:
        biggest = max(range(len(sets)), key=lambda i: len(sets[i]))
        if len(sets[biggest]) < 6:
            raise CalibrationError(
                f"without intrinsics the focal length is estimated from ≥ 6 GCPs, got"
                f" {len(sets[biggest])}; give --intrinsics or --focal-mm and --sensor-width-mm"
            )
        f0 = _dlt_focal(Xs[biggest], uvs[biggest])
        if not (0.1 * width < f0 < 50 * width):
            raise CalibrationError(
                f"the focal length estimated from the GCPs ({f0:.0f} px) is implausible: check"
                " the GCPs, or give --intrinsics or --focal-mm and --sensor-width-mm"
            )
        K0 = np.array([[f0, 0, (width - 1) / 2.0], [0, f0, (height - 1) / 2.0], [0, 0, 1.0]])
    else:
        K0 = np.asarray(K, float).reshape(3, 3)
    report(5)
    ransac_px = max(8.0, 4 * outlier_px) * (3.0 if K is None else 1.0)
    poses = [_initial_pose(X, uv, K0, dist0, ransac_px) for X, uv in zip(Xs, uvs)]
    model = _Model(K0, dist0, [R for R, _, _ in poses], width, height, refine)
    p = model.pack([C for _, C, _ in poses])
    redundancy = 2 * n_total - n_params
    can_reject = reject_outliers and redundancy >= 4
    # RANSAC's consensus is the first guess of the inliers; the loop below re-admits GCPs
    # that fit the adjusted camera.
    masks = [m.copy() if can_reject else np.ones(len(m), bool) for _, _, m in poses]
    if reject_outliers and not can_reject:
        warnings.append(f"only {n_total} GCPs for {n_params} unknowns: outliers cannot be"
                        " detected; add GCPs")
    res = None
    threshold, errs = float("nan"), []
    for it in range(10):
        res = _adjust(model, p, Xs, uvs, masks)
        p = res.x
        report(10 + 8 * it)
        if not can_reject:
            break
        errs = [np.hypot(*(model.camera(p, v).project(X)[0] - uv).T) for v, (X, uv) in
                enumerate(zip(Xs, uvs))]
        inl = np.concatenate([e[m] for e, m in zip(errs, masks)])
        robust_rms = 1.2011 * float(np.median(inl))  # median of a 2-D Gaussian norm → RMS
        threshold = max(outlier_px, 3.5 * robust_rms)
        new = [np.nan_to_num(e, nan=np.inf) <= threshold for e in errs]
        if all(np.array_equal(a, b) for a, b in zip(new, masks)):
            break
        masks = new
        if sum(int(m.sum()) for m in masks) < 2 * n_total / 3:
            break
    n_in = sum(int(m.sum()) for m in masks)
    if can_reject and (n_in < max(MIN_GCPS_REFINE if refine else MIN_GCPS_POSE,
                                  (n_params + 2) // 2)
                       or n_in < 2 * n_total / 3 or any(m.sum() < MIN_GCPS_POSE for m in masks)):
        worst = sorted(((e[i], sets[v].where(i)) for v, e in enumerate(errs)
                        for i in range(len(e)) if not masks[v][i]), reverse=True)
        raise CalibrationError(
            f"{n_total - n_in} of {n_total} GCPs are inconsistent with one camera (residual"
            f" > {threshold:.1f} px): " + "; ".join(f"{w} {e:.1f} px" for e, w in worst[:5])
            + ". Check their ids, coordinates and CRS, or the start intrinsics"
        )
    report(90)

    # Covariance from the Jacobian at the solution, with the rotations re-based on the
    # solution (δ = 0) so that the angular block is in small rotations about the camera axes.
    rebased = _Model(*model.intrinsics(p), [model.pose(p, v)[0] for v in range(len(sets))],
                     width, height, refine)
    p = rebased.pack([model.pose(p, v)[1] for v in range(len(sets))])
    model = rebased
    res = _adjust(model, p, Xs, uvs, masks)
    p = res.x
    J = res.jac
    m, n = J.shape
    dof = m - n
    s2 = float(np.sum(res.fun ** 2) / dof) if dof > 0 else float("nan")
    cov = s2 * np.linalg.pinv(J.T @ J)
    names = model.names()
    sigma = {}
    for i, name in enumerate(refine):
        unit = "_px" if name in ("f", "cx", "cy") else ""
        sigma[name + unit] = float(math.sqrt(max(cov[i, i], 0.0)))

    if "f" in refine:
        R0 = model.pose(p, 0)[0]
        warnings += focal_determination(J, s2, refine.index("f"), len(refine) + 3, R0[2],
                                        model.intrinsics(p)[0][0, 0],
                                        np.vstack([X[mk] for X, mk in zip(Xs, masks)]))

    cams, residuals, outliers = [], [], []
    meta = dict(metadata or {})
    for v, s in enumerate(sets):
        cam = model.camera(p, v, origin=origin, crs=crs, label=label)
        res_v = gcp_residuals(cam, s.ids, s.xyz, s.uv, view=v, inlier=masks[v])
        behind = [s.where(i) for i, d in enumerate(cam.world_to_camera(s.xyz)[:, 2]) if d <= 0]
        if behind:
            raise CalibrationError(
                f"after calibration {', '.join(behind)} lie behind the camera: the GCPs are"
                " inconsistent (wrong CRS, swapped x/y, or u/v of another photo)"
            )
        residuals += res_v
        outliers += [r.id for r in res_v if not r.inlier]
        # pose uncertainties: centre (m) directly, angles by a numerical Jacobian
        k = len(refine) + 6 * v
        sfx = "" if len(sets) == 1 else f"_{v}"
        for a, axis in enumerate("xyz"):
            sigma[f"centre_{axis}_m{sfx}"] = float(math.sqrt(max(cov[k + 3 + a, k + 3 + a], 0)))
        base = np.array(view_angles_deg(cam.R))
        Ja = np.zeros((3, 3))
        for a in range(3):
            d = np.zeros(3)
            d[a] = 1e-6
            Ja[:, a] = (np.array(view_angles_deg(_rotation(d) @ cam.R)) - base) / 1e-6
        ca = Ja @ cov[k:k + 3, k:k + 3] @ Ja.T
        for a, nm in enumerate(("azimuth_deg", "elevation_deg", "roll_deg")):
            sigma[f"{nm}{sfx}"] = float(math.sqrt(max(ca[a, a], 0.0)))
        cams.append(cam)
    rm = rmse_px(residuals)
    if rm > 5.0:
        warnings.append(f"RMSE {rm:.1f} px is large for picked GCPs: check the start intrinsics"
                        " (or refine them) and the GCPs with the largest residuals")
    if outliers:
        warnings.append(f"rejected {len(outliers)} GCP(s) as outliers: {', '.join(outliers)}")
    for cam in cams:
        cam.rmse_px = rm
        cam.metadata = {
            **meta,
            "calibration": {
                "method": "gcps",
                "n_gcps": n_total,
                "n_inliers": n_total - len(outliers),
                "refined": list(refine),
                "sigma": sigma,
                "outliers": outliers,
                "sigma0_px": math.sqrt(s2) if math.isfinite(s2) else None,
            },
        }
    report(100)
    return CalibrationResult(cams[0], cams, residuals, rm, sigma, cov, names, refine,
                             outliers, warnings)


#: Picking error (px) assumed when judging whether GCPs determine the focal length: the fit's
#: own a-posteriori σ when larger (a noise-free synthetic fit must not look determined).
PICK_SIGMA_PX = 0.5
#: Relative 1σ of f above which a refinement of f is refused (undetermined), and above which
#: it is warned about.
F_SIGMA_REFUSE = 0.02
F_SIGMA_WARN = 0.005
#: A plane of GCPs within this angle (°) of the image plane is refused whatever σ_f says: there
#: f is separated from the camera's distance only by the distortion model being exact
#: (the correlation of f with the distance is −1.000).
HEAD_ON_DEG = 5.0


def focal_determination(J: np.ndarray, s2: float, i_f: int, i_centre: int, view_dir,
                        f_px: float, X: np.ndarray) -> list[str]:
    """Is the focal length determined by the GCPs? Judge it from the adjustment's covariance.

    ``J`` is the Jacobian of the residuals (px) at the solution, ``i_f`` the column of ``f``,
    ``i_centre`` the first of the three columns of the (first) camera centre, ``view_dir`` its
    optical axis (world), ``X`` the inlier GCPs (local frame). The σ of ``f`` is evaluated for
    picks of ``max(σ₀, 0.5 px)``; its correlation with the camera's distance along the axis is
    what a plane seen head-on makes ±1 (moving closer and widening the lens look alike).

    Returns warnings (σ_f above 0.5 % of f); raises :class:`CalibrationError` when σ_f exceeds
    2 % of f, or when the GCPs lie on a plane within 5° of the image plane (head-on).
    """
    norms = np.linalg.norm(J, axis=0)
    norms[norms == 0] = 1.0
    Jn = J / norms
    sv = np.linalg.svd(Jn, compute_uv=False)
    d = np.asarray(view_dir, dtype=np.float64)
    c = slice(i_centre, i_centre + 3)
    if sv[-1] <= 1e-12 * sv[0]:
        sf, corr = float("inf"), 1.0
    else:
        N = np.linalg.inv(Jn.T @ Jn) / np.outer(norms, norms)
        pick = max(math.sqrt(s2) if math.isfinite(s2) else 0.0, PICK_SIGMA_PX)
        sf = pick * math.sqrt(max(N[i_f, i_f], 0.0))
        var_d = float(d @ N[c, c] @ d)
        corr = float(N[i_f, c] @ d) / math.sqrt(max(N[i_f, i_f] * var_d, 1e-300))
    ext = np.linalg.svd(X - X.mean(axis=0), full_matrices=False)
    thick = float(ext[1][2] / ext[1][0])
    tilt = math.degrees(math.acos(min(1.0, abs(float(ext[2][2] @ d)))))
    rel = sf / f_px
    how = (f"σ_f = {sf:.0f} px ({100 * rel:.2f} % of f) for {PICK_SIGMA_PX:g} px picks, "
           f"correlation of f with the camera's distance along its view {corr:+.3f}; GCPs: "
           f"thickness/extent {thick:.3f}" + (f", their plane tilted {tilt:.0f}° from the "
                                              "image plane" if thick < 0.02 else ""))
    head_on = thick < 0.02 and tilt < HEAD_ON_DEG
    if not rel <= F_SIGMA_REFUSE or head_on:
        why = ("the GCPs lie on a plane seen nearly head-on: moving the camera closer and "
               "widening the lens look the same" if thick < 0.02 and tilt < 15 else
               "the GCPs do not constrain it")
        raise CalibrationError(
            f"the focal length is not determined by these GCPs ({how}): {why}; add GCPs at "
            "other depths or on a slope seen obliquely, or start from known intrinsics "
            "(--intrinsics) without refining f")
    if rel > F_SIGMA_WARN:
        return [f"the focal length is only loosely determined by these GCPs ({how}); check "
                "it against the lens, or add GCPs at other depths"]
    return []


# ---------------------------------------------------------------------- chessboard


@dataclass
class ChessboardResult:
    """Intrinsics from chessboard photos (:func:`calibrate_chessboard`)."""

    K: np.ndarray
    dist: np.ndarray
    rms_px: float
    width: int
    height: int
    used: list
    rejected: list

    def camera(self, label: str = "camera") -> Camera:
        """An intrinsics-only camera (identity pose, no CRS) to start a GCP calibration."""
        return Camera(self.K, self.dist, np.eye(3), np.zeros(3), self.width, self.height,
                      crs=None, label=label, rmse_px=self.rms_px,
                      metadata={"intrinsics_only": True,
                                "calibration": {"method": "chessboard", "images": self.used}})


def calibrate_chessboard(images, pattern: tuple[int, int] = (9, 6), square_size: float = 1.0,
                         progress: Callable[[float], None] | None = None) -> ChessboardResult:
    """Intrinsics ``K`` and distortion ``(k1, k2, p1, p2, k3)`` from chessboard photos.

    Parameters
    ----------
    images : folder path or sequence of paths
        Photos of a flat chessboard in several orientations, all of the same size.
    pattern : (int, int)
        Inner corners per row and per column (e.g. ``(9, 6)`` for a 10 × 7 squares board).
    square_size : float
        Square side (any unit; it only scales the board poses, not the intrinsics).

    Raises
    ------
    CalibrationError
        Fewer than 3 photos where the board is found, or photos of different sizes.
    """
    import cv2

    from ..io.images import read_image

    if isinstance(images, (str, Path)):
        folder = Path(images)
        if not folder.is_dir():
            raise InputError(f"chessboard folder not found: {folder}")
        paths = sorted(p for p in folder.iterdir()
                       if p.suffix.lower() in (".jpg", ".jpeg", ".png", ".tif", ".tiff"))
    else:
        paths = [Path(p) for p in images]
    if not paths:
        raise InputError(f"no images (jpg, png, tif) in {images}")
    cols, rows = int(pattern[0]), int(pattern[1])
    board = np.zeros((rows * cols, 3), np.float32)
    board[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * float(square_size)
    obj, img, used, rejected, size = [], [], [], [], None
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    for i, path in enumerate(paths):
        grey = read_image(path, grey=True)
        g8 = cv2.normalize(grey, None, 0, 255, cv2.NORM_MINMAX).astype(np.uint8)
        if size is None:
            size = (g8.shape[1], g8.shape[0])
        elif size != (g8.shape[1], g8.shape[0]):
            raise CalibrationError(
                f"{path.name} is {g8.shape[1]}×{g8.shape[0]}, the others {size[0]}×{size[1]};"
                " all chessboard photos must come from the same camera setting"
            )
        found, corners = cv2.findChessboardCorners(
            g8, (cols, rows), flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
        if not found:
            rejected.append(path.name)
            continue
        corners = cv2.cornerSubPix(g8, corners, (5, 5), (-1, -1), crit)
        obj.append(board)
        img.append(corners)
        used.append(path.name)
        if progress:
            progress(80.0 * (i + 1) / len(paths))
    if len(used) < 3:
        raise CalibrationError(
            f"the {cols}×{rows} chessboard was found in {len(used)} of {len(paths)} photos;"
            " need ≥ 3 (check --pattern: inner corners per row × per column)"
        )
    rms, K, dist, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    if progress:
        progress(100)
    return ChessboardResult(np.asarray(K, float), np.asarray(dist, float).ravel()[:5],
                            float(rms), size[0], size[1], used, rejected)
