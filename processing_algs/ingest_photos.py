"""diphorm:ingestphotos — new photos from the site's sources into its catalogue (paper §2.2)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingOutputString,
    QgsProcessingParameterFile,
)

from .algorithm import DiphormAlgorithm


class IngestPhotosAlgorithm(DiphormAlgorithm):
    NAME = "ingestphotos"
    DISPLAY_NAME = "Ingest new photos"
    GROUP_ID = "daily"
    HELP = (
        "Collects the day's photos of every camera of a site from the sources its site.toml "
        "names ([[sources]]: a folder, or the camera's FTP/FTPS server) into the site's "
        "images/<camera>/ folder, and records each one in the site's store (diphorm.gpkg, table "
        "'images'): capture time in UTC (from the photo's EXIF, else from its file name), size, "
        "SHA-256, source and status.\n\n"
        "A photo already in the catalogue with the same name and size is not downloaded "
        "again. A corrupt or truncated JPEG, a photo of another size than the camera's, one "
        "without a capture time or with a capture time in the future is set aside in "
        "quarantine/<camera>/ with its reason; the other photos of the day go on. FTP "
        "passwords come from the DIPHORM_FTP_USER / DIPHORM_FTP_PASSWORD environment "
        "variables or ~/.netrc, never from the site file (paper §2.2: the monitoring phase "
        "starts with the download).\n\n"
        "Command line: diphorm ingest SITE --json"
    )

    SITE = "SITE"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.SITE, self.tr("Site file (site.toml)"), fileFilter="Site file (site.toml)"))
        self.addOutput(QgsProcessingOutputNumber("NEW", self.tr("New photos")))
        self.addOutput(QgsProcessingOutputNumber("SKIPPED", self.tr("Already catalogued")))
        self.addOutput(QgsProcessingOutputNumber("QUARANTINED", self.tr("Quarantined")))
        self.addOutput(QgsProcessingOutputNumber("REFUSED", self.tr("Names refused")))
        self.addOutput(QgsProcessingOutputString(
            "STORE", self.tr("Site store (GeoPackage, or PostGIS URL and schema)")))

    def process(self, parameters, context, feedback):
        from ..core.acquisition import ingest_site
        from ..core.errors import InputError
        from ..core.site import load_site
        from ..core.store import open_site_store

        site = load_site(self.parameterAsFile(parameters, self.SITE, context))
        with open_site_store(site) as store:
            report = ingest_site(site, store, **self.core_callbacks(feedback))
            path = store.location
        for q in report.quarantined:
            feedback.reportError(self.tr(f"quarantined {q['camera']}/{q['name']}: "
                                         f"{q['reason']}"))
        feedback.pushInfo(self.tr(f"{len(report.new)} new, {report.skipped} already "
                                  f"catalogued, {len(report.quarantined)} quarantined"))
        if report.errors:
            raise InputError(f"{len(report.errors)} fetch error(s); the photos fetched are "
                             f"catalogued, run again to retry; first: "
                             f"{report.errors[0]['error']}")
        return {"NEW": len(report.new), "SKIPPED": report.skipped,
                "QUARANTINED": len(report.quarantined), "REFUSED": len(report.refused),
                "STORE": path}
