"""Acquisition: photos from the site's sources into the site and its catalogue (paper §2.2).

The monitoring phase starts by collecting the day's photos from each camera (a folder the
camera or a sync tool writes, or the camera's FTP server). :func:`ingest_site` copies every new
photo of every ``[[sources]]`` entry into ``images/<camera>/`` (originals never modified), and
records it in the store's ``images`` table: camera, name, capture time in UTC and the local
day, size in px and bytes, SHA-256, source and status. Photos that cannot be used (corrupt or
truncated JPEG, another size than the camera's, no capture time, a capture time in the future,
the same content as a catalogued photo) go to ``quarantine/<camera>/`` with the reason; unsafe
names (``/``, ``..``, control characters, not the source's pattern) are refused and nothing is
written for them.

Example
-------
>>> from diphorm.core.site import load_site
>>> from diphorm.core.store import open_site_store
>>> from diphorm.core.acquisition import ingest_site
>>> site = load_site("/data/sites/perarolo")                     # doctest: +SKIP
>>> with open_site_store(site) as store:                         # doctest: +SKIP
...     report = ingest_site(site, store)
...     print(len(report.new), "new,", report.skipped, "already there")
"""

from ._ingest import IngestReport, ingest_site
from ._names import name_problem
from ._photo import capture_time, jpeg_problem, jpeg_size
from ._sources import FolderSource, FtpSource, ftp_credentials, open_source

__all__ = ["ingest_site", "IngestReport", "name_problem", "capture_time", "jpeg_problem",
           "jpeg_size", "open_source", "FolderSource", "FtpSource", "ftp_credentials"]
