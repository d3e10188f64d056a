"""What a delivered photo is: its capture time and whether it is a whole JPEG of the right size.

Capture time, in order (DESIGN §3): EXIF ``DateTimeOriginal`` with ``OffsetTimeOriginal`` when
present, else ``DateTimeOriginal`` taken in the site's time zone (the zone rules give the right
offset on either side of a DST change; in the hour repeated in autumn the first, summer-time
reading is taken), else the source's ``time_pattern`` applied to the file name (also local
time), else no time: the photo is refused.
"""

from __future__ import annotations

import datetime as dt
import struct

__all__ = ["capture_time", "jpeg_problem", "jpeg_size", "FUTURE_TOLERANCE"]

#: A capture time later than "now" by more than this is "in the future" (camera clock wrong).
FUTURE_TOLERANCE = dt.timedelta(minutes=10)

_SOF = {0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF}


def jpeg_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) from the JPEG frame header, or None when there is none."""
    i, n = 2, len(data)
    while i + 4 <= n:
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:        # fill byte
            i += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            i += 2
            continue
        (length,) = struct.unpack(">H", data[i + 2:i + 4])
        if marker in _SOF:
            if i + 9 > n:
                return None
            h, w = struct.unpack(">HH", data[i + 5:i + 9])
            return int(w), int(h)
        if marker == 0xDA:        # start of scan before any frame header
            return None
        i += 2 + length
    return None


def jpeg_problem(data: bytes, expected_size: tuple[int, int] | None) -> str | None:
    """Why the bytes are not a whole, decodable JPEG of the expected (width, height), or None."""
    if len(data) < 4 or data[:2] != b"\xff\xd8":
        return "corrupt: not a JPEG (no start-of-image marker)"
    if data.rstrip(b"\x00")[-2:] != b"\xff\xd9":
        return "truncated: the JPEG has no end-of-image marker (incomplete transfer?)"
    size = jpeg_size(data)
    if size is None:
        return "corrupt: no JPEG frame header"
    if expected_size is not None and tuple(size) != tuple(expected_size):
        return (f"wrong size: {size[0]}×{size[1]} px, the camera's photos are "
                f"{expected_size[0]}×{expected_size[1]} px")
    import cv2
    import numpy as np

    # a reduced decode reads every entropy-coded block: a damaged stream fails here
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_REDUCED_GRAYSCALE_8)
    if img is None:
        return "corrupt: the JPEG cannot be decoded"
    return None


def _exif_time(data: bytes, tz) -> tuple[dt.datetime, str] | None:
    import piexif

    try:
        exif = piexif.load(data)
    except Exception:  # noqa: BLE001 - piexif raises many types on damaged EXIF
        return None
    e = exif.get("Exif") or {}
    raw = e.get(piexif.ExifIFD.DateTimeOriginal)
    if not raw:
        return None
    try:
        local = dt.datetime.strptime(raw.decode("ascii", "replace").strip("\x00 "),
                                     "%Y:%m:%d %H:%M:%S")
    except ValueError:
        return None
    off = e.get(piexif.ExifIFD.OffsetTimeOriginal)
    if off:
        try:
            text = off.decode("ascii").strip("\x00 ")
            sign = -1 if text[0] == "-" else 1
            hh, mm = text[1:].split(":")
            zone = dt.timezone(sign * dt.timedelta(hours=int(hh), minutes=int(mm)))
            return local.replace(tzinfo=zone).astimezone(dt.timezone.utc), "exif+offset"
        except (ValueError, IndexError):
            pass
    return local.replace(tzinfo=tz, fold=0).astimezone(dt.timezone.utc), "exif+timezone"


def capture_time(data: bytes, name: str, tz, time_pattern: str | None
                 ) -> tuple[dt.datetime | None, str]:
    """Capture time (UTC-aware) of a photo and where it came from.

    Returns ``(time, source)`` with source ``"exif+offset"``, ``"exif+timezone"`` or
    ``"name"``; ``(None, reason)`` when no time can be found.
    """
    got = _exif_time(data, tz)
    if got is not None:
        return got
    if time_pattern:
        try:
            local = dt.datetime.strptime(name, time_pattern)
        except ValueError:
            return None, (f"no capture time: no EXIF DateTimeOriginal and the name does not "
                          f"match time_pattern {time_pattern!r}")
        return local.replace(tzinfo=tz, fold=0).astimezone(dt.timezone.utc), "name"
    return None, ("no capture time: no EXIF DateTimeOriginal and the source has no "
                  "time_pattern")
