"""Names, capture times and JPEG integrity of delivered photos (issue 8)."""

from __future__ import annotations

import datetime as dt
from zoneinfo import ZoneInfo

import pytest
from acq_helpers import H, W, jpeg_bytes

from diphorm.core.acquisition import capture_time, jpeg_problem, jpeg_size, name_problem

ROME = ZoneInfo("Europe/Rome")
UTC = dt.timezone.utc


@pytest.mark.parametrize("name, expect", [
    ("CAM1_20231028_103000.jpg", None),
    ("CAM1_20231028_103000.JPG", None),                      # case-insensitive pattern
    ("../evil.jpg", "path separator"),
    ("..jpg", "'..'"),
    ("/etc/passwd.jpg", "path separator"),
    ("a\\b.jpg", "path separator"),
    ("bad\nname.jpg", "control character"),
    ("nul\x00.jpg", "control character"),
    (".hidden.jpg", "hidden"),
    ("", "empty"),
    ("notes.txt", "does not match"),
])
def test_name_checks(name, expect):
    got = name_problem(name, "*.jpg")
    if expect is None:
        assert got is None
    else:
        assert got is not None and expect in got


def test_exif_with_offset_wins_over_timezone():
    data = jpeg_bytes(dt.datetime(2023, 7, 1, 12, 0, 0), offset="+05:00")
    t, how = capture_time(data, "x.jpg", ROME, None)
    assert how == "exif+offset" and t == dt.datetime(2023, 7, 1, 7, 0, tzinfo=UTC)


@pytest.mark.parametrize("local, utc", [
    # 28 Oct 2023 is still summer time (UTC+2); 29 Oct 03:00 CEST becomes 02:00 CET (UTC+1)
    (dt.datetime(2023, 10, 28, 10, 30), dt.datetime(2023, 10, 28, 8, 30, tzinfo=UTC)),
    (dt.datetime(2023, 10, 29, 10, 30), dt.datetime(2023, 10, 29, 9, 30, tzinfo=UTC)),
    # the repeated hour: the first (summer-time) reading is taken
    (dt.datetime(2023, 10, 29, 2, 30), dt.datetime(2023, 10, 29, 0, 30, tzinfo=UTC)),
    (dt.datetime(2023, 3, 26, 10, 0), dt.datetime(2023, 3, 26, 8, 0, tzinfo=UTC)),
])
def test_exif_without_offset_uses_site_timezone_across_dst(local, utc):
    t, how = capture_time(jpeg_bytes(local), "x.jpg", ROME, None)
    assert how == "exif+timezone" and t == utc


def test_name_pattern_when_no_exif():
    data = jpeg_bytes(None)
    t, how = capture_time(data, "CAM1_20231029_103000.jpg", ROME, "CAM1_%Y%m%d_%H%M%S.jpg")
    assert how == "name" and t == dt.datetime(2023, 10, 29, 9, 30, tzinfo=UTC)
    t, why = capture_time(data, "IMG_0001.jpg", ROME, "CAM1_%Y%m%d_%H%M%S.jpg")
    assert t is None and "does not match time_pattern" in why
    t, why = capture_time(data, "IMG_0001.jpg", ROME, None)
    assert t is None and "no capture time" in why


def test_jpeg_integrity():
    good = jpeg_bytes(dt.datetime(2023, 7, 1, 12, 0))
    assert jpeg_size(good) == (W, H)
    assert jpeg_problem(good, (W, H)) is None
    assert jpeg_problem(good[: len(good) // 2], (W, H)).startswith("truncated")
    assert jpeg_problem(b"GIF89a" + good[6:], (W, H)).startswith("corrupt")
    assert jpeg_problem(good, (W + 1, H)).startswith("wrong size")
    # the header and the end are intact but the entropy-coded data are garbage
    head = good.index(b"\xff\xda")
    broken = good[:head] + b"\xff\xd9"
    assert jpeg_problem(broken, (W, H)) is not None
