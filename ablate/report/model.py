"""The ablation report as data: what :func:`ablate.report.compute.compute_report` finds.

Every view (``report.md``, ``report.html``, ``report.json``, the figures) is rendered from
one :class:`Report`; no view reads a run or computes a statistic. Values are as the
statistics give them (a NaN stays a NaN here; the JSON view writes it as null).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ablate.report.compare import Comparison
from ablate.report.conditions import ModeConditions
from ablate.report.design import Feasibility
from ablate.report.stats import ArmSummary, WelchResult
from ablate.spec.analysis import Analysis
from ablate.spec.diff import ImpliedDifference


@dataclass(frozen=True)
class Preregistration:
    """The applied analysis against the one journalled before the first run."""

    status: str  # "not recorded", "equal" or "differs"
    text: str  # the clause the report's header ends with
    recorded_hash: str | None = None  # the journalled analysis' hash; None: none journalled


@dataclass(frozen=True)
class BenchmarkCell:
    """One arm's summary of one benchmark metric over the runs where it is defined."""

    summary: ArmSummary
    undefined_runs: int  # runs of the arm where the metric is undefined (left out of summary)


@dataclass(frozen=True)
class BenchmarkRow:
    """One benchmark metric (``MODE.KEY``), every arm; an arm maps to None where no run defines it."""

    metric: str
    arms: Mapping[str, BenchmarkCell | None]


@dataclass(frozen=True)
class TrainingRow:
    """One training-time series (its final value, or a counter's total), every arm."""

    metric: str
    label: str
    arms: Mapping[str, ArmSummary | None]  # None: no run of the arm has a finite value
    difference: Mapping[str, WelchResult]  # other arm -> it minus the baseline (n >= 2 both)


@dataclass(frozen=True)
class RunValues:
    """One compared run and its value of every benchmark metric (None: undefined)."""

    run_id: str
    arm: str
    seed: int | None
    config_hash: str
    eval: Mapping[str, float | None]
    target_sequence_sha256: str | None


@dataclass(frozen=True)
class SkippedRun:
    """A run under the sweep that is not compared, and why."""

    run_id: str
    arm: str
    why: str


@dataclass(frozen=True)
class ArmImplication:
    """What the varied field implies for the learner of one arm against the baseline's."""

    arm: str
    difference: ImpliedDifference


@dataclass(frozen=True)
class Numerics:
    """Runs per numerics platform (``ablate.numerics``) their training and evaluation ran on."""

    trained: Mapping[str, int]
    evaluated: Mapping[str, int]


@dataclass(frozen=True)
class Report:
    """One sweep's report. Arms are baseline first; per-run sequences are in arm, then seed order."""

    sweep: str
    varied: str  # the dotted path of the one varied field
    arms: tuple[str, ...]
    baseline: str
    seeds: tuple[int | None, ...]  # the baseline arm's seeds (every arm has the same set)
    budget: Mapping[str, Any]  # the first run's config.budget, as JSON
    protocol_hash: str | None
    protocol: Mapping[str, Any]  # the first run's config.evaluation, as JSON
    target_sequences: tuple[str, ...]  # the distinct target-sequence sha256s, sorted
    analysis: Analysis  # as applied: its baseline and confirmatory family resolved
    analysis_hash: str
    analysis_source: str  # where the analysis came from, as the header says it
    preregistration: Preregistration
    design: Feasibility
    exploratory_why: tuple[str, ...]  # empty: the verdicts are confirmatory
    tested_metrics: tuple[str, ...]  # the confirmatory family's metrics that were tested
    secondary_metrics: tuple[str, ...]
    excluded: Mapping[str, str]  # metric -> why the study cannot measure it
    untested: Mapping[str, str]  # metric -> why it is undefined or not evaluated
    conditions: tuple[ModeConditions, ...]
    numerics: Numerics
    comparisons: tuple[Comparison, ...]  # the confirmatory family x the other arms, Holm over it
    verdicts: tuple[str, ...]
    exploratory: tuple[Comparison, ...]  # secondary metrics: unadjusted, no verdict
    table: tuple[BenchmarkRow, ...]  # every benchmark metric of the modes evaluated
    training: tuple[TrainingRow, ...]
    runs: tuple[RunValues, ...]
    skipped: tuple[SkippedRun, ...]
    implied: tuple[ArmImplication, ...]
    figures: tuple[str, ...] = ()  # file names of the figures, beside the report files
    # parent config hash -> the checkpoints its children were bound to, where there are several
    pooled_parent_weights: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    sequential: dict[str, Any] | None = None  # a sequential study's section, as JSON

    @property
    def alpha(self) -> float:
        return self.analysis.alpha

    @property
    def confirmatory(self) -> bool:
        return not self.exploratory_why

    @property
    def multiple_testing(self) -> str:
        """How the confirmatory tests are corrected, in one clause."""
        n = len(self.comparisons)
        if n > 1:
            return f"Holm over {n} tests (the confirmatory family: metrics x arm pairs)"
        return "one confirmatory test, no correction"
