"""The synthetic site's truth labels follow the paper's scale (1 unusable … 5 good)."""

from __future__ import annotations

import numpy as np
import pytest

from diphorm.core.synthetic._weather import rate

MOVING = np.ones(100, bool)


def _info(day=1.0, glare=0.0, shaded=0.0, sun_el=30.0):
    shadow = np.zeros(100)
    shadow[: int(round(shaded * 100))] = 1.0
    return dict(day=day, glare=glare, sun_el=sun_el, shadow=shadow, ndots=np.ones(100))


def _cond(**kw):
    c = dict(weather="overcast", fog_m=None, rain=0.0, snow_cover=0.0, obstruction=None)
    c.update(kw)
    return c


@pytest.mark.parametrize("cond, info, want", [
    (_cond(), _info(), (5, "ok")),
    (_cond(rain=0.4), _info(), (1, "rain")),                  # Fig. 4: rain
    (_cond(snow_cover=1.0), _info(), (1, "snow")),            # snow
    (_cond(snow_cover=0.3), _info(), (2, "snow")),            # patchy melting snow
    (_cond(fog_m=300.0), _info(), (1, "fog")),                # fog
    (_cond(fog_m=600.0), _info(), (3, "haze")),               # light fog: graded down
    (_cond(fog_m=1800.0), _info(), (4, "haze")),
    (_cond(weather="clear"), _info(glare=0.5), (1, "glare")),  # glare
    (_cond(weather="clear"), _info(glare=0.1), (4, "glare")),
    (_cond(), _info(day=0.01), (1, "darkness")),              # darkness
    (_cond(), _info(day=0.2), (4, "darkness")),               # twilight, lifted by exposure
    (_cond(obstruction=12), _info(), (1, "obstruction")),     # an object in the image
    (_cond(weather="clear"), _info(shaded=0.5), (2, "shadow")),   # Fig. 5: large shadows
    (_cond(weather="clear"), _info(shaded=0.2), (3, "shadow")),   # slight shadows
    (_cond(weather="clear"), _info(shaded=0.02), (5, "ok")),
    (_cond(rain=0.5, obstruction=3), _info(), (1, "obstruction")),  # ties: the order
])
def test_paper_scale(cond, info, want):
    rating, reason, _ = rate(cond, info, MOVING)
    assert (rating, reason) == want
