"""diphorm:runmonitoring — the daily monitoring run of a site (paper §2.2)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingOutputFile,
    QgsProcessingOutputNumber,
    QgsProcessingOutputString,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFile,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
)

from ..diphorm_qgis.compat import NUMBER_INTEGER
from .algorithm import DiphormAlgorithm

PAIRINGS = ("site setting", "consecutive", "reference", "network")


class RunMonitoringAlgorithm(DiphormAlgorithm):
    NAME = "runmonitoring"
    DISPLAY_NAME = "Run the monitoring (daily run of a site)"
    GROUP_ID = "daily"
    HELP = (
        "Runs the whole monitoring chain of a site without user intervention (paper §2.2): "
        "ingests the new photos of every source of the site (a folder, or an FTP server whose "
        "credentials come from the environment or ~/.netrc), rates their quality 1–5 with a "
        "reason (fog, snow, rain, glare, darkness, obstruction, shadow), selects the best photo "
        "of each day, then for each camera correlates the pairs of selected photos (undistorted, "
        "the camera's small motion removed on the stable anchors), projects the pixel "
        "displacements on the depth map of the laser scan valid at each date (rejecting θ > "
        "70°), and updates the cumulative 3D displacement (east, north, up, mm) of every node.\n\n"
        "Everything is recorded in the site's store, diphorm.gpkg, next to site.toml: photos, "
        "ratings, selections, pairs, the node grid (a PointZ layer in the site CRS) and the "
        "time series (table 'series', related to the nodes by camera and node_id; the layer "
        "'node_series' shows it as a point per node and date, for the temporal controller). "
        "After the run the products of the record are written (as 'Export the products' does, "
        "but the node series file: the store's layer is the live series). The run is "
        "incremental: what the store holds is not done again, so running it every day costs "
        "one day, and a run that was interrupted is completed by the next one.\n\n"
        "Pairing: 'consecutive' accumulates each photo against the previous one (the paper); "
        "'reference' correlates each photo with the first photo of its surface epoch; "
        "'network' (default) correlates each photo with its previous K photos and solves the "
        "cumulative displacement by weighted least squares, so that noise does not add up day "
        "after day and a bad pair is outvoted.\n\n"
        "Days without a usable photo, failed pairs and warnings (e.g. 'recalibrate' after the "
        "camera moved) are listed in the log and in the store's table run_events.\n\n"
        "Dask scheduler: the address of a monitoring centre's dask scheduler (e.g. "
        "tcp://centre:8786; empty = the site's run.scheduler). The pairs are then computed by "
        "the cluster's workers, which must see the site folder at the same path; this QGIS "
        "writes the store and shows their progress. Without a scheduler the run stays in this "
        "process.\n\n"
        "Command line: diphorm run SITE [--from DATE] [--to DATE] [--pairing network --k 3] "
        "[--scheduler tcp://centre:8786]"
    )

    SITE = "SITE"
    DATE_FROM = "DATE_FROM"
    DATE_TO = "DATE_TO"
    PAIRING = "PAIRING"
    K = "K"
    SCHEDULER = "SCHEDULER"
    OUTPUT_STORE = "OUTPUT_STORE"
    OUTPUT_PAIRS = "OUTPUT_PAIRS"
    OUTPUT_DAYS = "OUTPUT_DAYS"
    OUTPUT_SUMMARY = "OUTPUT_SUMMARY"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.SITE, self.tr("Site file (site.toml)"), extension="toml"))
        self.addParameter(QgsProcessingParameterString(
            self.DATE_FROM, self.tr("First day (YYYY-MM-DD; empty = the whole record)"),
            optional=True))
        self.addParameter(QgsProcessingParameterString(
            self.DATE_TO, self.tr("Last day (YYYY-MM-DD; empty = up to today)"), optional=True))
        self.addParameter(QgsProcessingParameterEnum(
            self.PAIRING, self.tr("Pairing of the photos"), options=list(PAIRINGS),
            defaultValue=0))
        self.addParameter(QgsProcessingParameterNumber(
            self.K, self.tr("Previous photos per photo (network pairing; 0 = site setting)"),
            type=NUMBER_INTEGER, defaultValue=0, minValue=0,
            maxValue=30))
        self.addParameter(QgsProcessingParameterString(
            self.SCHEDULER, self.tr("Dask scheduler (tcp://host:8786; empty = site setting)"),
            optional=True))
        self.addOutput(QgsProcessingOutputFile(self.OUTPUT_STORE, self.tr("Site store")))
        self.addOutput(QgsProcessingOutputNumber(self.OUTPUT_PAIRS, self.tr("Pairs computed")))
        self.addOutput(QgsProcessingOutputNumber(self.OUTPUT_DAYS, self.tr("Days")))
        self.addOutput(QgsProcessingOutputString(self.OUTPUT_SUMMARY,
                                                 self.tr("Summary (JSON)")))

    def process(self, parameters, context, feedback) -> dict:
        import json

        from ..core.cli.run import _day
        from ..core.pipeline import RunOptions, executor_choice, run_site
        from ..core.site import load_site

        site_file = self.parameterAsFile(parameters, self.SITE, context)
        site = load_site(site_file, check_files=False)
        text_from = self.parameterAsString(parameters, self.DATE_FROM, context).strip()
        text_to = self.parameterAsString(parameters, self.DATE_TO, context).strip()
        pairing = PAIRINGS[self.parameterAsEnum(parameters, self.PAIRING, context)]
        k = self.parameterAsInt(parameters, self.K, context)
        scheduler = self.parameterAsString(parameters, self.SCHEDULER, context).strip()
        kind, address = executor_choice(site, None, scheduler or None)
        if kind == "dask" and not address:
            # a LocalCluster's worker processes would start QGIS's executable, not Python
            feedback.pushInfo("run.executor is dask without a scheduler: in QGIS the run "
                              "stays in this process")
            kind = "local"
        # locally the run stays in this process (one worker thread; the correlation itself
        # uses every core), for the same reason; a cluster's workers are Python processes
        opts = RunOptions(date_from=_day(text_from) if text_from else None,
                          date_to=_day(text_to) if text_to else None,
                          pairing=None if pairing == "site setting" else pairing,
                          k=k or None, workers=1, executor=kind, scheduler=address,
                          command="diphorm:runmonitoring")
        report = run_site(site, opts, progress_text=feedback.pushInfo,
                          **self.core_callbacks(feedback))
        s = report.to_dict()
        warn = getattr(feedback, "pushWarning", feedback.pushInfo)   # pushWarning: QGIS ≥ 3.20
        for g in s["gaps"]:
            warn(f"{g['camera']} {g['day']}: {g['reason']}")
        for f in s["failed"]:
            feedback.reportError(f"{f.get('camera', '')}: {f['reason']}", fatalError=False)
        feedback.pushInfo(f"{s['days']} day(s), {s['pairs']} pair(s) computed in "
                          f"{s['seconds']:.1f} s")
        from ..core.store import site_store_location

        return {self.OUTPUT_STORE: site_store_location(site),
                self.OUTPUT_PAIRS: s["pairs"], self.OUTPUT_DAYS: s["days"],
                self.OUTPUT_SUMMARY: json.dumps(s, default=str)}
