"""The monitoring run (paper §2.2, "without user intervention"): one command, every day.

:func:`run_site` joins the stages for a site: ingest new photos → rate them → select the best
per day → for each camera, the pairs of the selected photos (one independent unit of work each,
:func:`run_pair`: undistort → correlate → remove the camera motion → project on the depth map of
the surface epoch) through an executor (:class:`UnitExecutor`: a local process pool or a
``dask.distributed`` cluster) → the cumulative time series of every node
(:mod:`diphorm.core.timeseries`). Everything is recorded in the site's store; what is there is
not done again.

Example
-------
>>> from diphorm.core.site import load_site
>>> from diphorm.core.pipeline import run_site, RunOptions
>>> site = load_site("site/site.toml")                          # doctest: +SKIP
>>> report = run_site(site, RunOptions(pairing="network", k=3))  # doctest: +SKIP
>>> report.to_dict()["pairs"]                                    # doctest: +SKIP
"""

from ._evaluate import evaluate_site
from ._executor import EXECUTORS, UnitExecutor, UnitResult, executor_choice
from ._export import EXPORTS, export_site
from ._run import RunOptions, RunReport, SelectedPhoto, process_camera, run_settings, run_site
from ._unit import PairOutcome, PairTask, run_pair

__all__ = [
    "EXECUTORS",
    "EXPORTS",
    "export_site",
    "PairOutcome",
    "PairTask",
    "RunOptions",
    "RunReport",
    "SelectedPhoto",
    "UnitExecutor",
    "UnitResult",
    "evaluate_site",
    "executor_choice",
    "process_camera",
    "run_pair",
    "run_settings",
    "run_site",
]
