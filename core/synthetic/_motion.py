"""The true displacement field of the synthetic landslide.

``D(X0, t)`` is the displacement (local frame, metres) at time ``t`` of the material point whose
position at the first photo (``t0``) was ``X0``. It is separable:
``D(X0, t) = B(x0, y0) · Σ_k w_k(x0, y0) · a_k(t) · e_k(y0)``: ``B`` is the landslide body
(1 inside, a smooth 15 % ramp at its margin — a shear band —, exactly 0 outside); the zone
weights ``w_k ∝ exp(−ρ_k⁶)`` (ρ_k the elliptical distance to zone k) form a partition of unity
inside the body, so the zones blend into one continuous body and in a zone core the rate is
the zone's within < 1 %; ``e_k`` is a unit direction along the base profile of the slope
(downslope, with a small lateral component) and ``a_k(t)`` a cumulative displacement in metres
(constant rate, an acceleration towards the collapse, a slowdown after it). Outside the body
(bedrock, wall, building, valley floor) ``D = 0`` exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ZONES", "Zone", "landslide_weight", "zone_weights", "displacement_local",
           "zone_cumulative_m", "material_point", "nominal_rates", "support_mask",
           "motion_basis", "apply_basis"]


@dataclass(frozen=True)
class Zone:
    """An elliptical zone of the landslide (local metres, degrees, mm/day)."""

    name: str
    cx: float
    cy: float
    ax: float
    ay: float
    rate_mm_day: float
    lateral: float = 0.0          # lateral (+x) component relative to the downslope one
    accel: float = 0.0            # velocity at the collapse = rate · (1 + accel)
    rate_after_mm_day: float | None = None   # rate after the collapse (None: unchanged)


#: The zones (rates after the paper's Figures: ~2, 8, 7, 17 mm/day, plus a zone at ~0).
ZONES = (
    Zone("upper", 150.0, 166.0, 128.0, 34.0, 2.0, lateral=0.05),
    Zone("central", 104.0, 62.0, 66.0, 45.0, 8.0, lateral=0.08, accel=0.3,
         rate_after_mm_day=5.0),
    Zone("lateral", 218.0, 66.0, 56.0, 52.0, 7.0, lateral=-0.15),
    Zone("front", 150.0, 112.0, 40.0, 26.0, 17.0, accel=1.0, rate_after_mm_day=4.0),
    Zone("toe", 150.0, 12.0, 112.0, 12.0, 0.2),
)

#: The landslide body: centre, semi-axes (local m) and the relative width of its margin ramp.
BODY = (150.0, 92.0, 140.0, 98.0, 0.15)

#: Bounding box (local x0, x1, y0, y1) of the body: nothing moves outside it.
_BOX = (BODY[0] - BODY[2], BODY[0] + BODY[2], BODY[1] - BODY[3], BODY[1] + BODY[3])


def _rho(z: Zone, x, y):
    return np.sqrt(((x - z.cx) / z.ax) ** 2 + ((y - z.cy) / z.ay) ** 2)


def body_weight(x, y):
    """Weight of the landslide body: 1 inside, 0 outside, smooth margin (same shape as x)."""
    cx, cy, ax, ay, soft = BODY
    rho = np.sqrt(((np.asarray(x, float) - cx) / ax) ** 2 + ((np.asarray(y, float) - cy) / ay) ** 2)
    t = np.clip((1.0 - rho) / soft, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def zone_weights(x, y) -> np.ndarray:
    """Zone weights × body weight, shape (K, N): a partition of unity inside the body."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    w = np.empty((len(ZONES),) + x.shape)
    for k, z in enumerate(ZONES):
        r2 = np.minimum(((x - z.cx) / z.ax) ** 2 + ((y - z.cy) / z.ay) ** 2, 16.0)
        w[k] = np.exp(-(r2 * r2 * r2))                      # exp(−ρ⁶)
    return w / np.maximum(w.sum(axis=0), 1e-300) * body_weight(x, y)


def support_mask(x, y, margin_m: float = 2.0) -> np.ndarray:
    """True where the body weight may be non-zero within ``margin_m`` of (x, y)."""
    cx, cy, ax, ay, _ = BODY
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    return ((x - cx) / (ax + margin_m)) ** 2 + ((y - cy) / (ay + margin_m)) ** 2 < 1.0


def landslide_weight(x, y):
    """Body weight (0 outside the landslide), same shape as x."""
    return body_weight(x, y)


def zone_cumulative_m(zone: Zone, t_days, tc_days: float | None) -> np.ndarray:
    """Cumulative displacement of a zone core, metres, at ``t_days`` since t0.

    Before the collapse the velocity grows linearly from ``rate`` to ``rate·(1+accel)`` at the
    collapse; after it the velocity is ``rate_after`` (or the pre-collapse rate if None).
    Negative times give 0 (the field is zero at t0).
    """
    t = np.maximum(np.asarray(t_days, dtype=np.float64), 0.0)
    v0 = zone.rate_mm_day * 1e-3
    if tc_days is None or tc_days <= 0:
        return v0 * t
    acc = zone.accel / tc_days            # fraction per day
    tb = np.minimum(t, tc_days)
    before = v0 * (tb + 0.5 * acc * tb * tb)
    v_after = (zone.rate_after_mm_day * 1e-3 if zone.rate_after_mm_day is not None
               else v0 * (1.0 + zone.accel))
    return before + v_after * np.maximum(t - tc_days, 0.0)


def motion_basis(terrain, x0, y0):
    """The time-independent part of ``D`` at material points (x0, y0): see :func:`apply_basis`.

    Returns ``(n, sel, c, c_lat, cos β, sin β)``: the points inside the body's box, and per
    zone ``k`` the coefficients ``w_k/√(1 + lat_k²)`` and ``w_k·lat_k/√(1 + lat_k²)`` (K, M).
    """
    x0 = np.asarray(x0, dtype=np.float64).ravel()
    y0 = np.asarray(y0, dtype=np.float64).ravel()
    # only points inside the zones' bounding box can move
    sel = np.flatnonzero((x0 > _BOX[0]) & (x0 < _BOX[1]) & (y0 > _BOX[2]) & (y0 < _BOX[3]))
    if sel.size == 0:
        return x0.size, sel, None, None, None, None
    xs, ys = x0[sel], y0[sel]
    w = zone_weights(xs, ys)
    norm = np.array([1.0 / np.sqrt(1.0 + z.lateral ** 2) for z in ZONES])[:, None]
    lat = np.array([z.lateral for z in ZONES])[:, None]
    c = w * norm
    beta = np.radians(terrain.beta_deg(ys))
    return x0.size, sel, c, c * lat, np.cos(beta), np.sin(beta)


def apply_basis(basis, t_days: float, tc_days: float | None) -> np.ndarray:
    """``D`` (N, 3) at time ``t_days`` from :func:`motion_basis` (the zones' cumulative
    displacements ``a_k(t)`` are the only time-dependent factors)."""
    n, sel, c, c_lat, cb, sb = basis
    out = np.zeros((n, 3))
    if sel.size == 0:
        return out
    # Σ_k w_k a_k e_k with e_k = (lat_k, −cos β, −sin β) / √(1 + lat_k²): two sums suffice
    c_sum = np.zeros(sel.size)
    c_lt = np.zeros(sel.size)
    for k, z in enumerate(ZONES):
        a = float(zone_cumulative_m(z, t_days, tc_days))
        if a == 0.0:
            continue
        c_sum += c[k] * a
        c_lt += c_lat[k] * a
    out[sel, 0] = c_lt
    out[sel, 1] = -c_sum * cb
    out[sel, 2] = -c_sum * sb
    return out


def displacement_local(terrain, x0, y0, t_days: float, tc_days: float | None) -> np.ndarray:
    """``D(X0, t)`` in the local frame (N, 3), metres, for material points at (x0, y0).

    Parameters
    ----------
    terrain : Terrain
    x0, y0 : array_like (N,)
        Material (t0) local coordinates, metres.
    t_days : float
        Days since t0.
    tc_days : float or None
        Days from t0 to the collapse.
    """
    return apply_basis(motion_basis(terrain, x0, y0), t_days, tc_days)


def material_point(terrain, x, y, t_days: float, tc_days: float | None, iterations: int = 4):
    """Invert ``P = X0 + D(X0, t)`` in plan: the material (t0) plan position under P.

    Fixed-point iteration ``X0 ← P − D(X0)``; it contracts with factor ``|∇D| ≲ 0.03`` on this
    site, so 4 iterations leave an error below 1e-6 m.

    Returns
    -------
    x0, y0 : ndarray
    d : ndarray (N, 3)
        ``D(X0, t)`` at the solution.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    d = displacement_local(terrain, x, y, t_days, tc_days)
    for _ in range(iterations):
        x0 = x - d[:, 0]
        y0 = y - d[:, 1]
        d = displacement_local(terrain, x0, y0, t_days, tc_days)
    return x - d[:, 0], y - d[:, 1], d


def nominal_rates() -> dict:
    """Zone name → (rate before, velocity at the collapse, rate after), mm/day."""
    out = {}
    for z in ZONES:
        after = z.rate_after_mm_day if z.rate_after_mm_day is not None else z.rate_mm_day * (
            1 + z.accel)
        out[z.name] = (z.rate_mm_day, z.rate_mm_day * (1 + z.accel), after)
    return out

