"""Hand-made photos and sites for the acquisition tests (small, built in milliseconds).

A module of its own (not conftest.py) so that ``from acq_helpers import …`` cannot pick up
another folder's conftest."""

from __future__ import annotations

import datetime as dt
import json
from pathlib import Path

import numpy as np

W, H = 96, 64


def jpeg_bytes(local: dt.datetime | None, size=(W, H), offset: str | None = None,
               seed: int = 0) -> bytes:
    """A JPEG of random texture; EXIF DateTimeOriginal = ``local`` (naive local time) and
    OffsetTimeOriginal = ``offset`` when given; no EXIF when ``local`` is None."""
    import io

    import cv2
    import piexif

    rng = np.random.default_rng(seed)
    img = rng.integers(0, 255, (size[1], size[0], 3), dtype=np.uint8)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 90])
    assert ok
    if local is None:
        return buf.tobytes()
    exif = {"Exif": {piexif.ExifIFD.DateTimeOriginal: local.strftime("%Y:%m:%d %H:%M:%S")
                     .encode()}}
    if offset:
        exif["Exif"][piexif.ExifIFD.OffsetTimeOriginal] = offset.encode()
    out = io.BytesIO()
    piexif.insert(piexif.dump(exif), buf.tobytes(), out)
    return out.getvalue()


def write_site(root: Path, sources: list[str], extra: str = "") -> Path:
    """A site with one camera ``cam1`` (W × H px) and the given [[sources]] TOML blocks."""
    root.mkdir(parents=True, exist_ok=True)
    (root / "cameras").mkdir(exist_ok=True)
    (root / "cameras" / "cam1.json").write_text(json.dumps(
        {"format": "diphorm-camera/1", "width": W, "height": H}))
    text = ('crs = "EPSG:32633"\ntimezone = "Europe/Rome"\n\n[[cameras]]\nid = "cam1"\n'
            'file = "cameras/cam1.json"\n\n' + "\n".join(sources) + "\n" + extra)
    (root / "site.toml").write_text(text)
    return root
