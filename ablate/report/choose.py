"""Which analysis a report applies: the sweep file's, else the journal's, else the default.

``--metric`` and ``--baseline`` may replace the confirmatory family and the baseline; each
change from the pre-registered analysis is a deviation, and a deviation makes the report
exploratory.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ablate.report.eval_values import checked_metric
from ablate.spec.analysis import Analysis


@dataclass(frozen=True)
class AnalysisChoice:
    """The analysis to apply and what the command line changed of it."""

    analysis: Analysis  # as given (its baseline and family not yet replaced)
    source: str  # where it came from, as the report's header says it
    baseline: str | None  # the baseline arm asked for; None: the sweep's first varied value
    family: tuple[str, ...]  # the confirmatory family, checked names
    secondary: tuple[str, ...]  # the analysis' secondary metrics outside the family
    deviations: tuple[str, ...]  # how the command line departs from the pre-registration


def _journal_analysis(records: Path, sweep_name: str) -> Analysis | None:
    from ablate.rundir.analysis_journal import read_journal

    entries = read_journal(Path(records) / sweep_name)
    return Analysis.model_validate(entries[0]["analysis"]) if entries else None


def choose_analysis(
    records: Path,
    sweep_name: str,
    metrics: list[str] | None = None,
    *,
    baseline: str | None = None,
    analysis: Analysis | None = None,
) -> AnalysisChoice:
    """The analysis of ``make_report``'s arguments; refuses (``--metric``) an unknown metric."""
    deviations: list[str] = []
    source = "the sweep file"
    if analysis is None:
        analysis = _journal_analysis(records, sweep_name)
        source = "the analysis journal"
    if analysis is None:
        analysis, source = Analysis(), "the default analysis (none given)"
    if baseline is not None and analysis.baseline is not None and baseline != analysis.baseline:
        deviations.append(
            f"baseline {baseline} given on the command line, not the pre-registered {analysis.baseline}"
        )
    family = tuple(dict.fromkeys(metrics)) if metrics else analysis.primary
    for name in family:
        checked_metric(name)
    if metrics and tuple(family) != tuple(analysis.primary):
        deviations.append("the confirmatory family was chosen with --metric, not pre-registered")
    return AnalysisChoice(
        analysis=analysis,
        source=source,
        baseline=baseline if baseline is not None else analysis.baseline,
        family=family,
        secondary=tuple(m for m in analysis.secondary if m not in family),
        deviations=tuple(deviations),
    )
