"""Fixtures of the acquisition tests."""

from __future__ import annotations

import pytest
from acq_helpers import write_site


@pytest.fixture
def make_site(tmp_path):
    def make(sources, extra=""):
        from diphorm.core.site import load_site

        return load_site(write_site(tmp_path / "site", sources, extra))
    return make
