"""diphorm:rateimages — quality rating 1–5 with a reason for each photo (paper §2.2, §3.3)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFile,
    QgsProcessingParameterString,
)

from ..diphorm_qgis.compat import FILE_FOLDER
from ._tables import SOURCE_TABLE, write_table
from .algorithm import DiphormAlgorithm

MEASURES = (("ncc_share", float), ("brightness", float), ("contrast", float),
            ("sharpness_ratio", float), ("haze_excess", float), ("saturation_ratio", float),
            ("shadow", float), ("streaks_ratio", float), ("glare_clip", float),
            ("obstruction", float))
COLUMNS = (("camera", str), ("image", str), ("time_utc", str), ("rating", int),
           ("reason", str), ("method", str)) + MEASURES


class RateImagesAlgorithm(DiphormAlgorithm):
    NAME = "rateimages"
    DISPLAY_NAME = "Rate photo quality"
    GROUP_ID = "daily"
    HELP = (
        "Rates every photo 1–5 with a reason, on the paper's scale (§2.2, §3.3): 1 = "
        "unusable (rain, snow, fog, glare, darkness, an object in front of the lens); 2–5 "
        "usable, graded down by shadows (large 2, slight 3), haze and softness (blur). The "
        "reason is one of ok, fog, haze, snow, rain, darkness, glare, shadow, obstruction, "
        "blur.\n\n"
        "The rating is explainable: it is decided by rules (thresholds in the site's "
        "[quality.rules]) on measures of the photo at reduced resolution on the camera's AOI "
        "and stable masks — brightness, contrast, softness and haze against the camera's "
        "reference photo, loss of colour, rain streaks, change of lighting (moving shadows) "
        "and, the most direct test for the correlation, the share of patches whose NCC with "
        "the reference photo is ≥ 0.70. The output table lists the time, rating, reason and "
        "these measures.\n\n"
        "Give either a site (the ratings are stored in its diphorm.gpkg; only photos not yet "
        "rated are rated unless 'Rate again' is ticked) or a folder of photos (rated with the "
        "default rules, the first clear photo as the reference; nothing is stored).\n\n"
        "Command line: diphorm rate SITE [--force] --json"
    )

    SITE = "SITE"
    FOLDER = "FOLDER"
    PATTERN = "PATTERN"
    FORCE = "FORCE"
    OUTPUT = "OUTPUT"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.SITE, self.tr("Site file (site.toml)"), fileFilter="Site file (site.toml)",
            optional=True))
        self.addParameter(QgsProcessingParameterFile(
            self.FOLDER, self.tr("…or a folder of photos"),
            behavior=FILE_FOLDER, optional=True))
        self.addParameter(QgsProcessingParameterString(
            self.PATTERN, self.tr("Photo names (folder only)"), defaultValue="*.jpg"))
        self.addParameter(QgsProcessingParameterBoolean(
            self.FORCE, self.tr("Rate again the photos already rated (site only)"),
            defaultValue=False))
        self.addParameter(QgsProcessingParameterFeatureSink(
            self.OUTPUT, self.tr("Photo ratings"), SOURCE_TABLE))
        self.addOutput(QgsProcessingOutputNumber("RATED", self.tr("Photos rated")))
        self.addOutput(QgsProcessingOutputNumber("UNUSABLE", self.tr("Rated 1 (unusable)")))

    def process(self, parameters, context, feedback):
        site_file = self.parameterAsFile(parameters, self.SITE, context)
        folder = self.parameterAsFile(parameters, self.FOLDER, context)
        if bool(site_file) == bool(folder):
            raise QgsProcessingException(self.tr("Give either a site file or a folder of "
                                                 "photos (one of the two)"))
        if site_file:
            from ..core.quality import rate_site
            from ..core.site import load_site
            from ..core.store import open_site_store

            site = load_site(site_file)
            with open_site_store(site) as store:
                rated = rate_site(site, store,
                                  force=self.parameterAsBool(parameters, self.FORCE, context),
                                  **self.core_callbacks(feedback))
        else:
            from ..core.quality import rate_folder

            rated = rate_folder(folder, self.parameterAsString(parameters, self.PATTERN,
                                                               context),
                                **self.core_callbacks(feedback))
        rows = [dict(r["measures"], camera=r.get("camera", ""), image=r["image"],
                     time_utc=r["time"], rating=r["rating"], reason=r["reason"],
                     method=r["method"]) for r in rated]
        dest = write_table(self, parameters, self.OUTPUT, context, COLUMNS, rows)
        unusable = sum(r["rating"] == 1 for r in rated)
        feedback.pushInfo(self.tr(f"{len(rated)} photos rated, {unusable} unusable"))
        return {self.OUTPUT: dest, "RATED": len(rated), "UNUSABLE": unusable}
