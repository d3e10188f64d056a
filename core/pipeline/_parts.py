"""The parts of a camera's products, in this process and in one helper process.

:func:`~diphorm.core.pipeline.export_site` makes each product of parts (a raster, a layer, a
figure, the report). The parts that need only plain inputs — frames, arrays, paths — and
write their own files go to a :class:`PartRunner`. With ``processes=2`` it runs them in one
helper process, spawned when the runner opens so that its imports (matplotlib, GDAL, pandas:
2–3 s) overlap the reading of the series here, while this process goes on with the parts that
read the store or hold the whole series. The helper takes the parts that draw with matplotlib
first; when this process has nothing else to do it takes back the parts the helper has not
started (the two end together), except those that draw when this process has not imported
matplotlib (the helper has: a second import costs more than the figure). A part may wait
for others and take their results (the report, the figures). With ``processes=1`` (QGIS: its
executable cannot start a Python process) a part runs at once, here, as a plain call.

Spawned, not forked: this process holds an open SQLite connection, GDAL's caches and the
threads of the run's pool; a fork copies them in whatever state a thread left them, a
spawned interpreter starts clean (as the run's own pool, :mod:`._executor`). The helper ends
when this process is gone.

Failures. A part that raised raises its error again here, from :meth:`PartRunner.finish`,
with the part's name in its ``product`` attribute (the run's warning names it); the other
parts are finished first. A helper that died has its parts run again here (once, as the run's
units). Every part writes its files under a temporary name renamed when complete, so a
process killed mid-way leaves no file that looks complete, and the caller marks the products
written only after :meth:`PartRunner.finish` returned.
"""

from __future__ import annotations

import collections
import concurrent.futures as cf
import logging
import sys
import threading
import time
from dataclasses import dataclass, field

__all__ = ["PartRunner"]

log = logging.getLogger("diphorm.run")


def _orphaned() -> None:
    """In the helper (a thread): end it at once when its parent process is gone (killed: the
    pool's pipes stay open in the helper itself, which would wait for a part for ever). A
    part cut short leaves only its temporary file, which the next run removes."""
    import multiprocessing as mp
    import os
    from multiprocessing.connection import wait

    parent = mp.parent_process()
    if parent is not None:
        wait([parent.sentinel])
        os._exit(1)


def _start_helper() -> None:
    """The helper's start (the pool's initializer): the watch on its parent, and the imports
    its parts draw and write with, once."""
    threading.Thread(target=_orphaned, name="diphorm-parent-watch", daemon=True).start()
    import geopandas  # noqa: F401
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401
    import rasterio  # noqa: F401
    import scipy.interpolate  # noqa: F401
    import scipy.spatial  # noqa: F401

    from .. import products  # noqa: F401


def _timed(fn, args, kwargs):
    """``(fn(*args, **kwargs), seconds, CPU seconds)``: what a part returns from the helper."""
    t, c = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t, time.process_time() - c


@dataclass(eq=False)
class Part:
    """One part: ``fn(*args, **kwargs)``; ``result`` once done (a dict of product paths by
    convention), ``error`` if it raised; ``where`` it ran and in how many ``seconds``."""

    name: str
    fn: object
    args: tuple
    kwargs: dict
    figure: bool = False
    after: tuple = ()             # parts whose results it takes as ``inputs``
    where: str = ""
    seconds: float = 0.0
    cpu_s: float = 0.0            # in the helper (a shared machine: its seconds say less)
    result: object = None
    error: BaseException | None = None
    lost: bool = False            # its helper died: run it here
    collected: bool = False       # finish() has given its result
    done: threading.Event = field(default_factory=threading.Event)

    def ready(self) -> bool:
        """Its parts ``after`` are complete (done, and not lost with a dead helper)."""
        return all(p.done.is_set() and not p.lost for p in self.after)

    def call(self) -> tuple:
        """``(fn, args, kwargs)`` with the merged results of the parts ``after`` as
        ``inputs``, or None when one of them failed (this part then fails with its error)."""
        failed = next((p.error for p in self.after if p.error is not None), None)
        if failed is not None:
            self.error = failed
            return None
        if not self.after:
            return self.fn, self.args, self.kwargs
        inputs: dict = {}
        for p in self.after:
            inputs.update(p.result if isinstance(p.result, dict) else {})
        return self.fn, self.args, {**self.kwargs, "inputs": inputs}

    def run_here(self) -> None:
        self.where, self.lost, self.error = "here", False, None
        t = time.perf_counter()
        call = self.call()
        if call is not None:
            fn, args, kwargs = call
            try:
                self.result = fn(*args, **kwargs)
            except Exception as exc:       # given back by finish(), with the part's name
                self.error = exc
        self.seconds = time.perf_counter() - t
        self.done.set()


class PartRunner:
    """Runs parts here and in one spawned helper process; a context manager.

    Parameters
    ----------
    processes : int
        1: every part runs here when it is submitted. 2 (or more: one helper all the same):
        the submitted parts go to the helper: those that draw first, the others in their order.
    """

    def __init__(self, processes: int = 1):
        self.parallel = int(processes) > 1
        self.parts: list[Part] = []
        self._queue: collections.deque = collections.deque()
        self._cond = threading.Condition()
        self._closing = False
        self._broken = False
        self._pool = None
        self._thread = None
        self._started = time.perf_counter()
        self.ready_s: float | None = None      # the helper's start and imports

    # ---- life cycle -------------------------------------------------------------------
    def __enter__(self):
        if self.parallel:
            import multiprocessing as mp

            self._pool = cf.ProcessPoolExecutor(max_workers=1,
                                                mp_context=mp.get_context("spawn"),
                                                initializer=_start_helper)
            ready = self._pool.submit(int)        # starts the process (and its imports) now
            ready.add_done_callback(self._ready)
            self._thread = threading.Thread(target=self._dispatch, name="diphorm-parts",
                                            daemon=True)
            self._thread.start()
        return self

    def __exit__(self, exc_type, *exc):
        with self._cond:
            self._closing = True
            if exc_type is not None:
                self._queue.clear()           # (an error here: the queued parts are moot)
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join()
        if self._pool is not None:
            # the part the helper runs now finishes (its file is renamed or removed)
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def _ready(self, fut) -> None:
        if fut.exception() is None:
            self.ready_s = time.perf_counter() - self._started

    # ---- the parts --------------------------------------------------------------------
    def submit(self, name: str, fn, *args, figure: bool = False, after=(), **kwargs) -> Part:
        """A part: to the helper (in order) or, without one, run here now. ``figure``: it
        draws with matplotlib (this process takes it back only if it has matplotlib).
        ``after``: parts it waits for; it is called with their merged results as ``inputs``
        (it fails with the error of one that failed)."""
        part = Part(name, fn, args, kwargs, figure=figure, after=tuple(after))
        self.parts.append(part)
        with self._cond:
            queued = self.parallel and not self._broken
            if queued:
                self._queue.append(part)
                self._cond.notify_all()
        if not queued:
            part.run_here()
        return part

    def _dispatch(self) -> None:
        """The helper's feeder (a thread here): one part at a time, the figures first, so that
        the parts not yet started stay in this process's queue, where :meth:`finish` can take
        them back."""
        while True:
            with self._cond:
                while not (ready := [p for p in self._queue if p.ready()]):
                    if self._closing:
                        return
                    # (a part waiting for others: this process may be making them)
                    self._cond.wait(0.05 if self._queue else None)
                # the figures first: no one else draws them as cheaply
                part = next((p for p in ready if p.figure), ready[0])
                self._queue.remove(part)
                part.where = "helper"
            call = part.call()
            if call is None:              # one of its parts ``after`` failed
                part.done.set()
                continue
            try:
                part.result, part.seconds, part.cpu_s = self._pool.submit(_timed, *call).result()
            except cf.process.BrokenProcessPool:
                log.warning("the products' helper process died (while it ran %s): its parts "
                            "run in the main process", part.name)
                with self._cond:              # the rest runs here
                    self._broken = True
                    for p in [part, *self._queue]:
                        p.lost = True
                        p.done.set()
                    self._queue.clear()
                return
            except Exception as exc:
                part.error = exc
            part.done.set()

    def figures(self) -> list[Part]:
        """The parts that draw, submitted since the last :meth:`finish`."""
        return [p for p in self.parts if p.figure and not p.collected]

    def _take_back(self) -> Part | None:
        """The last queued part this process may run, removed from the queue; None if none."""
        here = "matplotlib.figure" in sys.modules
        with self._cond:
            for part in reversed(self._queue):
                if (here or not part.figure) and part.ready():
                    self._queue.remove(part)
                    return part
        return None

    def finish(self) -> dict:
        """Wait for every part (running here those the helper has not started, when this
        process may); re-raise the first error, with ``product`` set to the part's name.
        Returns the parts' results merged (their dicts, in submission order)."""
        while (part := self._take_back()) is not None:
            part.run_here()
            with self._cond:
                self._cond.notify_all()       # (a part may wait for it)
        merged: dict = {}
        failed = None
        for part in [p for p in self.parts if not p.collected]:
            part.done.wait()
            if part.lost:
                part.run_here()
                with self._cond:
                    self._cond.notify_all()
            part.collected = True
            if part.error is not None and failed is None:
                failed = part
            elif isinstance(part.result, dict):
                merged.update(part.result)
        if failed is not None:
            exc = failed.error
            try:
                exc.product = failed.name
            except AttributeError:        # (an exception without a __dict__)
                pass
            raise exc
        return merged

    def timings(self) -> str:
        """``name s`` of each part finished since the last call, by where it ran (for the
        products' log line); those parts are forgotten."""
        done = [p for p in self.parts if p.collected]
        self.parts = [p for p in self.parts if not p.collected]

        def side(where):
            return ", ".join(f"{p.name} {p.seconds:.2f}" for p in done if p.where == where)

        here, helper = side("here"), side("helper")
        text = f"here {here or '-'}"
        if self.parallel:
            ready = "" if self.ready_s is None else f"ready {self.ready_s:.1f} s after start, "
            cpu = sum(p.cpu_s for p in done if p.where == "helper")
            text += f"; helper process ({ready}{cpu:.1f} CPU-s): {helper or '-'}"
        return text
