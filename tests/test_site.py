"""site.toml loading and validation: good files load, bad ones name the key and the file."""

from __future__ import annotations

import datetime as dt

import pytest

from diphorm.core.errors import ConfigError
from diphorm.core.site import load_site

GOOD = """\
format = "diphorm-site/1"
name = "test"
crs = "EPSG:32633"
timezone = "Europe/Rome"

[[cameras]]
id = "cam1"
file = "cameras/cam1.json"
masks = { space = "undistorted", aoi = "masks/aoi.png" }

[[sources]]
camera = "cam1"
type = "folder"
path = "incoming/cam1"

[[surfaces]]
id = "late"
file = "surfaces/b.laz"
valid_from = 2023-10-28T02:00:00+02:00

[[surfaces]]
id = "first"
dem = "surfaces/a.tif"
valid_from = 2023-10-10

[dic]
patch = 41
ncc_min = 0.7

[projection]
theta_max_deg = 70
"""


@pytest.fixture
def site_dir(tmp_path):
    for rel in ("cameras/cam1.json", "masks/aoi.png", "surfaces/b.laz", "surfaces/a.tif"):
        p = tmp_path / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("x")
    (tmp_path / "site.toml").write_text(GOOD)
    return tmp_path


def test_good_site_loads(site_dir):
    site = load_site(site_dir / "site.toml")
    assert site.crs == "EPSG:32633" and site.cameras[0].id == "cam1"
    assert site.cameras[0].file == site_dir.resolve() / "cameras" / "cam1.json"
    # sorted by valid_from; a date is 00:00 in the site time zone (CEST = UTC+2 then)
    assert [s.id for s in site.surfaces] == ["first", "late"]
    assert site.surfaces[0].valid_from == dt.datetime(2023, 10, 9, 22, 0, tzinfo=dt.timezone.utc)
    assert site.surfaces[1].valid_from == dt.datetime(2023, 10, 28, 0, 0, tzinfo=dt.timezone.utc)
    assert site.dic == {"patch": 41, "ncc_min": 0.7}
    assert site.surface_at(dt.datetime(2023, 11, 1, tzinfo=dt.timezone.utc)).id == "late"
    with pytest.raises(ConfigError, match="no surface is valid"):
        site.surface_at(dt.datetime(2023, 1, 1, tzinfo=dt.timezone.utc))
    with pytest.raises(ConfigError, match="no camera 'cam9'"):
        site.camera("cam9")


@pytest.mark.parametrize("edit, key, words", [
    (lambda s: s.replace('crs = "EPSG:32633"\n', ""), "crs", "missing"),
    (lambda s: s.replace('id = "cam1"', "id = 3"), "cameras[0].id", "expected a string"),
    (lambda s: s.replace('camera = "cam1"', 'camera = "cam2"'), "sources[0].camera",
     "unknown camera 'cam2'"),
    (lambda s: s.replace('timezone = "Europe/Rome"', 'timezone = "Mars/Olympus"'), "timezone",
     "unknown IANA time zone"),
    (lambda s: s.replace("valid_from = 2023-10-10\n", ""), "surfaces[1].valid_from", "missing"),
    (lambda s: s.replace("valid_from = 2023-10-10", 'valid_from = "yesterday"'),
     "surfaces[1].valid_from", "expected a TOML date"),
    (lambda s: s.replace('file = "surfaces/b.laz"', 'file = "surfaces/none.laz"'),
     "surfaces[0].file", "file not found"),
    (lambda s: s.replace("patch = 41", "patch = -4"), "dic.patch", "positive integer"),
    (lambda s: s.replace("patch = 41", "patch = true"), "dic.patch", "boolean"),
    (lambda s: s.replace("patch = 41", "patch = 41\nsubset = 3"), "dic.subset", "unknown key"),
    (lambda s: s + "\n[surface]\nid = 1\n", "surface", "unknown key"),
    (lambda s: s.replace("theta_max_deg = 70", "theta_max_deg = 95"),
     "projection.theta_max_deg", "(0, 90]"),
    (lambda s: s.replace('id = "first"', 'id = "late"'), "surfaces[1].id", "duplicate"),
    (lambda s: s.replace('format = "diphorm-site/1"', 'format = "diphorm-site/9"'), "format",
     "unsupported format"),
    (lambda s: s.replace('space = "undistorted"', 'space = "warped"'), "cameras[0].masks.space",
     "expected one of"),
    (lambda s: s + "\n[run]\ntransient_ncc_drop = 1.5\n", "run.transient_ncc_drop",
     "an NCC margin in [0, 1)"),
    (lambda s: s + '\n[run]\nphoto_cache = "yes"\n', "run.photo_cache", "expected true/false"),
    (lambda s: s + "\n[run]\nseries_window = 1\n", "run.series_window",
     "0 (the whole record) or a number of dates ≥ 2"),
])
def test_bad_site_names_key_and_file(site_dir, edit, key, words):
    p = site_dir / "site.toml"
    p.write_text(edit(GOOD))
    with pytest.raises(ConfigError) as exc:
        load_site(p)
    msg = str(exc.value)
    assert str(p) in msg and f"'{key}'" in msg and words in msg, msg


def test_ftp_credentials_refused(site_dir):
    p = site_dir / "site.toml"
    p.write_text(GOOD.replace('type = "folder"\npath = "incoming/cam1"',
                              'type = "ftp"\nhost = "user:secret@ftp.example.org"'))
    with pytest.raises(ConfigError, match="credentials never go in site.toml"):
        load_site(p)


def test_unreadable_site_files(tmp_path):
    with pytest.raises(ConfigError, match="site file not found"):
        load_site(tmp_path / "nope.toml")
    bad = tmp_path / "site.toml"
    bad.write_text("crs = [unclosed\n")
    with pytest.raises(ConfigError, match="not valid TOML") as exc:
        load_site(tmp_path)
    assert str(bad) in str(exc.value)


def test_missing_cameras(tmp_path):
    p = tmp_path / "site.toml"
    p.write_text('crs = "EPSG:32633"\ntimezone = "UTC"\ncameras = []\n')
    with pytest.raises(ConfigError, match="'cameras'.*at least one"):
        load_site(p)
