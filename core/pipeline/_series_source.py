"""A camera's series for the products, read once and only where they need it.

The products of a day need every node's displacement over the period, but the full series
(nodes × dates rows) only for the ROIs' nodes, the nodes near the RTS targets and the
node-series layer of ``diphorm export``. Read as rows from the store, the whole record costs
O(nodes × dates) Python objects each day (1.9 s at 18 MP and 4 dates, growing by the date).

:class:`SeriesSource` reads the record from the run's series cache (``cache/series/CAM.npz``,
what :func:`~diphorm.core.pipeline._run._write_series` kept after its commit) when that file is
of the store's series (same key in the store's meta), as dense arrays over (date, node); else
(a store without the cache, a PostGIS store on another machine, a run killed between the two
writes) from the store. A windowed series (``run.series_window``) keeps its last dates only in
the cache: the dates before them are read from the store, and for the period only the rows
that decide it (a few per node, chosen in SQL). Both give the same frames, row for row
(tested).
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

log = logging.getLogger("diphorm.run")

__all__ = ["SeriesSource"]

#: The value columns of the cache (``vals[..., k]``) and of a series frame.
_VALUES = ("de_mm", "dn_mm", "dz_mm", "mag_mm", "sigma_mm", "vel_mm_d")


class SeriesSource:
    """The series of one camera, for :func:`~diphorm.core.pipeline._export.export_site`."""

    def __init__(self, site, store, camera: str):
        import pandas as pd

        from ..store import _monitoring as ms

        self.store, self.camera = store, camera
        self._ms = ms
        self._arrays = _cache_arrays(site, store, camera)
        self._frame = None
        if self._arrays is None:
            self._frame = _store_frame(store, camera)
            times = self._frame["time_utc"].drop_duplicates().sort_values()
        else:
            # the dates as the store's text → the same dtype as the store's frame has
            self._times = pd.to_datetime(pd.Series(self._arrays["times"].astype(str)),
                                         utc=True).array
            self._utc = self._times.tz_convert("UTC").tz_localize(None).to_numpy()
            self._nodes = {}        # epoch → node table (theta, gsd) of the series' rows
            # a windowed series keeps its last dates only: the earlier ones (the head) are
            # read from the store where a product needs them
            self._head_before = (str(self._arrays["times"][0])
                                 if self._arrays["first"] > 0 else None)
            head = _head_dates(store, camera, self._head_before)
            times = pd.concat([pd.to_datetime(pd.Series(head, dtype=object), utc=True),
                               pd.Series(self._times)], ignore_index=True)
        #: the series' dates (UTC, tz-aware), in order
        self.times = list(times)

    @property
    def from_cache(self) -> bool:
        return self._arrays is not None

    @property
    def empty(self) -> bool:
        return len(self.times) == 0

    # ------------------------------------------------------------------ what the products ask
    def current_epochs(self) -> dict:
        """``{node_id: epoch}`` of each node's last series row (its current surface)."""
        if self._arrays is None:
            return self._ms.last_epoch_of_nodes(self.store, self.camera)
        a = self._arrays
        codes = a["flags"][-1, :, 0].astype(np.int64)
        vocab = a["epoch_vocab"]
        return {int(n): str(vocab[c]) for n, c in enumerate(codes.tolist())}

    def frame(self, node_ids=None, t_from=None, t_to=None):
        """The series rows (of ``node_ids`` only, when given; with ``t_from ≤ time ≤ t_to``
        when given) as the frame of :func:`_store_frame`, ordered by node and time."""
        if self._arrays is None:
            df = self._frame
            if node_ids is not None:
                df = df[df["node_id"].isin(np.asarray(node_ids, np.int64))]
            return _between(df, t_from, t_to).reset_index(drop=True)
        n_all = self._arrays["flags"].shape[1]
        nodes = np.arange(n_all) if node_ids is None else np.unique(
            np.asarray(node_ids, np.int64))
        nodes = nodes[(nodes >= 0) & (nodes < n_all)]
        ti = np.arange(len(self._times))      # the cached dates
        if t_from is not None:
            ti = ti[self._utc[ti] >= np.datetime64(_naive(t_from))]
        if t_to is not None:
            ti = ti[self._utc[ti] <= np.datetime64(_naive(t_to))]
        # node-major, date-minor: the store's ORDER BY node_id, time_utc
        tt, nn = np.meshgrid(ti, nodes, indexing="xy")
        tail = self._cells(tt.ravel(), nn.ravel())
        if self._head_before is None or (t_from is not None and
                                         _text(t_from) >= self._head_before):
            return tail
        head = _store_frame(self.store, self.camera, node_ids, before=self._head_before)
        return _joined(_between(head, t_from, t_to), tail)

    def period_rows(self, t_from, t_to):
        """The rows :func:`~diphorm.core.analysis.period_displacement` reads for the period
        ``(t_from, t_to]`` — its result on them equals its result on the whole series: per
        node the last usable row in the period and the last row in the period, per node and
        epoch its first row and its last usable row at or before ``t_from``, and its last row
        of the record."""
        if self._arrays is None:
            return self._frame
        from ..analysis._series import USABLE_STATUSES

        a = self._arrays
        T, N = a["flags"].shape[:2]
        if T == 0 or N == 0:
            return self._cells(np.zeros(0, np.int64), np.zeros(0, np.int64))
        status = a["flags"][:, :, 1].astype(np.int64)
        use_code = np.isin(np.arange(len(a["status_vocab"])),
                           [i for i, s in enumerate(a["status_vocab"].tolist())
                            if s in USABLE_STATUSES])
        usable = use_code[status] & np.isfinite(a["vals"][:, :, :3]).all(axis=2)
        t_lo, t_hi = np.datetime64(_naive(t_from)), np.datetime64(_naive(t_to))
        inside = ((self._utc > t_lo) & (self._utc <= t_hi))[:, None]
        before = (self._utc <= t_lo)[:, None]
        epoch = a["flags"][:, :, 0].astype(np.int64)
        pick = np.zeros((T, N), bool)
        _mark_last(pick, usable & inside)
        _mark_last(pick, np.broadcast_to(inside, (T, N)))
        pick[-1] = True                                      # every node has a row each date
        for e in np.unique(epoch):
            on = epoch == e
            _mark_first(pick, on)
            _mark_last(pick, on & usable & before)
        ti, ni = np.nonzero(pick.T)[::-1]                    # node-major order
        tail = self._cells(ti, ni)
        if self._head_before is None:
            return tail
        # the same rows among the head's dates (by SQL; a superset of those that decide:
        # period_displacement picks from it what it would pick from the whole record)
        head = _store_frame(self.store, self.camera,
                            keys=_head_keys(self.camera, self._head_before, _text(t_from),
                                            _text(t_to)))
        return _joined(head, tail)

    # ------------------------------------------------------------------ the frame of cells
    def _cells(self, ti, ni):
        """The frame of the cache's cells (date ``ti``, node ``ni``), in the given order."""
        import pandas as pd

        a = self._arrays
        ti, ni = np.asarray(ti, np.int64), np.asarray(ni, np.int64)
        vals = a["vals"][ti, ni]                      # (R, 6)
        flags = a["flags"][ti, ni].astype(np.int64)   # epoch, status, interpolated, restart
        epochs = np.asarray(a["epoch_vocab"]).astype(object)[flags[:, 0]] if len(ti) else \
            np.zeros(0, object)
        theta, gsd = np.full(len(ti), np.nan), np.full(len(ti), np.nan)
        for code in np.unique(flags[:, 0]):
            sel = flags[:, 0] == code
            ids, th, gs = self._node_columns(str(a["epoch_vocab"][code]))
            k = np.searchsorted(ids, ni[sel])
            k = np.minimum(k, max(ids.size - 1, 0))
            hit = (ids.size > 0) & (ids[k] == ni[sel]) if ids.size else np.zeros(sel.sum(), bool)
            theta[np.flatnonzero(sel)[hit]] = th[k[hit]]
            gsd[np.flatnonzero(sel)[hit]] = gs[k[hit]]
        data = {"node_id": ni.astype(np.int64), "camera": np.full(len(ti), self.camera, object),
                "time_utc": self._times.take(ti)}
        for k, name in enumerate(_VALUES):
            data[name] = vals[:, k].astype(np.float64)
        data["status"] = np.asarray(a["status_vocab"]).astype(object)[flags[:, 1]] if len(ti) \
            else np.zeros(0, object)
        data["interpolated"] = flags[:, 2].astype(bool)
        data["epoch"] = epochs
        data["theta_deg"], data["gsd_m"] = theta, gsd
        data["restart"] = flags[:, 3].astype(bool)
        return pd.DataFrame(data)

    def _node_columns(self, epoch: str):
        if epoch not in self._nodes:
            t = self._ms.node_table(self.store, self.camera, epoch)
            ids = t["node_id"].astype(np.int64)
            order = np.argsort(ids, kind="stable")
            self._nodes[epoch] = (ids[order], t["theta_deg"][order], t["gsd_m"][order])
        return self._nodes[epoch]


def _mark_last(pick, mask) -> None:
    """Mark, per node (column), the last date (row) where ``mask`` holds."""
    T = mask.shape[0]
    has = mask.any(axis=0)
    last = T - 1 - np.argmax(mask[::-1], axis=0)
    pick[last[has], np.flatnonzero(has)] = True


def _mark_first(pick, mask) -> None:
    has = mask.any(axis=0)
    pick[np.argmax(mask, axis=0)[has], np.flatnonzero(has)] = True


def _naive(t):
    """A UTC timestamp as a naive numpy datetime (what the cache's times compare with)."""
    import pandas as pd

    return pd.Timestamp(t).tz_convert("UTC").tz_localize(None).to_datetime64()


def _between(df, t_from, t_to):
    if t_from is not None:
        df = df[df["time_utc"] >= t_from]
    if t_to is not None:
        df = df[df["time_utc"] <= t_to]
    return df


def _store_frame(store, camera, node_ids=None, before=None, keys=None):
    """A camera's series (of ``node_ids`` only, before the time text ``before``, of the
    ``keys`` subquery's rows, when given) read from the store as a frame."""
    import pandas as pd

    from ..store import _monitoring as ms

    series = pd.DataFrame(ms.series_table(store, camera, node_ids=node_ids, before=before,
                                          keys=keys))
    series["time_utc"] = pd.to_datetime(series["time_utc"], utc=True)
    return series


def _joined(head, tail):
    """Rows of the head's dates and of the tail's (later) as one frame by node and time."""
    import pandas as pd

    if len(head) == 0 or len(tail) == 0:
        return (tail if len(head) == 0 else head).reset_index(drop=True)
    both = pd.concat([head, tail], ignore_index=True)
    return both.sort_values(["node_id", "time_utc"], kind="stable").reset_index(drop=True)


def _text(t) -> str:
    """A UTC time as the store's text (what its ``time_utc`` compares with)."""
    import pandas as pd

    return pd.Timestamp(t).tz_convert("UTC").strftime("%Y-%m-%dT%H:%M:%SZ")


def _head_keys(camera: str, before: str, t_from: str, t_to: str):
    """``(sql, params)``: the ``(node_id, t)`` of the rows before ``before`` that
    :meth:`SeriesSource.period_rows` takes (the same rules, in SQL)."""
    from ..analysis._series import USABLE_STATUSES

    usable = ("status IN (" + ", ".join(f"'{s}'" for s in USABLE_STATUSES) + ") AND de_mm IS "
              "NOT NULL AND dn_mm IS NOT NULL AND dz_mm IS NOT NULL")
    base = "FROM series WHERE camera = ? AND time_utc < ?"
    parts = [
        (f"SELECT node_id, MIN(time_utc) AS t {base} GROUP BY node_id, epoch", ()),
        (f"SELECT node_id, MAX(time_utc) AS t {base} AND time_utc <= ? AND {usable} "
         "GROUP BY node_id, epoch", (t_from,)),
        (f"SELECT node_id, MAX(time_utc) AS t {base} AND time_utc > ? AND time_utc <= ? AND "
         f"{usable} GROUP BY node_id", (t_from, t_to)),
        (f"SELECT node_id, MAX(time_utc) AS t {base} AND time_utc > ? AND time_utc <= ? "
         "GROUP BY node_id", (t_from, t_to)),
        (f"SELECT node_id, MAX(time_utc) AS t {base} GROUP BY node_id", ()),
    ]
    params = []
    for _, extra in parts:
        params += [camera, before, *extra]
    return " UNION ".join(sql for sql, _ in parts), params


def _head_dates(store, camera: str, before: str | None) -> list:
    """The store's dates of a camera before ``before`` (none when None), as text in order."""
    if before is None:
        return []
    if store.has_table("series_dates"):     # one index seek per date (series_time)
        rows = store.query("SELECT d.time_utc FROM series_dates d WHERE d.time_utc < ? AND "
                           "EXISTS (SELECT 1 FROM series s WHERE s.time_utc = d.time_utc AND "
                           "s.camera = ?) ORDER BY d.time_utc", (before, camera))
    else:
        rows = store.query("SELECT DISTINCT time_utc FROM series WHERE camera = ? AND "
                           "time_utc < ? ORDER BY time_utc", (camera, before))
    return [r[0] for r in rows]


def _cache_arrays(site, store, camera):
    """The run's series cache of ``camera`` when it is of the store's series, else None."""
    from ..store import _monitoring as ms
    from ._run import _cached_series

    key = store.meta(f"series:{camera}")
    path = Path(site.root) / "cache" / "series" / f"{camera}.npz"
    c = _cached_series(path, key)
    if c is None:
        return None
    # the series rows the store holds for this camera from the cache's first date on:
    # every node on every date
    n_rows = store.query("SELECT count(*) FROM series WHERE camera = ? AND time_utc >= ?",
                         (camera, str(c["times"][0]) if len(c["times"]) else ""))[0][0]
    if int(n_rows) != c["flags"].shape[0] * c["flags"].shape[1]:
        log.info("series cache of %s does not match the store (%d rows): read from the store",
                 camera, int(n_rows))
        return None
    _flag_collapses(c, ms.collapse_nodes(store, camera))
    return c


def _flag_collapses(c, collapses) -> None:
    """The store's rule applied to the cache's statuses: the nodes of a recorded collapse are
    ``collapse`` from its date on (:func:`~diphorm.core.store._monitoring.write_series` and
    ``write_collapse`` flag the rows after the cache was kept)."""
    if not collapses:
        return
    vocab = [str(v) for v in c["status_vocab"].tolist()]
    if "collapse" not in vocab:
        vocab.append("collapse")
        c["status_vocab"] = np.array(vocab)
    code = vocab.index("collapse")
    times = c["times"].astype(str)
    n = c["flags"].shape[1]
    for t_after, nodes in collapses:
        ids = np.array([int(i) for i in nodes if 0 <= int(i) < n], np.int64)
        rows = np.flatnonzero(times >= str(t_after))      # the text order the store compares
        if ids.size and rows.size:
            c["flags"][np.ix_(rows, ids, [1])] = code
