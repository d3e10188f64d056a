"""Camera-motion models fitted on stable anchors, and their removal from the nodes (§2.2, §3.3).

Every model is a plane projective map ``p' ~ H p`` from a reference pixel ``p = (x, y, 1)`` to
where the same fixed point appears in the later photo (undistorted pixels, ``(x, y) = (col,
row)``, top-left pixel centre (0, 0)):

* ``rotation`` — ``H = K R K⁻¹``: the later camera is the reference one turned by the small
  rotation ``R`` (3 parameters, the rotation vector); exact for a camera that only turns,
  whatever the depth of the anchors;
* ``homography`` — any ``H`` (8 parameters);
* ``similarity`` — scale, rotation in the image plane and translation (4 parameters);
* ``translation`` — ``(tx, ty)`` (2 parameters).

The fit minimises the anchors' reprojection residuals weighted by each node's 1σ (Huber loss,
then the anchors beyond 3.5 robust σ are rejected and the fit repeated on the rest). Parameter
covariance: ``s² (JᵀJ)⁻¹`` of the last (least-squares) fit, ``s²`` the a-posteriori variance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import InputError

__all__ = ["MODELS", "CameraMotion", "describe_motion", "estimate_motion", "estimate_translation",
           "homography_apply", "remove_motion"]

#: Motion models, most constrained last. ``rotation`` needs the camera matrix ``K``.
MODELS = ("rotation", "homography", "similarity", "translation")
_N_PARAMS = {"rotation": 3, "homography": 8, "similarity": 4, "translation": 2}
#: Floor added in quadrature to each node's σ (px): a DIC σ of 0.001 px must not give one node
#: the weight of a thousand.
SIGMA_FLOOR_PX = 0.01
#: Residuals below this (px) never make an anchor an outlier.
OUTLIER_MIN_PX = 0.05


def homography_apply(H: np.ndarray, x, y) -> tuple[np.ndarray, np.ndarray]:
    """``(x', y')`` of the points ``(x, y)`` (px) mapped by the 3×3 ``H``."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    w = H[2, 0] * x + H[2, 1] * y + H[2, 2]
    return ((H[0, 0] * x + H[0, 1] * y + H[0, 2]) / w,
            (H[1, 0] * x + H[1, 1] * y + H[1, 2]) / w)


def _rotation_matrix(rotvec) -> np.ndarray:
    """Rodrigues' formula (no OpenCV/scipy call: this runs inside the fit's inner loop)."""
    r = np.asarray(rotvec, dtype=np.float64)
    th = float(np.linalg.norm(r))
    Kx = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + Kx
    Kx /= th
    return np.eye(3) + math.sin(th) * Kx + (1.0 - math.cos(th)) * (Kx @ Kx)


def _conditioning(centre, scale) -> tuple[np.ndarray, np.ndarray]:
    """``N`` (pixels → centred, scaled coordinates) and its inverse."""
    cx, cy = centre
    N = np.array([[1.0 / scale, 0, -cx / scale], [0, 1.0 / scale, -cy / scale], [0, 0, 1.0]])
    Ni = np.array([[scale, 0, cx], [0, scale, cy], [0, 0, 1.0]])
    return N, Ni


def _matrix(model: str, p: np.ndarray, K, N, Ni) -> np.ndarray:
    """The 3×3 map of the parameter vector ``p`` (pixels → pixels)."""
    if model == "rotation":
        return K @ _rotation_matrix(p) @ np.linalg.inv(K)
    if model == "translation":
        return np.array([[1.0, 0, p[0]], [0, 1.0, p[1]], [0, 0, 1.0]])
    if model == "similarity":
        A = np.array([[1.0 + p[0], -p[1], p[2]], [p[1], 1.0 + p[0], p[3]], [0, 0, 1.0]])
    else:  # homography in conditioned coordinates: I + P, P[2, 2] = 0
        A = np.eye(3) + np.append(p, 0.0).reshape(3, 3)
    return Ni @ A @ N


@dataclass
class CameraMotion:
    """Image motion of a later photo relative to the reference, measured on stable anchors.

    Attributes
    ----------
    model : str
        One of :data:`MODELS`.
    params : dict
        The fitted parameters in user units. ``rotation``: ``rx_deg, ry_deg, rz_deg``, the
        rotation vector of ``R`` about the camera's x (right: a tilt), y (down: a pan) and z
        (optical axis: a roll) axes, degrees; ``similarity``: ``scale``, ``angle_deg``, ``tx_px``,
        ``ty_px`` (motion of the conditioning centre); ``translation``: ``tx_px, ty_px``;
        ``homography``: ``H`` (3×3 nested list, pixels → pixels).
    param_sigma : dict
        1σ of ``params`` (same keys, same units; for a homography the σ of the image motion at
        the centre and the corners, ``motion_sigma_px``).
    H : ndarray (3, 3)
        ``p_later ~ H p_ref`` in (undistorted) pixels.
    n_used, n_rejected : int
        Anchor nodes in the final fit, and ok anchor nodes rejected as outliers.
    residual_rms_px : float
        RMS of the 2-D residual of the anchors used, px.
    shift_px : float
        Largest image motion over the image (its corners and centre), px.
    recalibrate : bool
        ``shift_px`` exceeds the limit, or :attr:`warnings` says the anchors or the camera
        position moved.
    warnings : list of str
        One line each, with the numbers.
    """

    model: str
    params: dict
    param_sigma: dict
    H: np.ndarray
    n_used: int
    n_rejected: int
    residual_rms_px: float
    shift_px: float
    recalibrate: bool = False
    warnings: list = field(default_factory=list)
    vector: np.ndarray = field(default=None, repr=False)
    covariance: np.ndarray = field(default=None, repr=False)
    K: np.ndarray | None = field(default=None, repr=False)
    conditioning: tuple = field(default=((0.0, 0.0), 1.0), repr=False)

    def predict(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Camera-only image motion ``(du, dv)`` (px, +x right, +y down) at reference pixels
        ``(x, y)``. Usable as ``match_grid(..., initial=motion.predict)``."""
        xs, ys = homography_apply(self.H, x, y)
        return xs - np.asarray(x, dtype=np.float64), ys - np.asarray(y, dtype=np.float64)

    def predict_sigma(self, x, y) -> np.ndarray:
        """1σ of :meth:`predict` at ``(x, y)`` (RMS of the u and v components, px)."""
        x = np.atleast_1d(np.asarray(x, dtype=np.float64))
        y = np.atleast_1d(np.asarray(y, dtype=np.float64))
        if self.covariance is None or self.vector is None:
            return np.zeros(x.shape)
        N, Ni = _conditioning(*self.conditioning)
        base = homography_apply(self.H, x, y)
        J = np.empty((x.size, 2, self.vector.size))
        for k in range(self.vector.size):
            step = 1e-7 * max(1.0, abs(float(self.vector[k])))
            p = self.vector.copy()
            p[k] += step
            xs, ys = homography_apply(_matrix(self.model, p, self.K, N, Ni), x, y)
            J[:, 0, k] = ((xs - base[0]) / step).ravel()
            J[:, 1, k] = ((ys - base[1]) / step).ravel()
        var = np.einsum("nik,kl,nil->n", J, self.covariance, J)
        return np.sqrt(np.maximum(var, 0.0) / 2.0).reshape(x.shape)

    def inverse_map(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        """Reference pixel of the later photo's pixel ``(x, y)`` (``H⁻¹``)."""
        return homography_apply(np.linalg.inv(self.H), x, y)

    def scaled(self, factor: float) -> CameraMotion:
        """The same motion for images ``factor`` times larger (pixel ``X = (x + 0.5)·f − 0.5``).

        Used to carry a motion measured on reduced images to the full-resolution ones.
        """
        S = np.array([[factor, 0, 0.5 * (factor - 1)], [0, factor, 0.5 * (factor - 1)],
                      [0, 0, 1.0]])
        H = S @ self.H @ np.linalg.inv(S)
        K = None if self.K is None else S @ self.K
        (cx, cy), sc = self.conditioning
        cond = (((cx + 0.5) * factor - 0.5, (cy + 0.5) * factor - 0.5), sc * factor)
        vec, cov = self.vector, self.covariance
        # Only the translation model is in pixels; the rotation vector and the conditioned
        # similarity/homography parameters do not change (S·Ni is the new conditioning).
        if self.model == "translation" and vec is not None:
            vec = vec * factor
            cov = cov * factor ** 2 if cov is not None else None
        params = dict(self.params)
        sig = dict(self.param_sigma)
        for d in (params, sig):
            for k in ("tx_px", "ty_px", "motion_sigma_px"):
                if k in d and d[k] is not None:
                    d[k] = d[k] * factor
        if "H" in params:
            params["H"] = H.tolist()
        return replace(self, H=H, K=K, conditioning=cond, vector=vec, covariance=cov,
                       params=params, param_sigma=sig, shift_px=self.shift_px * factor,
                       residual_rms_px=self.residual_rms_px * factor)

    # backwards-compatible view of the translation model (image motion at the image centre)
    @property
    def du(self) -> float:
        (cx, cy), _ = self.conditioning
        return float(self.predict(cx, cy)[0])

    @property
    def dv(self) -> float:
        (cx, cy), _ = self.conditioning
        return float(self.predict(cx, cy)[1])

    def to_dict(self) -> dict:
        """JSON-able summary (what ``diphorm dic --json`` and the motion table carry)."""
        def clean(v):
            if isinstance(v, (bool, np.bool_)):
                return bool(v)
            if isinstance(v, (float, np.floating)):
                return None if not math.isfinite(float(v)) else float(v)
            if isinstance(v, (int, np.integer)):
                return int(v)
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, (list, tuple, np.ndarray)):
                return [clean(x) for x in np.asarray(v, dtype=object).tolist()]
            return v

        return clean({
            "model": self.model, "params": self.params, "param_sigma": self.param_sigma,
            "H": self.H, "n_used": self.n_used, "n_rejected": self.n_rejected,
            "residual_rms_px": self.residual_rms_px, "shift_px": self.shift_px,
            "du_centre_px": self.du, "dv_centre_px": self.dv,
            "recalibrate": self.recalibrate, "warnings": list(self.warnings)})


#: Huber threshold of the robust fit, in units of each anchor's σ.
HUBER_K = 3.0


def _gauss_newton(fun, p, sel, huber: float | None, max_iter: int = 30):
    """Iteratively reweighted Gauss–Newton on ``fun(p, sel)`` (normalised residuals).

    The models are nearly linear in their parameters near the start (a fixed camera moves by
    tiny angles): a few iterations converge. Returns ``(p, residuals, Jacobian)``.
    """
    p = np.asarray(p, dtype=np.float64).copy()
    for _ in range(max_iter):
        r = fun(p, sel)
        J = np.empty((r.size, p.size))
        for k in range(p.size):
            h = 1e-6 * max(1.0, abs(p[k]))
            q = p.copy()
            q[k] += h
            J[:, k] = (fun(q, sel) - r) / h
        w = np.ones(r.size) if huber is None else np.minimum(1.0, huber / np.maximum(
            np.abs(r), 1e-300))
        A = J.T @ (w[:, None] * J)
        g = J.T @ (w * r)
        try:
            step = -np.linalg.solve(A, g)
        except np.linalg.LinAlgError:
            step = -np.linalg.lstsq(A, g, rcond=None)[0]
        p += step
        if np.all(np.abs(step) <= 1e-10 * np.maximum(1.0, np.abs(p))):
            break
    r = fun(p, sel)
    return p, r, J


def _start(model: str, x, y, u, v, K, N, Ni) -> np.ndarray:
    """Start vector from the median translation (good for every fixed-camera motion)."""
    tx, ty = float(np.median(u)), float(np.median(v))
    if model == "translation":
        return np.array([tx, ty])
    if model == "similarity":
        return np.array([0.0, 0.0, tx, ty]) / np.array([1, 1, Ni[0, 0], Ni[1, 1]])
    if model == "homography":
        p = np.zeros(8)
        p[2], p[5] = tx / Ni[0, 0], ty / Ni[1, 1]
        return p
    # rotation: a pan/tilt that moves the principal point by (tx, ty)
    return np.array([ty / K[1, 1], -tx / K[0, 0], 0.0])


def _report(model: str, p: np.ndarray, cov: np.ndarray, H, N, Ni, K, size):
    """User-unit parameters and σ of the fitted vector ``p``."""
    s = np.sqrt(np.maximum(np.diag(cov), 0.0)) if cov is not None else np.full(p.size, np.nan)
    if model == "rotation":
        d = np.degrees(p)
        sd = np.degrees(s)
        return ({"rx_deg": d[0], "ry_deg": d[1], "rz_deg": d[2]},
                {"rx_deg": sd[0], "ry_deg": sd[1], "rz_deg": sd[2]})
    if model == "translation":
        return {"tx_px": p[0], "ty_px": p[1]}, {"tx_px": s[0], "ty_px": s[1]}
    if model == "similarity":
        scale = math.hypot(1 + p[0], p[1])
        ang = math.degrees(math.atan2(p[1], 1 + p[0]))
        return ({"scale": scale, "angle_deg": ang, "tx_px": p[2] * Ni[0, 0],
                 "ty_px": p[3] * Ni[1, 1]},
                {"scale": s[0], "angle_deg": math.degrees(s[1]), "tx_px": s[2] * Ni[0, 0],
                 "ty_px": s[3] * Ni[1, 1]})
    return {"H": H.tolist()}, {}


def _probe_points(size, x, y):
    """Image corners and centre (or the anchors' extent when the size is unknown)."""
    if size is not None:
        w, h = size
        xs = np.array([0.0, w - 1.0, 0.0, w - 1.0, (w - 1) / 2.0])
        ys = np.array([0.0, 0.0, h - 1.0, h - 1.0, (h - 1) / 2.0])
    else:
        xs = np.array([x.min(), x.max(), x.min(), x.max(), x.mean()])
        ys = np.array([y.min(), y.min(), y.max(), y.max(), y.mean()])
    return xs, ys


def estimate_motion(anchors, K: np.ndarray | None = None, model: str = "rotation",
                    weights: str = "sigma", max_shift_px: float = 10.0, min_anchors: int = 5,
                    residual_max_px: float = 0.3, rejected_max_fraction: float = 0.3,
                    image_size: tuple[int, int] | None = None) -> CameraMotion:
    """Fit a camera-motion model on the ok nodes of a stable-anchor correlation.

    Parameters
    ----------
    anchors : DicResult
        Correlation of nodes on stable ground only (``x, y, u, v, sigma, status``; px).
    K : ndarray (3, 3), optional
        Camera matrix of the (undistorted) images, px; required by ``model="rotation"``.
    model : {"rotation", "homography", "similarity", "translation"}
    weights : {"sigma", "equal"}
        ``"sigma"``: each node weighted by ``1 / (σ² + 0.01²)`` (its DIC 1σ, px).
    max_shift_px : float
        Image motion above which ``recalibrate`` is set.
    min_anchors : int
        Fewest ok anchors accepted (at least the model's parameters + 2).
    residual_max_px, rejected_max_fraction : float
        A residual RMS above ``residual_max_px`` or more than this fraction of anchors
        rejected means the anchors (or the camera position) moved: a warning and
        ``recalibrate``.
    image_size : (width, height), optional
        Where :attr:`CameraMotion.shift_px` is evaluated (default: the anchors' extent).

    Raises
    ------
    InputError
        Too few ok anchors (fog, snow, a mask that misses the stable ground), or ``rotation``
        without ``K``.
    """
    if model not in MODELS:
        raise InputError(f"unknown motion model {model!r}; choose one of {', '.join(MODELS)}")
    if model == "rotation":
        if K is None:
            raise InputError("the rotation model needs the camera matrix K of the undistorted "
                             "images: give the camera, or choose homography, similarity or "
                             "translation")
        K = np.asarray(K, dtype=np.float64).reshape(3, 3)
    if weights not in ("sigma", "equal"):
        raise InputError(f"weights={weights!r}: use 'sigma' or 'equal'")
    npar = _N_PARAMS[model]
    need = max(int(min_anchors), npar + 2)
    ok = np.asarray(anchors.status_code) == 0
    ok &= np.isfinite(anchors.u) & np.isfinite(anchors.v)
    n = int(ok.sum())
    if n < need:
        raise InputError(
            f"only {n} stable-anchor node(s) correlate (need {need} for the {model} model): the "
            "photo cannot be stabilised; check the stable mask and the photo's quality")
    x = np.asarray(anchors.x, dtype=np.float64)[ok]
    y = np.asarray(anchors.y, dtype=np.float64)[ok]
    u = np.asarray(anchors.u, dtype=np.float64)[ok]
    v = np.asarray(anchors.v, dtype=np.float64)[ok]
    if weights == "sigma":
        sig = np.asarray(anchors.sigma, dtype=np.float64)[ok]
        sig = np.sqrt(np.where(np.isfinite(sig), sig, np.nanmedian(sig)) ** 2
                      + SIGMA_FLOOR_PX ** 2)
    else:
        sig = np.ones(n)
    if K is not None:
        centre = (float(K[0, 2]), float(K[1, 2]))
    elif image_size is not None:
        centre = ((image_size[0] - 1) / 2.0, (image_size[1] - 1) / 2.0)
    else:
        centre = (float(x.mean()), float(y.mean()))
    scale = float(max(np.ptp(x), np.ptp(y), 1.0)) / 2.0
    if image_size is not None:
        scale = max(image_size) / 2.0
    N, Ni = _conditioning(centre, scale)
    xt, yt = x + u, y + v

    def resid(p, sel):
        xs, ys = homography_apply(_matrix(model, p, K, N, Ni), x[sel], y[sel])
        return np.concatenate([(xs - xt[sel]) / sig[sel], (ys - yt[sel]) / sig[sel]])

    p = _start(model, x, y, u, v, K, N, Ni)
    inl = np.ones(n, bool)
    for _ in range(8):
        p = _gauss_newton(resid, p, inl, huber=HUBER_K)[0]
        xs, ys = homography_apply(_matrix(model, p, K, N, Ni), x, y)
        e = np.hypot(xs - xt, ys - yt)
        z = e / sig
        # An outlier is far from the model both for its own σ and among the anchors in px
        # (the median of the norm of a 2-D Gaussian is 1.1774 σ): where the model itself does
        # not fit (a translation for a turn), the σ test alone would drop the best anchors.
        far_z = z > 3.5 * float(np.median(z[inl])) / 1.1774
        far_px = e > max(OUTLIER_MIN_PX, 3.5 * float(np.median(e[inl])) / 1.1774)
        new = ~(far_z & far_px)
        if new.sum() < need or np.array_equal(new, inl):
            break
        inl = new
    p, r, J = _gauss_newton(resid, p, inl, huber=None)
    dof = J.shape[0] - J.shape[1]
    s2 = float(np.sum(r ** 2) / dof) if dof > 0 else float("nan")
    cov = s2 * np.linalg.pinv(J.T @ J)
    H = _matrix(model, p, K, N, Ni)
    xs, ys = homography_apply(H, x, y)
    e = np.hypot(xs - xt, ys - yt)
    rms = float(np.sqrt(np.mean(e[inl] ** 2)))
    params, psig = _report(model, p, cov, H, N, Ni, K, image_size)
    motion = CameraMotion(model=model, params=params, param_sigma=psig, H=H,
                          n_used=int(inl.sum()), n_rejected=int(n - inl.sum()),
                          residual_rms_px=rms, shift_px=0.0, vector=p, covariance=cov, K=K,
                          conditioning=(centre, scale))
    px, py = _probe_points(image_size, x, y)
    du, dv = motion.predict(px, py)
    motion.shift_px = float(np.max(np.hypot(du, dv)))
    if model == "homography":
        motion.param_sigma = {"motion_sigma_px": float(np.max(motion.predict_sigma(px, py)))}
    warnings = []
    if motion.shift_px > max_shift_px:
        warnings.append(f"the camera moved: image motion up to {motion.shift_px:.2f} px, more "
                        f"than stabilise.max_shift_px = {max_shift_px:g} px: recalibrate it")
    if rms > residual_max_px:
        warnings.append(f"the {model} model leaves {rms:.3f} px RMS on the stable anchors "
                        f"(limit {residual_max_px:g} px): anchors moved, or the camera position "
                        "changed (not only its direction): check them and recalibrate")
    frac = (n - inl.sum()) / n
    if frac > rejected_max_fraction:
        warnings.append(f"{n - int(inl.sum())} of {n} stable anchors ({100 * frac:.0f} %) do not "
                        f"follow the {model} model (limit {100 * rejected_max_fraction:.0f} %):"
                        " part of the 'stable' ground moved, or the camera position changed")
    if model != "rotation" and len(warnings) > (motion.shift_px > max_shift_px):
        warnings[-1] += (f"; or the {model} model cannot describe this motion (a turning "
                         "camera): use the rotation model with the camera")
    motion.warnings = warnings
    motion.recalibrate = bool(warnings)
    return motion


def estimate_translation(anchors, min_anchors: int = 5, max_shift_px: float = 10.0
                         ) -> CameraMotion:
    """:func:`estimate_motion` with the ``translation`` model (the first version's API)."""
    return estimate_motion(anchors, model="translation", min_anchors=min_anchors,
                           max_shift_px=max_shift_px)


def remove_motion(result, motion: CameraMotion):
    """A copy of ``result`` (a DicResult) with the camera motion removed, node by node.

    A node at reference pixel ``p`` matched at ``q = p + (u, v)`` in the later photo would have
    been at ``H⁻¹ q`` had the camera not moved: the stabilised displacement is ``H⁻¹ q − p``
    (exact for every model; no image is resampled). ``sigma`` grows by the model's own
    uncertainty at the node (added in quadrature), the percentile filter of ``result.params``
    is applied again to the stabilised moduli (the camera motion must not decide which nodes
    are outliers), and ``result.extra["camera_motion"]`` records the motion.
    """
    from ..dic import status_codes

    x = np.asarray(result.x, dtype=np.float64)
    y = np.asarray(result.y, dtype=np.float64)
    xs, ys = motion.inverse_map(x + np.asarray(result.u, dtype=np.float64),
                                y + np.asarray(result.v, dtype=np.float64))
    u, v = xs - x, ys - y
    ok_code, pct_code = status_codes(["ok", "percentile"])
    code = np.array(result.status_code, copy=True)
    candidates = (code == ok_code) | (code == pct_code)
    code[candidates] = ok_code
    pct = result.params.percentile if result.params is not None else 100.0
    if pct < 100.0 and candidates.sum() > 1:
        mod = np.hypot(u, v)
        code[candidates & (mod > np.percentile(mod[candidates], pct))] = pct_code
    sigma = np.hypot(np.asarray(result.sigma, dtype=np.float64), motion.predict_sigma(x, y))
    extra = dict(result.extra)
    extra["camera_motion"] = motion.to_dict()
    return replace(result, u=u, v=v, status_code=code, sigma=sigma, extra=extra)


def describe_motion(motion: CameraMotion) -> str:
    """One line for a person: the model's parameters, the residual and the anchors."""
    p, s = motion.params, motion.param_sigma
    if motion.model == "rotation":
        par = ", ".join(f"{k[:2]} {p[k]:+.4f}° ± {s[k]:.4f}" for k in ("rx_deg", "ry_deg",
                                                                       "rz_deg"))
    elif motion.model == "homography":
        par = f"image motion at the centre ({motion.du:+.3f}, {motion.dv:+.3f}) px"
    else:
        par = ", ".join(f"{k} {v:+.4g}" for k, v in p.items())
    return (f"{motion.model} ({par}); largest image motion {motion.shift_px:.2f} px; residual "
            f"{motion.residual_rms_px:.3f} px RMS on {motion.n_used} stable anchors "
            f"({motion.n_rejected} rejected)")
