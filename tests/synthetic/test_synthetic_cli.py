"""`diphorm sample` argument and settings errors, and the bundled sample settings."""

from __future__ import annotations

from pathlib import Path

import pytest

from diphorm.core.cli import main
from diphorm.core.errors import ConfigError
from diphorm.core.synthetic import load_generator_settings, site_params

ROOT = Path(__file__).resolve().parents[2]


def test_sample_settings_of_the_bundled_site():
    p = load_generator_settings(ROOT / "sample_project" / "sample.toml")
    assert p.size == "medium" and p.width == 1600 and p.days == 30 and p.seed == 2024
    assert p.height == 1066 and len(p.photo_times()) == 30 * 3
    # the series crosses the end of summer time: local photo times stay on the schedule
    local = {t.astimezone(p.tz).strftime("%H:%M") for t in p.photo_times()}
    assert local == set(p.times)


@pytest.mark.parametrize("argv, words", [
    (["--days", "0"], "--days must be ≥ 1"),
    (["--workers", "0"], "--workers must be ≥ 1"),
])
def test_cli_rejects_bad_arguments(tmp_path, capsys, argv, words):
    rc = main(["sample", str(tmp_path / "s"), *argv])
    assert rc == 2
    assert words in capsys.readouterr().err


@pytest.mark.parametrize("text, words", [
    ("[other]\nsize = 'small'\n", "missing table [generator]"),
    ("[generator]\nsize = 'huge'\n", "unknown size 'huge'"),
    ("[generator]\nsize = 'small'\ncolour = 3\n", "unknown generator setting 'colour'"),
    ("[generator]\nsize = 'small'\nstart = '10/10/2023'\n", "'start' must be an ISO date"),
    ("[generator]\nsize = 'small'\nwidth = 20\n", "'width' must be 160–10368 px"),
    ("[generator\n", "not valid TOML"),
])
def test_bad_generator_settings(tmp_path, capsys, text, words):
    f = tmp_path / "gen.toml"
    f.write_text(text)
    with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace("(", r"\(")) as exc:
        load_generator_settings(f)
    assert str(f) in str(exc.value)
    rc = main(["sample", str(tmp_path / "s"), "--settings", str(f)])
    assert rc == 2 and words in capsys.readouterr().err


def test_site_params_presets():
    for size, width in (("tiny", 480), ("small", 800), ("medium", 1600), ("large", 5184)):
        p = site_params(size)
        assert p.width == width and p.height == round(width * 3456 / 5184 / 2) * 2
        # the focal length scales with the image: 24 mm on a 22.3 mm wide sensor
        assert p.focal_px == pytest.approx(24.0 / 22.3 * width)
    assert len(site_params("large").times) == 20   # every 30 min, 07:30–17:00
    assert site_params("small").collapse_time.isoformat() == "2023-10-28T00:00:00+00:00"
