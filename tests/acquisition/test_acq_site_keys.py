"""The [[sources]] and [quality] keys of site.toml: validated with the key named."""

from __future__ import annotations

import pytest
from acq_helpers import write_site

from diphorm.core.errors import ConfigError
from diphorm.core.site import load_site

FTP = '[[sources]]\ncamera = "cam1"\ntype = "ftp"\nhost = "cam.example.org"\n'


@pytest.mark.parametrize("extra, key", [
    ('after_download = "move"\n', "sources[0].move_to"),
    ('after_download = "burn"\n', "sources[0].after_download"),
    ("port = 70000\n", "sources[0].port"),
    ('time_pattern = "CAM1.jpg"\n', "sources[0].time_pattern"),
    ("tls = 1\n", "sources[0].tls"),
    ('env = "A B"\n', "sources[0].env"),
    ('password = "x"\n', "sources[0].password"),
])
def test_bad_source_keys(tmp_path, extra, key):
    root = write_site(tmp_path / "s", [FTP + extra])
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_site(root)


def test_host_with_credentials_or_port_is_refused(tmp_path):
    root = write_site(tmp_path / "s", [FTP.replace("cam.example.org", "cam:secret@host")])
    with pytest.raises(ConfigError, match="credentials never go in site.toml"):
        load_site(root)


def test_defaults_and_values(tmp_path):
    root = write_site(tmp_path / "s", [FTP + 'tls = true\nafter_download = "move"\n'
                                       'move_to = "done"\nretries = 0\n'],
                      extra='[quality]\nmin_rating = 3\nreference = "a.jpg"\n'
                            '[quality.rules]\nfog_excess_min = 0.8\n')
    site = load_site(root)
    s = site.sources[0]
    assert (s.tls, s.passive, s.port, s.retries, s.after_download, s.move_to, s.env) == (
        True, True, 21, 0, "move", "done", "DIPHORM_FTP")
    from diphorm.core.quality import Rules

    assert Rules.from_site(site).fog_excess_min == 0.8
    assert site.quality["reference"] == "a.jpg"


def test_unknown_rule_is_named(tmp_path):
    from diphorm.core.quality import Rules

    root = write_site(tmp_path / "s", [], extra="[quality.rules]\nfog_min = 0.8\n")
    with pytest.raises(ConfigError, match="quality.rules.fog_min"):
        Rules.from_site(load_site(root))
