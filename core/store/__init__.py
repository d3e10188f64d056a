"""The site's store: one GeoPackage, or a shared PostGIS database; the only module that speaks
SQL (DESIGN §4, §8).

``<site>/diphorm.gpkg`` holds the catalogue of photos, their ratings and the daily selection, the
camera motion, the pairs, the node grid, the per-pair displacements, the cumulative time series
and the runs. It is a GeoPackage 1.2 that QGIS opens directly (attribute tables and PointZ
layers in the site CRS). A monitoring centre puts it in a shared PostgreSQL + PostGIS database
instead (``[store] url`` in ``site.toml``; one schema per site, the same tables, columns and
meanings, the nodes a ``geometry(PointZ, srid)`` column; see :mod:`._postgis` and
:mod:`._dialect`); :func:`copy_store` moves a record between the two. Every step writes its
rows in one :meth:`Store.transaction` after its files are complete, so a run killed at any
moment leaves the store consistent; the schema is an ordered list of :class:`Migration`s
applied once each.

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

from ._copy import copy_store
from ._dialect import (
    decode_point,
    point_geometry,
    register_attributes,
    register_points,
    srs_id_for,
    update_extent,
)
from ._gpkg import point_blob
from ._postgis import StoreLostError, check_url, is_postgis_url, schema_for
from ._schema import MIGRATIONS, Migration, latest_version
from ._store import STORE_NAME, Store, open_site_store, site_store_location, utc_text

__all__ = [
    "MIGRATIONS",
    "STORE_NAME",
    "Migration",
    "Store",
    "StoreLostError",
    "check_url",
    "copy_store",
    "decode_point",
    "is_postgis_url",
    "latest_version",
    "open_site_store",
    "point_blob",
    "point_geometry",
    "schema_for",
    "site_store_location",
    "register_attributes",
    "register_points",
    "srs_id_for",
    "update_extent",
    "utc_text",
]
