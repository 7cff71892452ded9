"""A report's files: ``report.md``, ``report.html``, ``report.json`` and figures, written as one set."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ablate.io import json_bytes, replace_dir
from ablate.report.html import render_html
from ablate.report.json_view import report_json
from ablate.report.load import SweepData
from ablate.report.markdown import render_markdown
from ablate.report.model import Report


def write_report(report: Report, sweep: SweepData, *, figures: bool = True) -> Report:
    """Draw the figures (from ``sweep``'s telemetry and the report), render every view and
    write them under ``<sweep>/report/``; returns the report naming its figures."""
    files: dict[str, bytes] = {}
    if figures:
        from ablate.report import figures as fig

        files.update(fig.draw_all(sweep, report))
        report = dataclasses.replace(report, figures=tuple(sorted(files)))
    markdown_text = render_markdown(report)
    html = render_html(report, markdown_text, files)
    # One set, swapped in whole (ablate.io.replace_dir): never a new report.json beside an
    # old report.md; a report equal to the one on disk writes nothing.
    files |= {
        "report.json": json_bytes(report_json(report)),
        "report.html": html.encode("utf-8"),
        "report.md": markdown_text.encode("utf-8"),
    }
    replace_dir(report_dir(sweep), files, what="the report")
    return report


def report_dir(sweep: SweepData) -> Path:
    """Where a sweep's report lives: ``<records>/<sweep>/report/``."""
    return sweep.path / "report"
