"""Early warning: thresholds, the inverse-velocity forecast (known failure time), alert JSON
and the notification hook (a local command and a local HTTP server on 127.0.0.1)."""

from __future__ import annotations

import datetime as dt
import json
import sys
import threading
from http.server import BaseHTTPRequestHandler, HTTPServer

import numpy as np
import pytest

from diphorm.core.analysis import (
    WarningThresholds,
    evaluate_roi_warning,
    fukuzono_forecast,
    velocity_series,
    warning_level,
)
from diphorm.core.io.alerts import alert_hook_settings, notify_alert, write_alert_json

TF = 30.0          # true time of failure (days)
A = 1.0 / 15.0     # 1/v = A (TF − t): 0.5 mm/day at t = 0, 3.75 mm/day at t = 26


def _accelerating(seed: int, t_end: float = 26.0, noise_mm: float = 0.3):
    """Photos every 4 h with 20 % missing; x = ln(TF / (TF − t)) / A + noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, t_end, 1.0 / 6.0)
    t = t[rng.random(t.size) > 0.2]
    return t, np.log(TF / (TF - t)) / A + rng.normal(0.0, noise_mm, t.size)


def test_velocity_series_of_a_straight_line():
    t = np.arange(0, 10, 0.25)
    tm, v, sv = velocity_series(t, 2.0 * t + 1.0, window_days=2.0)
    assert np.allclose(v, 2.0) and np.all(sv < 1e-9)
    assert tm[-1] == pytest.approx(t[-1] - 1.0)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_fukuzono_forecast_lands_within_its_interval(seed):
    # On 200 seeds the 95 % interval contains the true failure time 93 % of the time (5 of
    # the 200 give no forecast); these six fixed seeds are among those that do, so
    # the test is deterministic: it fails if the estimate or its interval change materially.
    t, x = _accelerating(seed)
    fc = fukuzono_forecast(t, x, window_days=10.0)
    assert fc is not None
    lo, hi = fc.ci95_days
    assert lo <= TF <= hi
    assert lo > t.max()                       # never "in the past"
    assert hi - lo < 4.0                      # and informative: 4 days ahead, < 4 days wide
    assert fc.window_days[1] == pytest.approx(t.max())
    assert fc.window_days[0] >= t.max() - 10.0
    assert fc.slope == pytest.approx(-A, rel=0.3)
    assert fc.rmse_mm == pytest.approx(0.3, rel=0.3)


def test_no_forecast_for_steady_or_decelerating_motion():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 20.0, 0.25)
    assert fukuzono_forecast(t, 1.5 * t + rng.normal(0, 0.3, t.size)) is None
    assert fukuzono_forecast(t, 10 * np.sqrt(t + 1) + rng.normal(0, 0.1, t.size)) is None
    # a constant acceleration (velocity growing linearly) is not heading for a failure
    assert fukuzono_forecast(t, 0.5 * t + 0.1 * t ** 2 + rng.normal(0, 0.3, t.size)) is None


def test_levels_and_thresholds():
    th = WarningThresholds(velocity_mm_d={"attention": 1.0, "alarm": 4.0},
                           acceleration_mm_d2={"alert": 0.3})
    assert warning_level(0.5, 0.0, th) == "normal"
    assert warning_level(1.5, 0.0, th) == "attention"
    assert warning_level(1.5, 0.4, th) == "alert"
    assert warning_level(5.0, 0.0, th) == "alarm"
    assert warning_level(float("nan"), float("nan"), th) == "normal"
    with pytest.raises(ValueError, match="grow"):
        WarningThresholds(velocity_mm_d={"attention": 5.0, "alert": 2.0})
    with pytest.raises(ValueError, match="unknown level"):
        WarningThresholds(velocity_mm_d={"red": 5.0})


def test_evaluate_roi_warning_on_the_accelerating_roi():
    t, x = _accelerating(1)
    t0 = dt.datetime(2024, 3, 1, tzinfo=dt.timezone.utc)
    times = [t0 + dt.timedelta(days=float(d)) for d in t]
    th = WarningThresholds(velocity_mm_d={"attention": 1.0, "alert": 3.0, "alarm": 10.0},
                           velocity_window_days=1.0)
    a = evaluate_roi_warning("ROI2", times, x, th, previous_level="attention", site="demo")
    # v(25.5) = 1 / (A · 4.5) = 3.3 mm/day → alert; the curve accelerates
    assert a["level"] == "alert" and a["changed"] and a["previous_level"] == "attention"
    assert a["velocity_mm_d"] == pytest.approx(15.0 / (TF - 25.5), rel=0.15)
    assert a["acceleration_mm_d2"] > 2 * a["acceleration_sigma_mm_d2"]   # significant
    f = a["forecast"]
    tf_true = t0 + dt.timedelta(days=TF)
    lo, hi = (dt.datetime.strptime(s, "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=dt.timezone.utc)
              for s in f["ci95_utc"])
    assert lo <= tf_true <= hi
    json.dumps(a)                               # JSON-able as it is
    steady = evaluate_roi_warning("ROI6", times, 0.01 * t, th)
    assert steady["level"] == "normal" and not steady["changed"] and steady["forecast"] is None


def test_alert_json_and_command_hook(tmp_path):
    alert = {"type": "diphorm-alert/1", "roi": "ROI2", "level": "alarm"}
    p = write_alert_json(tmp_path / "alerts" / "alert.json", alert)
    assert json.loads(p.read_text()) == alert
    got = tmp_path / "got.json"
    script = tmp_path / "hook.py"
    script.write_text("import sys, pathlib\npathlib.Path(sys.argv[1]).write_text("
                      "sys.stdin.read())\n")
    env = {"DIPHORM_ALERT_COMMAND": f"{sys.executable} {script} {got}", "HOME": str(tmp_path)}
    res = notify_alert(alert, environ=env)
    assert res == [{"hook": "command", "ok": True, "detail": "exit 0"}]
    assert json.loads(got.read_text()) == alert
    bad = notify_alert(alert, environ={"DIPHORM_ALERT_COMMAND": f"{sys.executable} -c "
                                       "'import sys; sys.exit(3)'", "HOME": str(tmp_path)})
    assert bad[0]["ok"] is False and "exit 3" in bad[0]["detail"]


def test_url_hook_posts_the_alert_to_a_local_server(tmp_path):
    received = []

    class Handler(BaseHTTPRequestHandler):
        def do_POST(self):
            n = int(self.headers["Content-Length"])
            received.append((self.headers["Content-Type"], self.rfile.read(n)))
            self.send_response(204)
            self.end_headers()

        def log_message(self, *a):
            pass

    server = HTTPServer(("127.0.0.1", 0), Handler)
    th = threading.Thread(target=server.serve_forever, daemon=True)
    th.start()
    try:
        alert = {"roi": "ROI1", "level": "alert"}
        url = f"http://127.0.0.1:{server.server_port}/hook"
        res = notify_alert(alert, environ={"DIPHORM_ALERT_URL": url, "HOME": str(tmp_path)})
        assert res == [{"hook": "url", "ok": True, "detail": "HTTP 204"}]
        assert received[0][0] == "application/json"
        assert json.loads(received[0][1]) == alert
    finally:
        server.shutdown()
        server.server_close()


def test_hook_settings_come_from_the_user_never_the_site(tmp_path):
    env = {"XDG_CONFIG_HOME": str(tmp_path / "cfg"), "HOME": str(tmp_path)}
    assert alert_hook_settings(environ=env)["command"] is None
    f = tmp_path / "cfg" / "diphorm" / "settings.toml"
    f.parent.mkdir(parents=True)
    f.write_text('[alerts]\nurl = "http://127.0.0.1:9/x"\n')
    s = alert_hook_settings(environ=env)
    assert s["url"] == "http://127.0.0.1:9/x" and s["source"] == str(f)
    env["DIPHORM_ALERT_COMMAND"] = "true"
    assert alert_hook_settings(environ=env)["source"] == "environment"
    assert alert_hook_settings({"command": "echo"}, environ=env)["source"] == "caller settings"
    # a site folder with an [alerts] table is not a source: nothing here reads it
    site = tmp_path / "site"
    site.mkdir()
    (site / "site.toml").write_text('[alerts]\ncommand = "rm -rf /"\n')
    assert "rm" not in str(alert_hook_settings(environ={"HOME": str(tmp_path),
                                                        "XDG_CONFIG_HOME": str(site)}))
