"""The layers of a site's store in QGIS: the node grid and the node time series, from the
GeoPackage or from a shared PostGIS database (issue 14).

A PostGIS store (``[store] url`` in ``site.toml``) is opened with QGIS's own PostgreSQL
provider: the connection is the libpq service of the URL (or its host, port and database),
the password comes from the service file's ``~/.pgpass``, or from the QGIS authentication
configuration named by ``[store] authcfg`` — never from ``site.toml``. The series layer is a
live query of the store (``series`` joined with each node's position on its surface epoch:
the GeoPackage's view ``node_series``, a query layer in PostGIS), so every geologist's QGIS
shows the last run without an export; it is styled like the product layer and its
``time_utc`` drives the temporal controller.

Both layers name their site folder in the custom property :data:`SITE_PROPERTY` (saved with the
project), so the history map tool finds the site's store and RTS targets from a PostGIS layer,
which has no file beside a ``site.toml``.
"""

from __future__ import annotations

from pathlib import Path
from urllib.parse import parse_qsl, unquote, urlsplit

from qgis.core import QgsDataSourceUri, QgsVectorLayer

from .compat import SSL_PREFER, WKB_POINT_Z
from .styles import apply_style, set_temporal_instant

__all__ = ["SITE_PROPERTY", "postgis_uri", "store_nodes_layer", "store_series_layer"]

#: The layer's custom property holding its site folder: an absolute path, or one relative to
#: the project's folder (the site project, :func:`~.project.build_site_project`).
SITE_PROPERTY = "diphorm/site"

#: The series layer's columns (the product layer's names; ``time_utc`` a timestamp).
_SERIES_SQL = (
    "SELECT s.fid, n.geom, s.camera, s.node_id, s.epoch, "
    "(s.time_utc::timestamptz) AS time_utc, s.day, s.de_mm, s.dn_mm, s.dz_mm, s.mag_mm, "
    "s.sigma_mm, s.vel_mm_d, n.theta_deg, n.gsd_m, s.status, s.interpolated, s.restart "
    "FROM {schema}.series s JOIN {schema}.nodes n ON n.camera = s.camera AND "
    "n.node_id = s.node_id AND n.epoch = s.epoch"
)


def _ident(name: str) -> str:
    return '"' + name.replace('"', '""') + '"'


def postgis_uri(url: str, authcfg: str | None = None) -> QgsDataSourceUri:
    """A :class:`QgsDataSourceUri` holding the connection of a store URL
    (``postgresql://[user@][host][:port][/database][?service=…&sslmode=…]``).

    Raises
    ------
    ValueError
        The URL carries a password (as ``diphorm`` refuses it).
    """
    from ..core.errors import ConfigError
    from ..core.store import check_url

    try:
        check_url(url, "[store] url")
    except ConfigError as exc:
        raise ValueError(str(exc)) from None
    parts = urlsplit(url)
    q = {k.lower(): v for k, v in parse_qsl(parts.query)}
    host = q.get("host", unquote(parts.hostname or ""))
    port = q.get("port", str(parts.port or ""))
    database = q.get("dbname", unquote(parts.path.lstrip("/")))
    user = q.get("user", unquote(parts.username or ""))
    ssl = QgsDataSourceUri.decodeSslMode(q["sslmode"]) if "sslmode" in q else SSL_PREFER
    uri = QgsDataSourceUri()
    if "service" in q:
        uri.setConnection(q["service"], database, user, "", ssl, authcfg or "")
    else:
        uri.setConnection(host, port, database, user, "", ssl, authcfg or "")
    return uri


def _postgis(site):
    """``(url, schema, authcfg)`` of a site whose store is in PostGIS, else None."""
    store = getattr(site, "store", None) or {}
    if not store.get("url"):
        return None
    from ..core.store import schema_for

    return store["url"], schema_for(site), store.get("authcfg")


def _srid(site) -> str:
    from pyproj import CRS

    epsg = CRS.from_user_input(site.crs).to_epsg()
    return str(epsg) if epsg is not None else ""


def store_nodes_layer(site, name: str = "node grid (store)") -> QgsVectorLayer:
    """The store's node grid (PointZ in the site CRS): ``SITE/diphorm.gpkg|layername=nodes``,
    or the ``nodes`` table of the site's PostGIS schema."""
    pg = _postgis(site)
    if pg is None:
        layer = QgsVectorLayer(f"{Path(site.root) / 'diphorm.gpkg'}|layername=nodes", name,
                               "ogr")
    else:
        url, schema, authcfg = pg
        uri = postgis_uri(url, authcfg)
        uri.setDataSource(schema, "nodes", "geom", "", "fid")
        uri.setWkbType(WKB_POINT_Z)
        uri.setSrid(_srid(site))
        layer = QgsVectorLayer(uri.uri(False), name, "postgres")
    return _with_site(layer, site)


def _with_site(layer: QgsVectorLayer, site) -> QgsVectorLayer:
    layer.setCustomProperty(SITE_PROPERTY, str(Path(site.root).resolve()))
    return layer


def store_series_layer(site, camera: str | None = None,
                       name: str = "node series (temporal)") -> QgsVectorLayer | None:
    """The live node time series of the store (one point per node and date, on the node's
    position on its surface), styled by magnitude and animated by ``time_utc``: the view
    ``SITE/diphorm.gpkg|layername=node_series`` of a GeoPackage store, a query layer of a
    PostGIS one. None for a GeoPackage store written before the view (schema < 5: the next
    ``diphorm run`` adds it; until then the product ``node_series_*.gpkg`` is its layer)."""
    pg = _postgis(site)
    quoted = None if camera is None else "'" + camera.replace("'", "''") + "'"
    if pg is None:
        layer = QgsVectorLayer(f"{Path(site.root) / 'diphorm.gpkg'}|layername=node_series",
                               name, "ogr")
        if not layer.isValid():
            return None
        if quoted is not None:
            layer.setSubsetString(f'"camera" = {quoted}')
    else:
        url, schema, authcfg = pg
        sql = _SERIES_SQL.format(schema=_ident(schema))
        if quoted is not None:
            sql += f" WHERE s.camera = {quoted}"
        uri = postgis_uri(url, authcfg)
        uri.setDataSource("", f"({sql})", "geom", "", "fid")
        uri.setWkbType(WKB_POINT_Z)
        uri.setSrid(_srid(site))
        layer = QgsVectorLayer(uri.uri(False), name, "postgres")
    if layer.isValid():
        apply_style(layer, "nodes3d")  # a style's custom properties replace the layer's
        set_temporal_instant(layer, "time_utc")
    return _with_site(layer, site)
