"""Time series stage: cumulative 3D displacement of every Eulerian node (paper §2.2, §3.3, §4.1).

The pairs of a camera's selected photos give, for every node ``n`` and pair ``p = (i, j)``, a 3D
displacement ``d[p, n]`` (mm, east/north/up) between dates ``t_i < t_j`` with a 1σ ``σ[p, n]``.
The cumulative displacement ``x[t, n]`` (mm, ``x`` at the first date of the node's record ≡ 0) is
the weighted least-squares solution of

    x[j, n] − x[i, n] = d[p, n]     for every valid pair,

which covers the three pairing strategies at once: consecutive photos (a chain: ``x`` is the
running sum, the paper's accumulation), every photo against the reference photo (``x`` is the
pair itself), and a redundant network of each photo with its previous ``k`` (the small-baseline
idea of InSAR time series applied to DIC: noise does not random-walk, a bad pair is outvoted and a
gap is bridged by the longer pairs).

* **Weights.** Each node weighs each of its pairs by ``1 / σ[p, n]²``, the 1σ of that node in
  that pair: the correlation's σ rises where the node's patch changed between the two photos
  (vegetation, a snow patch, a shadow edge) and with it the error (on the bundled site the
  pair-node error grows 5× from the lowest to the highest σ ratio; correlation 0.73), so a bad
  pair of one node no longer counts like its good ones. The node's 1σ follows from its own
  normal matrix (nodes with the same valid pairs share the design, each has its own weights).
  ``weighting="pair"`` gives every node of a pair the pair's median σ instead (the pair's light
  and haze only), and scales a node's 1σ by the RMS ratio of its σ to the pairs'.
* **Gaps.** Where a node's valid pairs leave a date unconnected to the start of its record
  (NCC or percentile filters on a pair, a missing depth at the end point), the date's value is
  **interpolated** linearly in time between its neighbours (one added equation per unconnected
  group of dates, weighted like the node's median pair, so it fixes the free offset without
  moving what the data decide); the flag marks the date whose step was interpolated (the later
  dates of the group add measured steps to it) and σ grows accordingly. Dates at the end of a
  record with no data continue the velocity of its last two dates before them.
* **Transient changes.** A patch under snow, a fog patch, an obstruction or a light that no
  photo around had changes the node's appearance on that photo alone: every pair that touches
  the photo is off the same way (on the bundled site a 30 %-snow photo put two nodes 0.2 px off
  in all six of its pairs), so the network cannot outvote it. :func:`transient_changes` finds
  such (date, node) cells from the pairs' NCC — every pair touching the date correlates worse
  than the pairs that bridge it — and :func:`solve_network` (``transient``) leaves the node's
  pairs of that photo out: the date is interpolated like any other gap, and a record whose
  first dates are transient starts (0) on its first clear date (nothing is extrapolated
  before it).
* **Never interpolated.** A node that has no valid pair at all keeps NaN (its status — masked,
  θ, no depth — says why).
* **Surface epochs.** A node whose ground changed with a new surface epoch (a collapse) restarts
  at that date: ``restart[n]`` is the index of its first date in the new epoch, where its
  cumulative displacement is 0 again (re-referenced to the new surface), and no pair or
  interpolation crosses the restart.

* **A window.** :func:`solve_window` solves the last dates of a record with the earlier ones
  frozen (known values): a daily run's series then costs its window, not the record
  (``run.series_window``; the pipeline fixes each date by the solve in which it opened the
  window, so the result is the record's whatever the history of runs).

Units: mm, days; dates as float days (any origin). Arrays: ``[pair, node, component]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["NetworkSolution", "pairs_for", "solve_network", "solve_window", "transient_changes",
           "PAIRINGS",
           "WEIGHTINGS", "TRANSIENT_NCC_DROP", "TRANSIENT_LONGEST"]

#: Pairing strategies (see :func:`pairs_for`).
PAIRINGS = ("consecutive", "reference", "network")


def pairs_for(n_dates: int, pairing: str = "consecutive", k: int = 3,
              epoch_starts=()) -> list[tuple[int, int]]:
    """The pairs ``(i, j)``, ``i < j``, of ``n_dates`` selected photos for a pairing strategy.

    Parameters
    ----------
    n_dates : int
        Number of selected photos (dates), in time order.
    pairing : {"consecutive", "reference", "network"}
        ``consecutive``: each photo with the previous one (the paper). ``reference``: each
        photo with the reference photo of its surface epoch (its first photo). ``network``:
        each photo with its previous ``k``.
    k : int
        Redundancy of ``network`` (previous photos per photo).
    epoch_starts : iterable of int
        Indices of the first photo of each surface epoch after the first: ``reference`` pairs
        the photos of an epoch with that photo. The other strategies pair across epochs (the
        nodes whose ground changed are cut by :func:`solve_network`'s ``restart``).
    """
    if pairing not in PAIRINGS:
        raise ValueError(f"pairing must be one of {', '.join(PAIRINGS)}, got {pairing!r}")
    if n_dates < 0 or k < 1:
        raise ValueError("n_dates must be ≥ 0 and k ≥ 1")
    if pairing == "consecutive":
        return [(j - 1, j) for j in range(1, n_dates)]
    if pairing == "network":
        return [(i, j) for j in range(1, n_dates) for i in range(max(0, j - k), j)]
    starts = sorted({0, *[int(s) for s in epoch_starts if 0 < s < n_dates]})
    out = []
    for a, b in zip(starts, [*starts[1:], n_dates]):
        out += [(a, j) for j in range(a + 1, b)]
    if len(starts) > 1:
        # the epoch's reference photo is itself tied to the previous epoch's reference, so the
        # nodes whose ground did not change carry on through the epoch change
        out += [(starts[i - 1], starts[i]) for i in range(1, len(starts))]
    return sorted(out, key=lambda p: (p[1], p[0]))


@dataclass
class NetworkSolution:
    """Cumulative displacement of every node at every date.

    Attributes
    ----------
    disp_mm : ndarray (T, N, 3)
        Cumulative east, north, up displacement (mm) since the node's record start; NaN where
        the node has no record.
    sigma_mm : ndarray (T, N)
        1σ per component (mm).
    interpolated : ndarray (T, N) bool
        The value is interpolated in time (no valid pair connects it to the record).
    start : ndarray (T, N) bool
        The date is the start (0) of the node's record (the first date, or a restart).
    measured : ndarray (N,) bool
        The node has at least one valid pair.
    n_patterns : int
        Distinct sets of valid pairs (normal matrices solved).
    """

    disp_mm: np.ndarray
    sigma_mm: np.ndarray
    interpolated: np.ndarray
    start: np.ndarray
    measured: np.ndarray
    n_patterns: int

    def velocity_mm_d(self, t_days) -> np.ndarray:
        """(T, N) magnitude of the velocity over the period ending at each date (mm/day).

        NaN at a record's start (no period yet).
        """
        t = np.asarray(t_days, dtype=np.float64)
        v = np.full(self.sigma_mm.shape, np.nan)
        if len(t) > 1:
            step = np.diff(self.disp_mm, axis=0)
            dt = np.diff(t)[:, None]
            with np.errstate(invalid="ignore"):
                v[1:] = np.linalg.norm(step, axis=2) / dt
            v[self.start] = np.nan
        return v


#: Default NCC margin of :func:`transient_changes` (``run.transient_ncc_drop``; 0 = off).
TRANSIENT_NCC_DROP = 0.04
#: Longest run of consecutive photos :func:`transient_changes` tests as one change. 1: on the
#: bundled site and small seed 7 runs of 2 also fix a baseline in a two-day overcast spell
#: (seed 7's T05: RMSE 0.106 → 0.030 GSD), but on small seed 1 they flag two days after the
#: collapse whose interpolation is worse than their pairs (node error 0.065 → 0.092 px).
TRANSIENT_LONGEST = 1


def transient_changes(pairs, ncc, valid, n_dates: int, drop: float = TRANSIENT_NCC_DROP,
                      longest: int = TRANSIENT_LONGEST) -> np.ndarray:
    """(date, node) cells whose patch changed on that photo alone (snow, a fog patch…).

    A node is *transient* on date ``j`` when at least two of its valid pairs touch ``j``, one
    of them to a later photo, and even the best of them correlates worse, by more than
    ``drop``, than the median of the node's valid pairs that bridge ``j`` (both ends inside the
    span of the pairs touching ``j``, neither at ``j``). With ``longest`` > 1 a run of up to
    that many consecutive photos is tested the same way as one (the pairs inside the run are
    left out of both sides). The bridge is the yardstick because it
    saw the same ground under the light of the days around: a lasting change (the collapse, a
    new season) lowers both, and what is left is what that photo alone did to that patch. Only
    a redundant network has bridges: consecutive or reference pairs flag nothing. The newest
    photo is tested once a later one is paired with it (until then nothing would bridge it:
    its value would be extrapolated).

    Parameters
    ----------
    pairs : sequence of (i, j)
        Date indices of each pair, ``i < j``.
    ncc : array (P, N)
        The node's NCC in each pair.
    valid : array (P, N) bool
        The pair measured the node (status ``ok``).
    n_dates : int
    drop : float
        NCC margin; 0 or less flags nothing.
    longest : int
        Longest run of consecutive photos tested as one change (default
        :data:`TRANSIENT_LONGEST`).

    Returns
    -------
    ndarray (T, N) bool
    """
    if int(longest) < 1:
        raise ValueError(f"longest must be ≥ 1, got {longest}")
    c = np.asarray(ncc, dtype=np.float64)
    ok = np.asarray(valid, dtype=bool)
    if c.ndim != 2 or c.shape != ok.shape or c.shape[0] != len(pairs):
        raise ValueError(f"ncc and valid must have shape (P={len(pairs)}, N), got {c.shape} and "
                         f"{ok.shape}")
    out = np.zeros((int(n_dates), c.shape[1]), dtype=bool)
    if drop <= 0 or not len(pairs):
        return out
    c = np.where(ok & np.isfinite(c), c, np.nan)
    ij = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    for run in range(1, int(longest) + 1):
        for j in range(int(n_dates) - run + 1):
            e = j + run - 1                          # the run of photos j…e
            in_a = (ij[:, 0] >= j) & (ij[:, 0] <= e)
            in_b = (ij[:, 1] >= j) & (ij[:, 1] <= e)
            touch = in_a ^ in_b                      # pairs between the run and the rest
            if touch.sum() < 2 or not (in_a & (ij[:, 1] > e)).any():
                continue
            lo, hi = ij[touch].min(), ij[touch].max()
            bridge = ~in_a & ~in_b & (ij[:, 0] >= lo) & (ij[:, 1] <= hi)
            if not bridge.any():
                continue
            ct, cb = c[touch], c[bridge]
            later = np.isfinite(c[in_a & (ij[:, 1] > e)]).any(axis=0)
            use = (np.isfinite(ct).sum(axis=0) >= 2) & later & np.isfinite(cb).any(axis=0)
            if use.any():
                best = np.nanmax(ct[:, use], axis=0)
                low = best < np.nanmedian(cb[:, use], axis=0) - drop
                out[j:e + 1, np.flatnonzero(use)[low]] = True
    return out


def _components(n: int, edges) -> np.ndarray:
    """Connected-component label of each of ``n`` vertices (union–find): the least vertex of
    its component."""
    parent = list(range(n))
    for i, j in edges:
        # the roots (a root is the least vertex of its tree: unions hang the greater on it)
        while parent[i] != i:
            i = parent[i]
        while parent[j] != j:
            j = parent[j]
        if i != j:
            parent[max(i, j)] = min(i, j)
    out = []
    for a in range(n):
        while parent[a] != a:
            a = parent[a]
        out.append(a)
    return np.array(out)


def _median(values) -> float:
    """``np.median`` of a short 1-D array (the same number: the middle value, or the mean of
    the two middle ones), without its overhead; NaN-free input."""
    v = sorted(values.tolist())
    n = len(v)
    return v[n // 2] if n % 2 else (v[n // 2 - 1] + v[n // 2]) / 2.0


def _median_rows(a: np.ndarray) -> np.ndarray:
    """``np.median(a, axis=0)`` of a NaN-free 2-D array (the same numbers)."""
    s = np.sort(a, axis=0)
    n = s.shape[0]
    return s[n // 2] if n % 2 else (s[n // 2 - 1] + s[n // 2]) / 2.0


def _solve_segment(t, pairs, w, seg, valid_p, ij=None, n_known: int = 1):
    """Normal-equation solve of one segment of dates for one pattern of valid pairs.

    Returns ``(G, weights, kinds, interp_mask)``: the design over the segment's dates, so the
    caller solves ``G x = d`` with weights for the dates after the known ones. ``ij``: the
    pairs as a (P, 2) int array (made from ``pairs`` when not given). ``n_known``: the
    segment's first dates whose values are known — its anchor (1), or the frozen dates of a
    windowed solve: they are one group with the anchor (connected through their known values),
    and the pairs between two of them drop out.
    """
    lo, hi = seg
    m = hi - lo
    if ij is None:
        ij = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    inside = np.asarray(valid_p, bool) & (ij[:, 0] >= lo) & (ij[:, 1] < hi)
    if n_known > 1:
        inside &= ij[:, 1] >= lo + n_known
    inside = np.flatnonzero(inside)
    a_in, b_in = ij[inside, 0] - lo, ij[inside, 1] - lo
    edges = zip(a_in.tolist(), b_in.tolist())
    if n_known > 1:
        edges = [*((q, q + 1) for q in range(n_known - 1)), *edges]
    comp = _components(m, edges)
    free = comp != comp[0]
    # dates of a group of their own, without data (linked to the record by interpolation only)
    lonely = free.copy()
    lonely[a_in] = False
    lonely[b_in] = False
    # flagged: the first date of each free group — its step from the date before is the one
    # interpolated; the later dates of the group add measured steps to it
    interp = np.zeros(m, dtype=bool)
    w_c = float(_median(w[inside])) if inside.size else 1.0
    groups = sorted(set(comp[free].tolist()))
    n_rows = inside.size + len(groups)
    G = np.zeros((n_rows, m))
    rows = np.arange(inside.size)
    G[rows, b_in] = 1.0
    G[rows, a_in] = -1.0
    wts = np.empty(n_rows)
    wts[:inside.size] = w[inside]
    wts[inside.size:] = w_c
    kinds = np.full(n_rows, -1, dtype=np.int64)
    kinds[:inside.size] = inside
    # one interpolation equation per group of dates not connected to the anchor
    for r, a in enumerate(groups, inside.size):
        # a: the group's label, its first date (_components labels a group by its least date)
        interp[a] = True
        g = G[r]
        if a + 1 < m:                            # linear in time between a-1 and a+1
            span = t[lo + a + 1] - t[lo + a - 1]
            alpha = (t[lo + a] - t[lo + a - 1]) / span if span > 0 else 0.5
            g[a] = 1.0
            g[a - 1] = -(1.0 - alpha)
            g[a + 1] = -alpha
        else:
            # last date: continue the velocity of the two dates before the data-less ones that
            # end the segment (each of those is interpolated towards this date: a velocity
            # taken from them would be free, the normal matrix singular and the values noise)
            p = a - 1
            while p > 0 and lonely[p]:
                p -= 1
            g[a] = 1.0
            if p >= 1:
                dt_prev = t[lo + p] - t[lo + p - 1]
                r_ = (t[lo + a] - t[lo + p]) / dt_prev if dt_prev > 0 else 1.0
                g[p] = -(1.0 + r_)
                g[p - 1] = r_
            else:                                # nothing measured before it: hold
                g[p] = -1.0
    return G, wts, kinds, interp


def _first_clear(covered_n, lo: int, hi: int) -> int:
    """The first date of ``lo…hi−1`` not flagged in ``covered_n`` (``hi`` when all are)."""
    free = np.flatnonzero(~covered_n[lo:hi])
    return lo + int(free[0]) if free.size else hi


#: How :func:`solve_network` weighs a node's pairs (see the module text).
WEIGHTINGS = ("node", "pair")


def solve_network(t_days, pairs, disp_mm, sigma_mm, valid, restart=None,
                  weighting: str = "node", transient=None) -> NetworkSolution:
    """Cumulative displacement per node and date from pair displacements (see the module text).

    Parameters
    ----------
    t_days : array (T,)
        Dates of the selected photos, increasing (days, any origin).
    pairs : sequence of (i, j)
        Date indices of each pair, ``i < j``; ``P`` pairs.
    disp_mm : array (P, N, 3)
        Pair displacement of every node (mm, east/north/up); ignored where not ``valid``.
    sigma_mm : array (P, N)
        1σ per component of each pair displacement (mm).
    valid : array (P, N) bool
        The pair measured the node (status ``ok``).
    restart : array (N,) int, optional
        For each node, the index of the date where its record restarts at 0 (a new surface
        epoch changed its ground); 0 = no restart.
    weighting : {"node", "pair"}
        ``node``: each node weighs its pairs by its own ``1/σ[p, n]²``; ``pair``: by the pair's
        median σ (the same for every node).
    transient : array (T, N) bool, optional
        Dates on which a node's patch changed on that photo alone (:func:`transient_changes`):
        the node's pairs touching them are left out, the dates interpolated; a node's record
        (and a restarted one) begins on its first date that is not transient, NaN before it.

    Returns
    -------
    NetworkSolution
    """
    return _solve(t_days, pairs, disp_mm, sigma_mm, valid, restart, weighting, transient)


def solve_window(t_days, pairs, disp_mm, sigma_mm, valid, frozen_disp_mm, frozen_sigma_mm,
                 restart=None, weighting: str = "node", transient=None) -> NetworkSolution:
    """:func:`solve_network` of the last dates of a record, its earlier dates known (frozen).

    The dates ``0 … F−1`` (``F = len(frozen_disp_mm)``) keep the values given; the dates
    ``F … T−1`` (the window) are solved by the same weighted least squares with the frozen
    values as known: a pair with both ends frozen drops out, a pair from a frozen date into
    the window ties the window to that date's value (when the node has one there), and the
    interpolation and last-velocity equations of a gap may lean on frozen dates. A node whose
    record runs through the last frozen date continues it; one without a value there (first
    measured in the window, or restarted and not yet clear) starts at 0 on its first clear
    date of the window, like a record's start. The 1σ of a window date adds, to the window's
    own, the frozen dates' errors carried through the solve, taken as a cumulative record's
    (independent increments: ``cov(x_a, x_b) = min(σ_a², σ_b²)``): exact for a chain, about
    15 % above the whole record's σ for a regular ``k`` = 3 network (their values agree). ``F
    = 0`` is :func:`solve_network` exactly.

    Parameters
    ----------
    t_days, pairs, disp_mm, sigma_mm, valid, restart, weighting, transient
        As :func:`solve_network`, over all ``T`` dates (``transient`` judges the frozen dates'
        pairs too).
    frozen_disp_mm : array (F, N, 3)
        The frozen dates' cumulative displacement (mm; NaN where a node has no record).
    frozen_sigma_mm : array (F, N)
        Their 1σ (mm).

    Returns
    -------
    NetworkSolution
        Over all ``T`` dates; the frozen dates hold the values given (not flagged interpolated
        nor start: those flags are the frozen rows' own).
    """
    fd = np.asarray(frozen_disp_mm, dtype=np.float64)
    fs = np.asarray(frozen_sigma_mm, dtype=np.float64)
    n = np.asarray(disp_mm).shape[1] if np.ndim(disp_mm) == 3 else -1
    T = np.size(t_days)
    if fd.ndim != 3 or fd.shape[1:] != (n, 3) or fs.shape != fd.shape[:2]:
        raise ValueError(f"frozen_disp_mm must have shape (F, N={n}, 3) and frozen_sigma_mm "
                         f"(F, N), got {fd.shape} and {fs.shape}")
    if not fd.shape[0] < max(T, 1):
        raise ValueError(f"{fd.shape[0]} frozen dates leave no date of the {T} to solve")
    if fd.shape[0] == 0:
        return _solve(t_days, pairs, disp_mm, sigma_mm, valid, restart, weighting, transient)
    return _solve(t_days, pairs, disp_mm, sigma_mm, valid, restart, weighting, transient,
                  frozen=(fd, fs))


def _window_segments(fin, clear, cut: int, T: int) -> tuple:
    """A node's segments ``(lo, hi, n_known)`` in a windowed solve (see :func:`solve_window`).

    ``fin``: (F,) the node has a frozen value; ``clear``: (T,) not transient; ``cut``: its
    restart (0 = none). A segment that runs through the last frozen date continues from the
    run of frozen values that ends there (``n_known`` of them); another starts (0) on its first
    clear date in the window. Segments wholly frozen are left out."""
    F = fin.size
    run = F
    while run > 0 and fin[run - 1]:
        run -= 1                                 # the frozen values ending at F − 1 start here
    out = []
    for a, b in [(0, cut), (cut, T)] if cut else [(0, T)]:
        if b <= F:
            continue
        if a < F and fin[F - 1]:
            lo = max(run, a)
            out.append((lo, b, F - lo))
        else:
            out.append((_first_clear(~clear, max(a, F), b), b, 1))
    return tuple(out)


def _solve(t_days, pairs, disp_mm, sigma_mm, valid, restart, weighting, transient,
           frozen=None) -> NetworkSolution:
    """:func:`solve_network` (``frozen`` None) and :func:`solve_window` (``frozen`` = the
    frozen dates' (F, N, 3) values and (F, N) σ)."""
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be one of {', '.join(WEIGHTINGS)}, got {weighting!r}")
    t = np.asarray(t_days, dtype=np.float64)
    T = t.size
    pairs = [(int(i), int(j)) for i, j in pairs]
    d = np.asarray(disp_mm, dtype=np.float64)
    s = np.asarray(sigma_mm, dtype=np.float64)
    ok = np.asarray(valid, dtype=bool)
    P = len(pairs)
    if d.ndim != 3 or d.shape[0] != P or d.shape[2] != 3:
        raise ValueError(f"disp_mm must have shape (P={P}, N, 3), got {d.shape}")
    N = d.shape[1]
    if s.shape != (P, N) or ok.shape != (P, N):
        raise ValueError(f"sigma_mm and valid must have shape ({P}, {N})")
    if T and np.any(np.diff(t) <= 0):
        raise ValueError("t_days must be strictly increasing")
    for i, j in pairs:
        if not 0 <= i < j < T:
            raise ValueError(f"pair ({i}, {j}) is not a pair of dates 0…{T - 1} with i < j")
    restart = np.zeros(N, dtype=np.int64) if restart is None else np.asarray(restart, np.int64)
    if restart.shape != (N,) or np.any((restart < 0) | (restart >= max(T, 1))):
        raise ValueError("restart must be (N,) date indices")
    ok = ok & np.isfinite(d).all(axis=2) & np.isfinite(s) & (s > 0)
    covered = np.zeros((T, N), bool) if transient is None else np.asarray(transient, bool)
    if covered.shape != (T, N):
        raise ValueError(f"transient must have shape (T={T}, N={N}), got {covered.shape}")
    if P:
        ij = np.array(pairs, dtype=np.int64)
        ok = ok & ~covered[ij[:, 0]] & ~covered[ij[:, 1]]

    # a pair's weight: its median σ over its valid nodes
    sig_p = np.array([np.median(s[q, ok[q]]) if ok[q].any() else np.inf for q in range(P)])
    w = np.where(np.isfinite(sig_p), 1.0 / np.square(sig_p), 0.0)
    F = 0
    if frozen is not None:
        fd, fs = frozen
        F = fd.shape[0]
        fin = np.isfinite(fd).all(axis=2)                  # (F, N) a frozen value
        if P:
            # a pair with both ends frozen drops out; one from a frozen date counts for the
            # nodes that have a value there
            ok = ok & (ij[:, 1] >= F)[:, None]
            back = np.flatnonzero(ij[:, 0] < F)
            ok[back] &= fin[ij[back, 0]]
    if weighting == "node":
        # each node's own σ in each pair (zero where the node has no valid value)
        w_node = np.where(ok, 1.0 / np.square(np.where(ok, s, 1.0)), 0.0)
        node_scale = np.ones(N)
    else:
        w_node = np.broadcast_to(w[:, None], (P, N))
        ratio = np.where(ok, s / np.where(np.isfinite(sig_p), sig_p, 1.0)[:, None], np.nan)
        n_ok = ok.sum(axis=0)
        sq = np.where(ok, np.square(np.nan_to_num(ratio)), 0.0).sum(axis=0)
        node_scale = np.where(n_ok > 0, np.sqrt(sq / np.maximum(n_ok, 1)), 1.0)

    out = np.full((T, N, 3), np.nan)
    sig = np.full((T, N), np.nan)
    interp = np.zeros((T, N), dtype=bool)
    start = np.zeros((T, N), dtype=bool)
    measured = ok.any(axis=0) if P else np.zeros(N, bool)
    if F:
        out[:F], sig[:F] = fd, fs
        measured = measured | fin[F - 1]                   # a record that goes on

    # nodes with the same valid pairs, restart and segments share their normal matrix:
    # {(valid pairs, restart, ((lo, hi, known dates), …)): nodes}
    keys = {}
    # a node without restart: its valid pairs as they are and its first clear date, grouped
    # all at once (a loop over ~15 000 measured nodes at 18 MP cost ~0.5 s)
    ok_t = np.ascontiguousarray(ok.T)
    clear = ~covered
    first = np.where(clear.any(axis=0), clear.argmax(axis=0), T) if T else np.zeros(N, int)
    plain = np.flatnonzero(measured & (restart == 0))
    if plain.size:
        if F:
            # a record through the last frozen date goes on from its run of frozen values;
            # another starts on its first clear date of the window (_window_segments)
            run = np.where(~fin, np.arange(F)[:, None], -1).max(axis=0) + 1
            later = clear[F:]
            first_w = np.where(later.any(axis=0), later.argmax(axis=0) + F, T)
            seg_lo = np.where(fin[F - 1], run, first_w)
            seg_known = np.where(fin[F - 1], F - run, 1)
            tag = (seg_lo * (T + 1) + seg_known)[plain]
        else:
            tag = first[plain]
        key_rows = np.concatenate([np.packbits(ok_t[plain], axis=1),
                                   tag.astype(">i8").view(np.uint8).reshape(-1, 8)],
                                  axis=1)
        _, group_of = np.unique(key_rows, axis=0, return_inverse=True)
        group_of = group_of.reshape(-1)
        order = np.argsort(group_of, kind="stable")
        bounds = np.flatnonzero(np.diff(group_of[order])) + 1
        for members in np.split(plain[order], bounds):
            n = members[0]
            segs = ((int(seg_lo[n]), T, int(seg_known[n])),) if F else ((int(first[n]), T, 1),)
            keys[(ok_t[n].tobytes(), 0, segs)] = members
    for n in np.flatnonzero(measured & (restart != 0)):
        cut = int(restart[n])
        valid_n = ok[:, n].copy()
        for q, (i, j) in enumerate(pairs):
            if i < cut <= j:
                valid_n[q] = False
        if F:
            segs = _window_segments(fin[:, n], clear[:, n], cut, T)
        else:
            # a record begins on its first date that is not transient (also after a restart)
            segs = tuple((_first_clear(covered[:, n], a, b), b, 1)
                         for a, b in [(0, cut), (cut, T)])
        keys.setdefault((valid_n.tobytes(), cut, segs), []).append(n)
    ij = np.array(pairs, dtype=np.int64).reshape(-1, 2)
    for (vbytes, _cut, segs), nodes in keys.items():
        valid_p = np.frombuffer(vbytes, dtype=bool)
        nodes = np.asarray(nodes)
        for lo, hi, known in segs:
            if hi - lo < 1:
                continue
            if known == 1:
                start[lo, nodes] = True
                out[lo, nodes] = 0.0
                sig[lo, nodes] = 0.0
            if hi - lo == known:
                continue
            G, wts, kinds, seg_interp = _solve_segment(t, pairs, w, (lo, hi), valid_p, ij,
                                                       n_known=known)
            G_known = G[:, :known]
            G = G[:, known:]                          # the anchor (first date) is 0
            rhs = np.zeros((len(kinds), nodes.size, 3))
            wn = np.empty((len(kinds), nodes.size))   # weight of each row for each node
            data = kinds >= 0
            qs = kinds[data]                          # the data rows come first
            rhs[:qs.size] = d[qs[:, None], nodes[None, :]]
            wn[:qs.size] = w_node[qs[:, None], nodes[None, :]]
            if weighting == "node" and data.any():
                # the interpolation rows weigh like the node's median pair of the segment
                wn[~data] = _median_rows(wn[data])[None, :]
            elif not data.all():
                wn[~data] = wts[~data, None]
            if known > 1:
                # the frozen dates' values are known: their part of each row goes to the right
                rhs -= np.einsum("rk,knc->rnc", G_known, out[lo:lo + known][:, nodes])
            A = np.einsum("rk,rn,rl->nkl", G, wn, G)
            b = np.einsum("rk,rn,rnc->nkc", G, wn, rhs)
            try:
                cov = np.linalg.inv(A)
            except np.linalg.LinAlgError:
                cov = np.linalg.pinv(A)
            x = np.einsum("nkl,nlc->knc", cov, b)
            out[lo + known:hi, nodes] = x
            var = np.clip(np.diagonal(cov, axis1=1, axis2=2), 0, None)   # (n, k)
            if known > 1:
                # the frozen σ carried through: x = A⁻¹ Gᵀ W (d − G_known x_known)
                carry = -(cov @ np.einsum("rl,rn,rf->nlf", G, wn, G_known))
                # the frozen errors as a cumulative record's: independent increments, so
                # cov(x_a, x_b) = min(σ_a², σ_b²) (exact for a chain)
                v2 = np.square(sig[lo:lo + known][:, nodes])                 # (K, n)
                cov_f = np.minimum(v2[:, None, :], v2[None, :, :])           # (K, K, n)
                var = (var * np.square(node_scale[nodes])[:, None]
                       + np.einsum("nkf,fgn,nkg->nk", carry, cov_f, carry))
                sd = np.sqrt(var)
                sig[lo + known:hi, nodes] = sd.T
            else:
                sd = np.sqrt(var)
                sig[lo + 1:hi, nodes] = sd.T * node_scale[nodes][None, :]
            interp[lo + known:hi, nodes] = seg_interp[known:, None]
    return NetworkSolution(disp_mm=out, sigma_mm=sig, interpolated=interp, start=start,
                           measured=measured, n_patterns=len(keys))
