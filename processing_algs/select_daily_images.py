"""diphorm:selectdailyimages — the best photo(s) of each camera and day (paper §2.2)."""

from __future__ import annotations

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFile,
)

from ._tables import SOURCE_TABLE, write_table
from .algorithm import DiphormAlgorithm

COLUMNS = (("camera", str), ("day", str), ("rank", int), ("image", str), ("rating", int),
           ("time_utc", str), ("path", str))
GAP_COLUMNS = (("camera", str), ("day", str), ("reasons", str))


class SelectDailyImagesAlgorithm(DiphormAlgorithm):
    NAME = "selectdailyimages"
    DISPLAY_NAME = "Select the best photo of each day"
    GROUP_ID = "daily"
    HELP = (
        "Keeps, for every camera and local day (the site's time zone), the best-rated photo "
        "with a rating of at least [quality] min_rating (default 2); between photos of equal "
        "rating, the one taken at the time of day closest to the photo selected the day "
        "before, so that the light is the same from day to day (paper §2.2); [quality] "
        "select chooses another rule: rating_light (ties by lighting), time (closest to "
        "[quality] time_of_day) or light (the most similar lighting). [quality] "
        "per_day keeps more than one. A day whose photos are all unusable is a gap, listed "
        "with the reasons of its photos; the sequence goes on with the next usable day. The "
        "photos must be rated first (Rate photo quality). The selection is stored in the "
        "site's diphorm.gpkg (tables 'selections' and 'gaps'); running it again gives the "
        "same rows.\n\n"
        "Command line: diphorm select SITE --json"
    )

    SITE = "SITE"
    OUTPUT = "OUTPUT"
    GAPS = "GAPS"

    def initAlgorithm(self, config=None):  # noqa: N802
        self.addParameter(QgsProcessingParameterFile(
            self.SITE, self.tr("Site file (site.toml)"), fileFilter="Site file (site.toml)"))
        self.addParameter(QgsProcessingParameterFeatureSink(
            self.OUTPUT, self.tr("Selected photos"), SOURCE_TABLE))
        self.addParameter(QgsProcessingParameterFeatureSink(
            self.GAPS, self.tr("Days without a usable photo"), SOURCE_TABLE))
        self.addOutput(QgsProcessingOutputNumber("SELECTED", self.tr("Photos selected")))
        self.addOutput(QgsProcessingOutputNumber("GAP_DAYS", self.tr("Gap days")))

    def process(self, parameters, context, feedback):
        import json

        from ..core.quality import select_daily
        from ..core.site import load_site
        from ..core.store import open_site_store

        site = load_site(self.parameterAsFile(parameters, self.SITE, context))
        with open_site_store(site) as store:
            sel = select_daily(site, store)
        dest = write_table(self, parameters, self.OUTPUT, context, COLUMNS,
                           [s.to_dict() for s in sel.selected])
        gaps = write_table(self, parameters, self.GAPS, context, GAP_COLUMNS,
                           [dict(g.to_dict(), reasons=json.dumps(g.reasons))
                            for g in sel.gaps])
        feedback.pushInfo(self.tr(f"{len(sel.selected)} photos selected, {len(sel.gaps)} "
                                  f"gap days"))
        return {self.OUTPUT: dest, self.GAPS: gaps, "SELECTED": len(sel.selected),
                "GAP_DAYS": len(sel.gaps)}
