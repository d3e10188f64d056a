"""Piecewise-linear fit of a cumulative displacement curve with automatic breakpoints (Fig. 17).

The phases of a landslide show as straight stretches of its cumulative displacement; their
slopes are the phase velocities. For ``k = 1 … max_segments`` the best split of the samples
into ``k`` independently fitted lines is found exactly by dynamic programming (segment costs
from prefix sums); the split's breakpoints then start a continuous fit (a hinge regression
whose breakpoint times are refined by a bounded search), and the number of segments is the one
with the smallest Bayesian information criterion

    BIC = n ln(SSE / n) + 2k ln n     (intercept, k slopes, k − 1 breakpoint times).

Times in days (float), displacement in mm, velocities in mm/day.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["PiecewiseLinearFit", "fit_piecewise_linear"]


@dataclass
class PiecewiseLinearFit:
    """A continuous piecewise-linear fit.

    Attributes
    ----------
    breakpoints : ndarray
        Times of the breakpoints (days, same origin as the input), ascending; ``k − 1`` of them.
    velocities : ndarray
        Slope of each of the ``k`` segments, mm/day.
    velocity_sigma : ndarray
        1σ of each slope (mm/day): asymptotic least-squares covariance of the whole model,
        breakpoint times included.
    intercept : float
        Fitted value at ``t_start`` (mm).
    t_start, t_end : float
        Time span of the data (days).
    rmse_mm : float
        RMS residual.
    breakpoint_sigma : ndarray
        1σ of each breakpoint time (days), asymptotic.
    bic : dict
        BIC of every number of segments tried (``{k: bic}``).
    """

    breakpoints: np.ndarray
    velocities: np.ndarray
    velocity_sigma: np.ndarray
    intercept: float
    t_start: float
    t_end: float
    rmse_mm: float
    breakpoint_sigma: np.ndarray = field(default_factory=lambda: np.zeros(0))
    bic: dict = field(default_factory=dict)

    @property
    def n_segments(self) -> int:
        return int(self.velocities.size)

    def predict(self, t) -> np.ndarray:
        """Fitted displacement at times ``t`` (days)."""
        t = np.asarray(t, np.float64)
        X = _hinge_design(t, self.t_start, self.breakpoints)
        coef = np.concatenate([[self.intercept, self.velocities[0]], np.diff(self.velocities)])
        return X @ coef

    def segments(self) -> list[dict]:
        """One dict per phase: ``t_from, t_to`` (days), ``velocity_mm_d``, its 1σ."""
        edges = np.concatenate([[self.t_start], self.breakpoints, [self.t_end]])
        return [dict(t_from=float(a), t_to=float(b), velocity_mm_d=float(v),
                     velocity_sigma_mm_d=float(s))
                for a, b, v, s in zip(edges[:-1], edges[1:], self.velocities,
                                      self.velocity_sigma)]


#: Longer curves are averaged into this many time bins first (the segment costs are n × n).
MAX_SAMPLES = 1000


def _bin(t: np.ndarray, y: np.ndarray, nbins: int) -> tuple[np.ndarray, np.ndarray]:
    edges = np.linspace(t[0], t[-1], nbins + 1)
    k = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, nbins - 1)
    cnt = np.bincount(k, minlength=nbins)
    keep = cnt > 0
    tb = np.bincount(k, t, nbins)[keep] / cnt[keep]
    yb = np.bincount(k, y, nbins)[keep] / cnt[keep]
    return tb, yb


def _hinge_design(t, t0, bps) -> np.ndarray:
    cols = [np.ones_like(t), t - t0] + [np.maximum(t - b, 0.0) for b in bps]
    return np.column_stack(cols)


def _segment_costs(t, y, min_points: int) -> np.ndarray:
    """SSE of a straight line through samples i … j−1 for every 0 ≤ i < j ≤ n (inf if short)."""
    n = t.size
    P = [np.concatenate([[0.0], np.cumsum(a)]) for a in (np.ones(n), t, t * t, y, t * y, y * y)]
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    S0, St, Stt, Sy, Sty, Syy = (p[j] - p[i] for p in P)
    with np.errstate(divide="ignore", invalid="ignore"):
        vt = Stt - St * St / S0
        cov = Sty - St * Sy / S0
        sse = (Syy - Sy * Sy / S0) - np.where(vt > 0, cov * cov / vt, 0.0)
    sse = np.where((j - i) >= min_points, np.maximum(sse, 0.0), np.inf)
    return sse


def _best_splits(C: np.ndarray, kmax: int) -> dict:
    """Exact optimal partitions of 0…n into k segments → ``{k: (sse, [split indices])}``."""
    n = C.shape[0] - 1
    F = C[0].copy()                  # F[j]: best cost of samples 0 … j−1 in k segments
    back = []
    out = {1: (F[n], [])}
    for k in range(2, kmax + 1):
        tot = F[:, None] + C         # split at i: F[i] + C[i, j]
        arg = np.argmin(tot, axis=0)
        F = tot[arg, np.arange(n + 1)]
        back.append(arg)
        if not np.isfinite(F[n]):
            break
        splits, j = [], n
        for a in reversed(back):
            j = int(a[j])
            splits.append(j)
        out[k] = (F[n], sorted(splits))
    return out


def _continuous_sse(t, y, bps):
    X = _hinge_design(t, t[0], bps)
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    return float(r @ r), coef, X


def _refine(t, y, bps: list, min_gap: float) -> list:
    """Move each breakpoint (coordinate-wise, a few sweeps) to minimise the continuous SSE."""
    from scipy.optimize import minimize_scalar

    bps = list(bps)
    for _ in range(3):
        for m in range(len(bps)):
            lo = (bps[m - 1] if m > 0 else t[0]) + min_gap
            hi = (bps[m + 1] if m + 1 < len(bps) else t[-1]) - min_gap
            if not hi > lo:
                continue

            def cost(b, m=m):
                trial = bps[:m] + [b] + bps[m + 1:]
                return _continuous_sse(t, y, trial)[0]

            # a coarse scan first (the SSE is not convex in b), then a bounded local search
            grid = np.linspace(lo, hi, 25)
            b0 = grid[int(np.argmin([cost(b) for b in grid]))]
            step = (hi - lo) / 24
            res = minimize_scalar(cost, bounds=(max(lo, b0 - step), min(hi, b0 + step)),
                                  method="bounded", options={"xatol": 1e-3})
            bps[m] = float(res.x) if res.fun <= cost(b0) else float(b0)
    return bps


def fit_piecewise_linear(t_days, disp_mm, max_segments: int = 5, min_segment_days: float = 3.0,
                         min_points: int = 4) -> PiecewiseLinearFit:
    """Fit a continuous piecewise-linear curve with the number of segments chosen by BIC.

    Parameters
    ----------
    t_days : (n,) float
        Sample times, days (any origin; need not be regular).
    disp_mm : (n,) float
        Cumulative displacement, mm. NaN samples are dropped.
    max_segments : int
        Largest number of phases tried.
    min_segment_days : float
        Shortest phase, days.
    min_points : int
        Fewest samples in a phase.

    Returns
    -------
    PiecewiseLinearFit
    """
    t = np.asarray(t_days, np.float64)
    y = np.asarray(disp_mm, np.float64)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError(f"t_days {t.shape} and disp_mm {y.shape} must be equal 1-D arrays")
    ok = np.isfinite(t) & np.isfinite(y)
    t, y = t[ok], y[ok]
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    if t.size > MAX_SAMPLES:
        t, y = _bin(t, y, MAX_SAMPLES)
    n = t.size
    if n < max(3, min_points):
        raise ValueError(f"a piecewise-linear fit needs at least {max(3, min_points)} samples, "
                         f"got {n}")
    kmax = max(1, min(int(max_segments), n // max(2, min_points)))
    C = _segment_costs(t - t[0], y, max(2, min_points))
    splits = _best_splits(C, kmax)
    best = None
    bic = {}
    for k, (_, idx) in splits.items():
        bps = [0.5 * (t[i - 1] + t[i]) for i in idx]
        if k > 1:
            bps = _refine(t, y, bps, min_segment_days)
            if np.any(np.diff(np.concatenate([[t[0]], bps, [t[-1]]])) < min_segment_days - 1e-9):
                continue
        sse, coef, X = _continuous_sse(t, y, bps)
        b = n * math.log(max(sse, 1e-12 * n) / n) + 2 * k * math.log(n)
        bic[k] = b
        if best is None or b < best[0]:
            best = (b, bps, sse, coef, X)
    _, bps, sse, coef, X = best
    k = len(bps) + 1
    dof = max(1, n - (2 * k))
    s2 = sse / dof
    # asymptotic covariance of the non-linear model: the Jacobian includes the breakpoint
    # times (d/dβ_j of c_j·max(t − β_j, 0) is −c_j where t > β_j), so the slopes' 1σ carry
    # the uncertainty of where the phases change
    J = np.column_stack([X] + [-coef[2 + j] * (t > b) for j, b in enumerate(bps)])
    cov = s2 * np.linalg.pinv(J.T @ J)
    # slope of segment j = coef[1] + … + coef[1 + j]
    A = np.tril(np.ones((k, k)))
    vel = A @ coef[1:k + 1]
    vcov = A @ cov[1:k + 1, 1:k + 1] @ A.T
    bsig = np.sqrt(np.clip(np.diag(cov)[k + 1:], 0, None))
    return PiecewiseLinearFit(
        breakpoints=np.asarray(bps, np.float64), velocities=vel,
        velocity_sigma=np.sqrt(np.clip(np.diag(vcov), 0, None)), intercept=float(coef[0]),
        t_start=float(t[0]), t_end=float(t[-1]), rmse_mm=math.sqrt(sse / n),
        breakpoint_sigma=bsig, bic=bic)
