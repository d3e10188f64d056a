"""The site's store: one GeoPackage, the only module that speaks SQL (DESIGN §4, §8).

``<site>/diphorm.gpkg`` holds the catalogue of photos, their ratings and the daily selection, the
camera motion, the pairs, the node grid, the per-pair displacements, the cumulative time series
and the runs. It is a GeoPackage 1.2 that QGIS opens directly (attribute tables and PointZ
layers in the site CRS). Every step writes its rows in one :meth:`Store.transaction` after its
files are complete, so a run killed at any moment leaves the store consistent; the schema is an
ordered list of :class:`Migration`s applied once each.

Times are ISO-8601 UTC text ``YYYY-MM-DDTHH:MM:SSZ`` (:func:`utc_text`); local days
``YYYY-MM-DD`` in the site's time zone.

Example
-------
>>> from diphorm.core.store import Store
>>> with Store.open("site/diphorm.gpkg", crs="EPSG:32633") as store:     # doctest: +SKIP
...     with store.transaction() as conn:
...         conn.execute("INSERT INTO runs (started_utc, version) VALUES (?, ?)", (t, v))
...     store.query("SELECT * FROM runs")
"""

from ._gpkg import point_blob, register_attributes, register_points, srs_id_for, update_extent
from ._schema import MIGRATIONS, Migration, latest_version
from ._store import STORE_NAME, Store, open_site_store, utc_text

__all__ = [
    "MIGRATIONS",
    "STORE_NAME",
    "Migration",
    "Store",
    "latest_version",
    "open_site_store",
    "point_blob",
    "register_attributes",
    "register_points",
    "srs_id_for",
    "update_extent",
    "utc_text",
]
