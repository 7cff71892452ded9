"""The ablation report: ``report.md``, ``report.html``, ``report.json`` and figures under
``<records>/<sweep>/report/``.

``make_report(records, sweep, metrics, analysis=...)`` chooses the analysis
(:mod:`ablate.report.choose`), reads the sweep (refusing unclean comparisons, see
:mod:`ablate.report.load`), computes the report as data (:mod:`ablate.report.compute`)
and writes its views atomically (:mod:`ablate.report.write`). Nothing is written when the
comparison is refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ablate.report.choose import choose_analysis
from ablate.report.compute import compute_report
from ablate.report.json_view import report_json
from ablate.report.load import read_sweep
from ablate.report.write import report_dir, write_report
from ablate.spec.analysis import Analysis

__all__ = ["make_report", "report_sweep"]


def report_sweep(
    records: Path, target: str, metrics: list[str] | None = None, *, baseline: str | None = None
) -> dict[str, Any]:
    """:func:`make_report` for a sweep named by its name or its YAML (``ablate report SWEEP``).

    Where the sweep file is found, its pre-registered analysis is the one applied (its
    baseline resolved: the first varied value unless it names one); else the journal's.
    """
    from ablate.spec.sweep import named_sweep

    name, sweep = named_sweep(target)
    analysis = sweep.analysis if sweep is not None else None
    return make_report(records, name, metrics, baseline=baseline, analysis=analysis)


def make_report(
    records: Path,
    sweep_name: str,
    metrics: list[str] | None = None,
    *,
    baseline: str | None = None,
    analysis: Analysis | None = None,
    figures: bool = True,
) -> dict[str, Any]:
    """Build and write the report (report.md, report.html, report.json, figures); returns
    report.json's document with ``out_dir``, the folder written.

    ``analysis``: the sweep's pre-registered analysis (default: the first one its journal
    recorded, else the default analysis). ``metrics`` replaces its confirmatory family and
    ``baseline`` its baseline; either makes the report exploratory when it changes them.
    """
    choice = choose_analysis(records, sweep_name, metrics, baseline=baseline, analysis=analysis)
    sweep = read_sweep(
        Path(records),
        sweep_name,
        baseline=choice.baseline,
        pool_parent_weights=choice.analysis.pool_parent_weights,
    )
    report = write_report(compute_report(records, sweep, choice), sweep, figures=figures)
    return {**report_json(report), "out_dir": str(report_dir(sweep))}
