"""The report (HTML + PDF) from plain inputs."""

from __future__ import annotations

import pandas as pd
import pytest

from diphorm.core.products import ReportContent, new_figure, save_figure, write_report


def _figure(path):
    fig = new_figure(6, 3)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1, 2], [0, 1, 4])
    return save_figure(fig, path)


def test_report_html_and_pdf(tmp_path):
    fig = _figure(tmp_path / "figs" / "curve.png")
    stats = pd.DataFrame({"roi": ["ROI1", "ROI2"], "mean_mm": [12.345, 0.004],
                          "azimuth_deg": [181.2, float("nan")]})
    alert = {"roi": "ROI2", "time_utc": "2023-11-01T10:30:00Z", "level": "alert",
             "previous_level": "attention", "velocity_mm_d": 6.1, "acceleration_mm_d2": 0.8,
             "forecast": {"t_failure_utc": "2023-11-05T00:00:00Z",
                          "ci95_utc": ["2023-11-04T00:00:00Z", "2023-11-06T12:00:00Z"]}}
    content = ReportContent(
        title="Monthly report", site="Synthetic landslide", period="2023-10 (UTC)",
        summary="The central zone <b> moved 12 mm.", cameras=[{"id": "cam1", "size": "800×534"}],
        figures=[("Cumulative displacement of the ROIs", fig)], tables=[("ROI statistics",
                                                                         stats)],
        alerts=[alert], gaps=[{"date_from": "2023-10-28", "date_to": "2023-10-29",
                               "reason": "rain"}],
        method="DIC on daily photos.\n\nProjection on the depth map.",
        uncertainties="1σ per vector from the correlation; " * 30)
    out = write_report(tmp_path / "report", content)
    text = out["html"].read_text()
    assert "src='../figs/curve.png'" in text                            # relative link
    assert "&lt;b&gt;" in text                                          # escaped
    assert "ROI2" in text and "2023-11-05 00:00" in text and "rain" in text
    assert "12.35" in text
    pdf = out["pdf"].read_bytes()
    assert pdf.startswith(b"%PDF") and len(pdf) > 5000
    import re

    assert len(re.findall(rb"/Type\s*/Page[^s]", pdf)) >= 2       # title page + figure


def test_missing_figure_is_a_user_error(tmp_path):
    from diphorm.core.errors import InputError

    with pytest.raises(InputError, match="not found"):
        write_report(tmp_path, ReportContent(title="x", figures=[("map", tmp_path / "no.png")]))


def test_the_alerts_table_says_why(tmp_path):
    """Each alert's reason: the threshold its velocity reached (a non-significant
    acceleration does not count), a collapse with its area, dates and the new scan."""
    from diphorm.core.analysis import WarningThresholds, alert_reason, evaluate_roi_warning

    th = WarningThresholds()
    # 6 mm/day for 10 days: above the alert threshold (5), below the alarm one (15)
    days = pd.date_range("2023-10-01", periods=21, freq="12h", tz="UTC")
    alert = evaluate_roi_warning("ROI2", days, [3.0 * k for k in range(21)], th)
    assert alert["level"] == "alert"
    assert alert_reason(alert) == "velocity 6.00 mm/day ≥ 5 (alert)"
    flat = evaluate_roi_warning("ROI6", days, [0.0] * 21, th)
    assert alert_reason(flat).startswith("below every threshold")
    collapse = {"kind": "collapse", "roi": "collapse", "level": "alarm", "nodes": 12,
                "time_utc": "2023-10-29T10:30:00Z",
                "collapse": {"time_before_utc": "2023-10-27T09:30:00Z",
                             "time_after_utc": "2023-10-29T10:30:00Z", "area_px": 900,
                             "world": {"area_m2": 1117.5}}}
    why = alert_reason(collapse)
    assert "1118 m²" in why and "2023-10-27" in why and "2023-10-29" in why
    assert "12 nodes" in why and "new scan" in why and len(why) < 70   # fits an A4 table
    out = write_report(tmp_path, ReportContent(title="r", alerts=[alert, collapse]))
    text = out["html"].read_text()
    assert "<th>reason</th>" in text and "velocity 6.00 mm/day" in text and "1118 m²" in text
