"""Early warning per ROI: velocity and acceleration thresholds and Fukuzono's inverse-velocity
forecast of the time of failure (the paper's future work, §5).

Velocities come from straight-line fits of the cumulative displacement in consecutive,
non-overlapping windows of ``velocity_window_days`` (so their errors are independent), each
with its standard error. The current velocity is the last window's; the acceleration is the
slope of the velocities of the last ``trend_days``. The warning level is the highest level
whose threshold the velocity or the acceleration reaches.

Fukuzono (1985): before a slope fails, ``1/v`` falls linearly with time (``α = 2`` of
Voight's law) and reaches zero at the time of failure ``t_f``. The law is fitted on the
cumulative displacement of the last ``window_days`` in its integrated form (see
:func:`fukuzono_forecast`), which avoids the bias of inverting noisy velocities; the 95 %
interval of ``t_f`` is the profile-likelihood one. Times are in days,
displacement in mm, velocities in mm/day, accelerations in mm/day².
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = [
    "LEVELS",
    "FailureForecast",
    "alert_reason",
    "WarningThresholds",
    "evaluate_roi_warning",
    "fukuzono_forecast",
    "velocity_series",
    "warning_level",
]

#: Warning levels, lowest first.
LEVELS = ("normal", "attention", "alert", "alarm")
_Z95 = 1.959963984540054


@dataclass(frozen=True)
class WarningThresholds:
    """Thresholds of one ROI (or the site's default), each level's lowest value.

    Attributes
    ----------
    velocity_mm_d : dict
        Level → velocity (mm/day) from which it applies, e.g. ``{"attention": 2, "alert": 5,
        "alarm": 15}``; levels not named do not apply.
    acceleration_mm_d2 : dict
        Level → acceleration (mm/day²).
    velocity_window_days : float
        Length of each velocity window.
    trend_days : float
        Span of the velocities whose slope is the acceleration.
    forecast_window_days : float
        Span of the inverse velocities of the failure forecast.
    """

    velocity_mm_d: dict = field(default_factory=lambda: {"attention": 2.0, "alert": 5.0,
                                                         "alarm": 15.0})
    acceleration_mm_d2: dict = field(default_factory=lambda: {"attention": 0.2, "alert": 0.5,
                                                              "alarm": 2.0})
    velocity_window_days: float = 2.0
    trend_days: float = 7.0
    forecast_window_days: float = 10.0

    def __post_init__(self):
        for name, table in (("velocity_mm_d", self.velocity_mm_d),
                            ("acceleration_mm_d2", self.acceleration_mm_d2)):
            for level, v in table.items():
                if level not in LEVELS[1:]:
                    raise ValueError(f"{name}: unknown level {level!r}; use "
                                     f"{', '.join(LEVELS[1:])}")
                if not (isinstance(v, (int, float)) and v > 0):
                    raise ValueError(f"{name}.{level} must be a number > 0, got {v!r}")
            vals = [table[lv] for lv in LEVELS[1:] if lv in table]
            if vals != sorted(vals):
                raise ValueError(f"{name}: thresholds must grow with the level, got {table}")
        for name in ("velocity_window_days", "trend_days", "forecast_window_days"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")


def velocity_series(t_days, disp_mm, window_days: float = 1.0, min_points: int = 3):
    """Velocities of consecutive windows ending at the last sample.

    Returns
    -------
    (t_mid, v, sigma_v) : ndarrays
        Window mid-times (days), fitted slopes (mm/day) and their standard errors, oldest
        first; windows with fewer than ``min_points`` samples are skipped.
    """
    t = np.asarray(t_days, np.float64)
    y = np.asarray(disp_mm, np.float64)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    out = []
    if t.size < min_points:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    end = t[-1]
    k = 0
    while end - k * window_days > t[0]:
        hi = end - k * window_days
        lo = hi - window_days
        m = (t > lo) & (t <= hi) if k else (t > lo) & (t <= hi + 1e-12)
        k += 1
        if m.sum() < min_points:
            continue
        tt, yy = t[m], y[m]
        tc = tt - tt.mean()
        sxx = float(tc @ tc)
        if sxx <= 0:
            continue
        b = float(tc @ (yy - yy.mean())) / sxx
        res = yy - yy.mean() - b * tc
        dof = tt.size - 2
        s2 = float(res @ res) / dof if dof > 0 else np.nan
        out.append((0.5 * (lo + hi), b, math.sqrt(s2 / sxx) if np.isfinite(s2) else np.nan))
    out.reverse()
    if not out:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    a = np.asarray(out)
    return a[:, 0], a[:, 1], a[:, 2]


def _acceleration(tm, v, sv, trend_days: float) -> tuple[float, float]:
    """Slope (mm/day²) and 1σ of the velocities of the last ``trend_days`` (weighted by their
    errors, scaled by the scatter when larger); NaN with fewer than 3 velocities."""
    if tm.size == 0:
        return float("nan"), float("nan")
    m = (tm >= tm[-1] - trend_days) & np.isfinite(sv) & (sv > 0)
    if m.sum() < 3:
        return float("nan"), float("nan")
    t, y, w = tm[m], v[m], 1.0 / sv[m] ** 2
    X = np.column_stack([np.ones_like(t), t - t.mean()])
    A = X.T @ (X * w[:, None])
    coef = np.linalg.solve(A, X.T @ (w * y))
    r = y - X @ coef
    chi2 = float((w * r * r).sum() / max(1, t.size - 2))
    cov = np.linalg.inv(A) * max(1.0, chi2)
    return float(coef[1]), float(math.sqrt(cov[1, 1]))


def _level(value: float, table: dict) -> str:
    level = LEVELS[0]
    if value is None or not np.isfinite(value):
        return level
    for lv in LEVELS[1:]:
        if lv in table and value >= table[lv]:
            level = lv
    return level


def warning_level(velocity_mm_d: float, acceleration_mm_d2: float,
                  thresholds: WarningThresholds) -> str:
    """The highest level reached by the velocity or the acceleration."""
    a = _level(velocity_mm_d, thresholds.velocity_mm_d)
    b = _level(acceleration_mm_d2, thresholds.acceleration_mm_d2)
    return LEVELS[max(LEVELS.index(a), LEVELS.index(b))]


def alert_reason(alert: dict) -> str:
    """Why an alert has its level, in a short line: the threshold its velocity or its
    (significant, > 2σ) acceleration reached, or the collapse it reports.

    ``alert``: a dict of :func:`evaluate_roi_warning` (with its ``thresholds``) or a collapse
    alert (``kind = "collapse"`` and its ``collapse`` event dict).
    """
    if alert.get("kind") == "collapse" or alert.get("collapse"):
        c = alert.get("collapse") or {}
        w = c.get("world") or {}
        area = f"{w['area_m2']:.0f} m²" if w.get("area_m2") else f"{c.get('area_px', '?')} px"
        return (f"collapse {area}, {str(c.get('time_before_utc', '?'))[:10]} → "
                f"{str(c.get('time_after_utc', '?'))[:10]}, {alert.get('nodes', 0)} nodes: "
                "new scan needed")
    level = alert.get("level", "normal")
    th = alert.get("thresholds") or {}
    parts = []
    for key, value, unit, sigma in (
            ("velocity_mm_d", alert.get("velocity_mm_d"), "mm/day", None),
            ("acceleration_mm_d2", alert.get("acceleration_mm_d2"), "mm/day²",
             alert.get("acceleration_sigma_mm_d2"))):
        if value is None:
            continue
        table = th.get(key) or {}
        if key == "acceleration_mm_d2" and sigma is not None and not value > 2 * sigma:
            continue                     # not significant: it does not raise the level
        reached = [lv for lv in LEVELS[1:] if lv in table and value >= table[lv]]
        if reached:
            name = "velocity" if key == "velocity_mm_d" else "acceleration"
            parts.append(f"{name} {value:.2f} {unit} ≥ {table[reached[-1]]:g} "
                         f"({reached[-1]})")
    if not parts:
        v = alert.get("velocity_mm_d")
        return "below every threshold" + (f" (velocity {v:.2f} mm/day)" if v is not None
                                          else "")
    return "; ".join(parts) if level != "normal" else "; ".join(parts) + " (normal)"


@dataclass
class FailureForecast:
    """Fukuzono's forecast of the time of failure.

    Attributes
    ----------
    t_failure_days : float
        Forecast time of failure (days, the input's origin).
    ci95_days : (float, float)
        Its 95 % interval (Fieller); ``sigma_days`` is a quarter of its width.
    window_days : (float, float)
        First and last time of the data used.
    n_points : int
        Samples in the fit.
    slope, intercept : float
        The inverse-velocity line ``1/v = intercept + slope · t`` (day/mm per day, day/mm).
    rmse_mm : float
        RMS residual of the displacement fit.
    """

    t_failure_days: float
    ci95_days: tuple
    sigma_days: float
    window_days: tuple
    n_points: int
    slope: float
    intercept: float
    rmse_mm: float
    method: str = ("Fukuzono inverse velocity (alpha = 2) fitted on the cumulative "
                   "displacement; 95 % profile-likelihood interval")

    def to_dict(self) -> dict:
        return asdict(self)


def _log_model_sse(t: np.ndarray, y: np.ndarray, tf: float):
    """SSE and (c, k) of ``y = c − k ln(tf − t)`` (linear in c, k for a given tf)."""
    X = np.column_stack([np.ones_like(t), -np.log(tf - t)])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    return float(r @ r), coef


def fukuzono_forecast(t_days, disp_mm, window_days: float = 10.0, min_points: int = 8,
                      horizon_factor: float = 20.0) -> FailureForecast | None:
    """Fukuzono's forecast of the time of failure from the last ``window_days``, or None.

    Fukuzono's law ``1/v = A (t_f − t)`` integrates to ``x = c − ln(t_f − t) / A``: the
    cumulative displacement itself is fitted (its noise is independent from date to date,
    unlike that of differentiated velocities, whose inverse is biased), ``t_f`` by a search
    over times after the last sample and ``c, 1/A`` by linear least squares for each. The
    95 % interval of ``t_f`` is the profile-likelihood one: the ``t_f`` whose SSE exceeds the
    minimum by at most ``s² · χ²₁(0.95)``. None when the motion is not accelerating
    (``A ≤ 0``), when a constant acceleration (a parabola) fits the window better than the law
    (the motion accelerates, but not towards a failure), when the interval is unbounded
    within ``horizon_factor × window_days`` after the last sample (a constant velocity fits
    as well: the failure cannot be placed), or with fewer than ``min_points`` samples.
    """
    t = np.asarray(t_days, np.float64)
    y = np.asarray(disp_mm, np.float64)
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    if t.size == 0:
        return None
    sel = t >= t.max() - window_days
    t, y = t[sel], y[sel]
    if t.size < max(4, min_points):
        return None
    # imported only when there is something to fit (scipy.optimize costs ~0.5 s to import:
    # a daily run's early warning would pay it for every curve too short for a forecast)
    from scipy.optimize import minimize_scalar

    t_last = float(t.max())
    span = max(float(t_last - t.min()), 1e-6)
    # candidate failure times from just after the last sample to the horizon, log-spaced
    gaps = np.geomspace(span * 1e-3, horizon_factor * max(window_days, span), 400)
    sse = np.array([_log_model_sse(t, y, t_last + g)[0] for g in gaps])
    i = int(np.argmin(sse))
    lo_g, hi_g = gaps[max(0, i - 1)], gaps[min(gaps.size - 1, i + 1)]
    res = minimize_scalar(lambda g: _log_model_sse(t, y, t_last + g)[0],
                          bounds=(lo_g, hi_g), method="bounded", options={"xatol": 1e-6})
    g_best = float(res.x) if res.fun <= sse[i] else float(gaps[i])
    sse_min, (c, k) = _log_model_sse(t, y, t_last + g_best)
    if not k > 0:
        return None
    # the law must explain the curve better than a constant acceleration (a parabola, as many
    # parameters): otherwise the motion accelerates but not towards a failure
    quad = np.polyfit(t - t_last, y, 2, full=True)[1]
    if quad.size and sse_min > float(quad[0]):
        return None
    dof = t.size - 3
    s2 = sse_min / dof
    limit = sse_min + s2 * _Z95 ** 2             # χ²₁(0.95) = 1.96²
    inside = sse <= limit
    if inside[-1]:                               # the interval reaches the horizon
        return None

    def edge(a: float, b: float) -> float:
        # bisection on the profile SSE between a gap inside (a) and one outside (b)
        for _ in range(60):
            m = 0.5 * (a + b)
            if _log_model_sse(t, y, t_last + m)[0] <= limit:
                a = m
            else:
                b = m
        return 0.5 * (a + b)

    idx = np.flatnonzero(inside)
    j0, j1 = int(idx.min()), int(idx.max())
    g_lo = edge(gaps[j0], gaps[j0 - 1]) if j0 > 0 else 0.0
    g_hi = edge(gaps[j1], gaps[j1 + 1])
    tf = t_last + g_best
    lo, hi = t_last + g_lo, t_last + g_hi
    # the inverse-velocity line of the fit: 1/v = A (t_f − t), A = 1/k
    A = 1.0 / k
    return FailureForecast(t_failure_days=tf, ci95_days=(lo, hi), sigma_days=(hi - lo) / 4.0,
                           window_days=(float(t.min()), t_last), n_points=int(t.size),
                           slope=-A, intercept=A * tf, rmse_mm=math.sqrt(sse_min / t.size))


def evaluate_roi_warning(roi: str, times_utc, disp_mm, thresholds: WarningThresholds,
                         previous_level: str = "normal", site: str | None = None) -> dict:
    """The warning state of one ROI at its last date → an alert dict (JSON-able).

    Parameters
    ----------
    roi : str
        ROI name.
    times_utc : sequence of aware datetimes
        Dates of the cumulative curve (:func:`~diphorm.core.analysis.roi_curve`).
    disp_mm : sequence of float
        Cumulative displacement (mm), e.g. the curve's ``disp_mm``.
    thresholds : WarningThresholds
    previous_level : str
        The level recorded before (the hook is called when it changes).

    Returns
    -------
    dict
        ``site, roi, time_utc, level, previous_level, changed, velocity_mm_d,
        velocity_sigma_mm_d, acceleration_mm_d2, acceleration_sigma_mm_d2, thresholds,
        forecast``; the acceleration raises the level only when it exceeds 2σ (forecast: None, or
        ``t_failure_utc``, ``ci95_utc``, ``sigma_days``, ``window_utc``, ``n_points``,
        ``method``).
    """
    import pandas as pd

    if previous_level not in LEVELS:
        raise ValueError(f"previous_level must be one of {', '.join(LEVELS)}")
    ts = pd.to_datetime(pd.Series(list(times_utc)), utc=True)
    if len(ts) == 0:
        raise ValueError(f"ROI {roi!r}: no dates")
    t0 = ts.min()
    t = ((ts - t0).dt.total_seconds() / 86400.0).to_numpy()
    y = np.asarray(disp_mm, np.float64)
    tm, v, sv = velocity_series(t, y, thresholds.velocity_window_days)
    vel = float(v[-1]) if v.size else float("nan")
    vsig = float(sv[-1]) if sv.size else float("nan")
    acc, acc_sig = _acceleration(tm, v, sv, thresholds.trend_days)
    # an acceleration counts only when it is significant (> 2σ): noise in short velocity
    # windows must not raise the level
    acc_for_level = acc if np.isfinite(acc) and acc > 2 * acc_sig else float("nan")
    level = warning_level(vel, acc_for_level, thresholds)
    fc = fukuzono_forecast(t, y, thresholds.forecast_window_days)

    def at(d):
        return (t0 + pd.Timedelta(days=float(d))).strftime("%Y-%m-%dT%H:%M:%SZ")

    forecast = None
    if fc is not None and acc > 0:
        forecast = {"t_failure_utc": at(fc.t_failure_days),
                    "ci95_utc": [at(fc.ci95_days[0]), at(fc.ci95_days[1])],
                    "sigma_days": fc.sigma_days,
                    "window_utc": [at(fc.window_days[0]), at(fc.window_days[1])],
                    "n_points": fc.n_points, "method": fc.method}

    def clean(x):
        return None if x is None or not np.isfinite(x) else round(float(x), 6)

    return {
        "type": "diphorm-alert/1", "site": site, "roi": str(roi),
        "time_utc": ts.max().strftime("%Y-%m-%dT%H:%M:%SZ"),
        "level": level, "previous_level": previous_level, "changed": level != previous_level,
        "velocity_mm_d": clean(vel), "velocity_sigma_mm_d": clean(vsig),
        "acceleration_mm_d2": clean(acc), "acceleration_sigma_mm_d2": clean(acc_sig),
        "thresholds": {"velocity_mm_d": dict(thresholds.velocity_mm_d),
                       "acceleration_mm_d2": dict(thresholds.acceleration_mm_d2)},
        "forecast": forecast,
    }
