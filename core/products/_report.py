"""The report for the authorities: one HTML file and one PDF per period, from plain inputs.

:class:`ReportContent` holds what the report says — site and period, cameras, figures (PNG
paths with captions), tables (DataFrames or lists of dicts), alerts, data gaps with their
reasons, the method and its uncertainties — so the report can be built from the store by the
monitoring run, or from any other source. The PDF is drawn with matplotlib (``PdfPages``,
A4 portrait), so no other tool is needed; the HTML links the figures relative to its folder.
"""

from __future__ import annotations

import datetime as dt
import html
import os
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["ReportContent", "write_report"]

_A4 = (8.27, 11.69)


@dataclass
class ReportContent:
    """What the report contains (everything optional but the title).

    Attributes
    ----------
    title, site, period : str
        Headline, site name, period text (e.g. ``"2023-10-10 → 2023-11-08 (UTC)"``).
    summary : str
        A paragraph for the reader in a hurry.
    cameras : list of dict
        One dict per camera (id, model, image size, GSD…), shown as a table.
    figures : list of (caption, path)
        PNG figures (maps, curves, violins, comparisons).
    tables : list of (title, DataFrame or list of dict)
        ROI statistics, phases, RTS comparison…
    alerts : list of dict
        Alert dicts (:func:`~diphorm.core.analysis.evaluate_roi_warning`).
    gaps : list of dict
        Data gaps: ``date_from, date_to, reason``.
    method, uncertainties : str
        Plain text (paragraphs separated by blank lines).
    """

    title: str
    site: str = ""
    period: str = ""
    summary: str = ""
    cameras: list = field(default_factory=list)
    figures: list = field(default_factory=list)
    tables: list = field(default_factory=list)
    alerts: list = field(default_factory=list)
    gaps: list = field(default_factory=list)
    method: str = ""
    uncertainties: str = ""
    generated_utc: str = field(default_factory=lambda: dt.datetime.now(
        dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"))


def _records(table) -> tuple[list, list]:
    """(columns, rows of strings) of a DataFrame or a list of dicts."""
    import math

    if hasattr(table, "to_dict"):
        recs = table.to_dict("records")
        cols = list(table.columns)
    else:
        recs = list(table)
        cols = list(dict.fromkeys(k for r in recs for k in r))

    def fmt(v):
        if v is None:
            return ""
        if isinstance(v, float):
            return "" if math.isnan(v) else (f"{v:.3g}" if abs(v) < 1e-2 and v != 0
                                             else f"{v:.2f}")
        if hasattr(v, "strftime"):
            return v.strftime("%Y-%m-%d %H:%M")
        return str(v)

    return cols, [[fmt(r.get(c)) for c in cols] for r in recs]


def _short(t) -> str:
    return str(t or "").replace("T", " ").replace(":00Z", "").replace("Z", "")


def _alert_rows(alerts) -> list[dict]:
    """One row per alert: date, ROI (or the collapse), level, the reason and the forecast."""
    from ..analysis import alert_reason

    rows = []
    forecasts = any(a.get("forecast") for a in alerts)
    for a in alerts:
        row = {"time (UTC)": _short(a.get("time_utc")), "ROI": a.get("roi"),
               "level": a.get("level"), "previous": a.get("previous_level"),
               "reason": a.get("reason") or alert_reason(a)}
        if forecasts:                     # the forecast columns only when there is one
            f = a.get("forecast") or {}
            ci = f.get("ci95_utc") or ["", ""]
            row["failure forecast (UTC)"] = _short(f.get("t_failure_utc", ""))
            row["95 % interval"] = f"{_short(ci[0])} – {_short(ci[1])}" if ci[0] else ""
        rows.append(row)
    return rows


def _html_table(table) -> str:
    cols, rows = _records(table)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(v)}</td>" for v in r) + "</tr>"
                   for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _paragraphs(text: str) -> str:
    return "".join(f"<p>{html.escape(p.strip())}</p>" for p in text.split("\n\n") if p.strip())


def _write_html(path: Path, c: ReportContent) -> Path:
    parts = [f"<h1>{html.escape(c.title)}</h1>",
             f"<p class='meta'>{html.escape(c.site)} · {html.escape(c.period)} · generated "
             f"{html.escape(c.generated_utc)}</p>"]
    if c.summary:
        parts += ["<h2>Summary</h2>", _paragraphs(c.summary)]
    if c.alerts:
        parts += ["<h2>Alerts</h2>", _html_table(_alert_rows(c.alerts))]
    if c.cameras:
        parts += ["<h2>Cameras</h2>", _html_table(c.cameras)]
    for cap, fig in c.figures:
        rel = os.path.relpath(Path(fig).resolve(), path.parent.resolve())
        parts.append(f"<figure><img src='{html.escape(Path(rel).as_posix())}' "
                     f"alt='{html.escape(cap)}'><figcaption>{html.escape(cap)}</figcaption>"
                     "</figure>")
    for title, table in c.tables:
        parts += [f"<h2>{html.escape(title)}</h2>", _html_table(table)]
    parts += ["<h2>Data gaps</h2>",
              _html_table(c.gaps) if c.gaps else "<p>No gap in the period.</p>"]
    if c.method:
        parts += ["<h2>Method</h2>", _paragraphs(c.method)]
    if c.uncertainties:
        parts += ["<h2>Uncertainties</h2>", _paragraphs(c.uncertainties)]
    style = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;font-size:90%;margin:0.5em 0}"
             "td,th{border:1px solid #bbb;padding:2px 6px}th{background:#eee}"
             "img{max-width:100%}figcaption{font-size:90%;color:#555}.meta{color:#555}")
    doc = (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>"
           f"{html.escape(c.title)}</title><style>{style}</style></head><body>"
           + "\n".join(parts) + "</body></html>\n")
    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    tmp.write_text(doc, encoding="utf-8")
    os.replace(tmp, path)
    return path


class _PdfWriter:
    """Flows headings, paragraphs, tables and figures onto A4 pages."""

    def __init__(self, pdf, header: str):
        self.pdf = pdf
        self.header = header
        self.page = 0
        self.fig = None
        self.y = 0.0

    def _new_page(self):
        from ._figures import new_figure

        self.flush()
        self.fig = new_figure(*_A4, layout=None)   # axes placed by hand
        self.page += 1
        header = self.header if len(self.header) <= 120 else self.header[:119] + "…"
        self.fig.text(0.07, 0.975, header, fontsize=7, color="#666", va="top")
        self.fig.text(0.93, 0.975, f"page {self.page}", fontsize=7, color="#666", va="top",
                      ha="right")
        self.y = 0.94

    def flush(self):
        if self.fig is not None:
            self.pdf.savefig(self.fig)
            self.fig = None

    def _need(self, h: float):
        if self.fig is None or self.y - h < 0.05:
            self._new_page()

    def heading(self, text: str, size: float = 13):
        # a long title wraps inside the text width (about 95 characters at 9 pt)
        for line in textwrap.wrap(text, max(20, int(95 * 9 / size))):
            self._need(0.06)
            self.fig.text(0.07, self.y, line, fontsize=size, weight="bold", va="top")
            self.y -= 0.018 * size / 10 + 0.012

    def paragraph(self, text: str, size: float = 9):
        for para in [p for p in text.split("\n\n") if p.strip()]:
            for line in textwrap.wrap(" ".join(para.split()), 105):
                self._need(0.016)
                self.fig.text(0.07, self.y, line, fontsize=size, va="top")
                self.y -= 0.0155
            self.y -= 0.008

    def table(self, table, max_rows: int = 40):
        cols, rows = _records(table)
        if not cols:
            return
        for start in range(0, max(1, len(rows)), max_rows):
            chunk = rows[start:start + max_rows] or [[""] * len(cols)]
            h = 0.018 * (len(chunk) + 1)
            self._need(h + 0.01)
            ax = self.fig.add_axes([0.07, self.y - h, 0.86, h])
            ax.axis("off")
            # column widths in proportion to their longest text, filling the text width
            lens = [max([len(str(c))] + [len(r[k]) for r in chunk]) + 2
                    for k, c in enumerate(cols)]
            t = ax.table(cellText=chunk, colLabels=cols, loc="upper left", cellLoc="left",
                         colWidths=[v / sum(lens) for v in lens])
            t.auto_set_font_size(False)
            t.set_fontsize(max(4.5, min(7.5, 7.5 * 110 / sum(lens))))
            for (r, _), cell in t.get_celld().items():
                if r == 0:
                    cell.set_facecolor("#eeeeee")
            self.y -= h + 0.02

    def figure(self, path, caption: str):
        from matplotlib.image import imread

        img = imread(str(path))
        h_in = 6.9 * img.shape[0] / img.shape[1]
        h = min(0.62, h_in / _A4[1])
        self._need(h + 0.04)
        w = min(0.86, h * _A4[1] * img.shape[1] / img.shape[0] / _A4[0])
        ax = self.fig.add_axes([0.07 + (0.86 - w) / 2, self.y - h, w, h])
        ax.imshow(img)
        ax.axis("off")
        self.y -= h + 0.008
        self.fig.text(0.5, self.y, caption, fontsize=8, style="italic", ha="center", va="top")
        self.y -= 0.03


def _write_pdf(path: Path, c: ReportContent) -> Path:
    from matplotlib.backends.backend_pdf import PdfPages

    tmp = path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")
    try:
        with PdfPages(tmp, metadata={"Title": c.title, "Creator": "DIPHORM"}) as pdf:
            w = _PdfWriter(pdf, f"{c.title} — {c.site} — {c.period}")
            w._new_page()
            w.heading(c.title, 18)
            w.paragraph(f"{c.site}\n\n{c.period}\n\ngenerated {c.generated_utc}", 10)
            if c.summary:
                w.heading("Summary")
                w.paragraph(c.summary)
            if c.alerts:
                w.heading("Alerts")
                w.table(_alert_rows(c.alerts))
            if c.cameras:
                w.heading("Cameras")
                w.table(c.cameras)
            for cap, fig in c.figures:
                w.figure(fig, cap)
            for title, table in c.tables:
                w.heading(title, 11)
                w.table(table)
            w.heading("Data gaps", 11)
            if c.gaps:
                w.table(c.gaps)
            else:
                w.paragraph("No gap in the period.")
            if c.method:
                w.heading("Method", 11)
                w.paragraph(c.method)
            if c.uncertainties:
                w.heading("Uncertainties", 11)
                w.paragraph(c.uncertainties)
            w.flush()
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_report(out_dir, content: ReportContent, name: str = "report") -> dict:
    """Write ``<name>.html`` and ``<name>.pdf`` into ``out_dir`` → ``{"html": …, "pdf": …}``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for cap, fig in content.figures:
        if not Path(fig).is_file():
            from ..errors import InputError

            raise InputError(f"report figure not found: {fig} ({cap})")
    return {"html": _write_html(out / f"{name}.html", content),
            "pdf": _write_pdf(out / f"{name}.pdf", content)}
