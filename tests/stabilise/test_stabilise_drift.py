"""Drift warnings: a steady turn over days fires, random shakes never do."""

import datetime as dt

import numpy as np
import pytest

from diphorm.core.errors import ConfigError
from diphorm.core.stabilise import DriftLimits, drift_warnings

F_PX = 24.0 / 22.3 * 1600  # the medium sample site's camera
T0 = dt.datetime(2023, 10, 10, 5, 30, tzinfo=dt.timezone.utc)


def shakes(rng, n):
    """Per-photo camera rotations (°) drawn like the site generator's (core/synthetic/_weather.py):
    mostly |N(0, 0.12)| px, one photo in eight 0.5–3 px, in a random direction, plus a roll."""
    big = rng.random(n) < 0.125
    amp = np.where(big, rng.uniform(0.5, 3.0, n), np.abs(rng.normal(0, 0.12, n)))
    ang = rng.uniform(0, 2 * np.pi, n)
    roll = rng.normal(0.0, 0.3 * amp / 800.0)
    return np.degrees(np.column_stack([-np.sin(ang) * amp / F_PX, np.cos(ang) * amp / F_PX,
                                       roll]))


def series(rng, days=30, per_day=7, drift_deg_per_day=(0.0, 0.0, 0.0)):
    times = [T0 + dt.timedelta(days=d, hours=1.5 * k) for d in range(days)
             for k in range(per_day)]
    a = shakes(rng, len(times))
    t_days = np.array([(t - T0).total_seconds() / 86400 for t in times])
    a += t_days[:, None] * np.asarray(drift_deg_per_day)[None, :]
    return [(t, {"model": "rotation", "params": {"rx_deg": r[0], "ry_deg": r[1],
                                                  "rz_deg": r[2]}}) for t, r in zip(times, a)]


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_drift_of_001_deg_per_day_fires(rng, axis):
    drift = [0.0, 0.0, 0.0]
    drift[axis] = 0.01
    w = drift_warnings(series(rng, days=10, drift_deg_per_day=drift))
    assert len(w) == 1
    assert ("tilt", "pan", "roll")[axis] in w[0] and "+0.01" in w[0] and "recalibrate" in w[0]


def test_random_shakes_never_fire(rng):
    # 100 steady records of 30 days × 7 photos with the generator's shakes (up to 3 px)
    for _ in range(100):
        assert drift_warnings(series(rng)) == []


def test_short_records_are_not_judged(rng):
    assert drift_warnings(series(rng, days=2, drift_deg_per_day=(0.05, 0, 0))) == []
    assert drift_warnings(series(rng, days=5, drift_deg_per_day=(0.05, 0, 0)),
                          DriftLimits(drift_min_days=7)) == []


def test_models_without_angles_drift_in_px(rng):
    times = [T0 + dt.timedelta(days=d) for d in range(20)]
    rows = [(t, {"model": "translation", "du_centre_px": 0.3 * d + rng.normal(0, 0.05),
                 "dv_centre_px": rng.normal(0, 0.05)}) for d, t in enumerate(times)]
    w = drift_warnings(rows)
    assert len(w) == 1 and "along x" in w[0] and "px/day" in w[0]


def test_bad_limits_name_the_key():
    with pytest.raises(ConfigError, match="stabilise.drift_deg_per_day"):
        DriftLimits(drift_deg_per_day=0)
