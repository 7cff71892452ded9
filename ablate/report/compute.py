"""A sweep's report as data: the pre-registered analysis applied to its compared runs.

The confirmatory family gets verdicts, Holm-corrected over that family only; secondary
metrics get the same statistics, labelled exploratory, and no verdict; metrics the study
cannot measure (a mode no run trained for, a value every run shares) are left out with
the reason. Beside them: the design's feasibility (:mod:`ablate.report.design`), whether
the analysis equals the one journalled before the first run, the training's final
conditions against the protocol's, and the training-time metrics. Nothing is written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.report import stats
from ablate.report.choose import AnalysisChoice
from ablate.report.compare import Comparison, compare
from ablate.report.conditions import (
    ModeConditions,
    ParentConditions,
    RunLevels,
    compare_conditions,
)
from ablate.report.curves import read_curves
from ablate.report.eval_values import checked_metric, metric_value, per_arm_values
from ablate.report.load import SweepData
from ablate.report.metrics import MODES, all_metric_names
from ablate.report.model import (
    ArmImplication,
    BenchmarkCell,
    BenchmarkRow,
    Numerics,
    Preregistration,
    Report,
    RunValues,
    SkippedRun,
)
from ablate.report.training import training_table
from ablate.spec.analysis import Analysis, analysis_hash
from ablate.spec.record import read_record

NOT_RECORDED = "not recorded"


def compute_report(records: Path, sweep: SweepData, choice: AnalysisChoice) -> Report:
    """The report of ``sweep`` (as :func:`ablate.report.load.read_sweep` read it from
    ``records``) under ``choice``; refuses (``--metric``) a family metric the runs lack."""
    from ablate.report.preregistration import sweep_design
    from ablate.rundir.analysis_journal import preregistered_entry

    family, secondary = choice.family, choice.secondary
    deviations = list(choice.deviations)
    first = sweep.runs[0]
    base = sweep.arms[0]
    analysis = choice.analysis.model_copy(update={"baseline": base, "primary": family})
    seeds = tuple(r.seed for r in sweep.arm_runs(base))
    # the record's protocol names its modes; an eval.json section of another mode (an
    # explicit `ablate eval --mode`) is not the study's and is not reported
    protocol_modes = tuple(first.config["evaluation"]["modes"])
    modes_evaluated = [
        m for m in MODES if m in protocol_modes and all(m in (r.eval or {}) for r in sweep.runs)
    ]
    _check_family_evaluated(family, protocol_modes, modes_evaluated, sweep.name)

    # ---- what the study can measure: the training's conditions against the protocol's
    conditions = _conditions(records, sweep, modes_evaluated)
    values, excluded, undefined = _measurable(
        sweep, (*family, *secondary), protocol_modes, modes_evaluated, conditions
    )
    tested_family = tuple(m for m in family if m in values)
    comparisons, exploratory_rows = _tests(sweep, values, tested_family, secondary, analysis)

    # ---- the design these seeds give, and whether the analysis was fixed before the first run
    # a sequential study's design is its looks': the seeds it may use, not the seeds it used
    design_seeds = analysis.sequential.looks[-1] if analysis.sequential else len(seeds)
    feas = sweep_design(analysis, list(sweep.arms), design_seeds, family=tested_family)
    entry = preregistered_entry(sweep.path, [r.run_id for r in sweep.runs])
    a_hash = analysis_hash(analysis)
    prereg = _preregistration(entry, a_hash)
    if prereg.status == "differs":
        deviations.append(
            "the analysis differs from the one recorded before the first of these runs started"
        )
    exploratory_why = []
    if not feas.can_reach_alpha:
        exploratory_why.append(feas.unreachable_line())
    if not tested_family:
        exploratory_why.append("no metric of the confirmatory family can be tested")
    exploratory_why += deviations

    runs = _run_values(sweep)
    table = _benchmark_table(sweep, modes_evaluated, analysis.alpha)
    training = training_table(sweep, analysis.alpha)
    numerics = _numerics(sweep)
    implied = _implied(sweep, base)
    sequential = _sequential(sweep, analysis)
    # a sequential study's verdict is the journal's decision; the fixed-n comparisons stay
    verdicts = (
        (sequential["verdict"],)
        if sequential is not None
        else tuple(c.verdict for c in comparisons)
    )
    return Report(
        sweep=sweep.name,
        varied=sweep.varied,
        arms=tuple(sweep.arms),
        baseline=base,
        seeds=seeds,
        budget=first.config["budget"],
        protocol_hash=first.eval["protocol_hash"] if first.eval else None,
        protocol=first.config["evaluation"],
        target_sequences=tuple(sorted({str(r.target_sequence_sha256) for r in runs})),
        analysis=analysis,
        analysis_hash=a_hash,
        analysis_source=choice.source,
        preregistration=prereg,
        design=feas,
        exploratory_why=tuple(exploratory_why),
        tested_metrics=tested_family,
        secondary_metrics=secondary,
        excluded=excluded,
        untested=undefined,
        conditions=tuple(conditions),
        numerics=numerics,
        comparisons=comparisons,
        verdicts=verdicts,
        exploratory=exploratory_rows,
        table=table,
        training=training,
        runs=runs,
        skipped=tuple(SkippedRun(rid, a, why) for rid, a, why in sweep.skipped),
        implied=implied,
        # only where the analysis said so before the runs (read_sweep refuses else)
        pooled_parent_weights={h: s for h, s in sweep.parent_weights.items() if len(s) > 1},
        sequential=sequential,
    )


def _conditions(records: Path, sweep: SweepData, modes: list[str]) -> list[ModeConditions]:
    """Per evaluated mode, the protocol's conditions against the levels the runs trained on."""
    levels = []
    for r in sweep.runs:
        final = read_curves(r.dir.telemetry).final("curriculum_level")
        levels.append(RunLevels(r.arm, r.config, None if final is None else int(final)))
    parent = _parent_conditions(Path(records), sweep.runs[0].config)
    return compare_conditions(levels, tuple(modes), parent)


def _measurable(
    sweep: SweepData,
    names: tuple[str, ...],
    protocol_modes: tuple[str, ...],
    modes_evaluated: list[str],
    conditions: list[ModeConditions],
) -> tuple[dict[str, dict[str, list[float]]], dict[str, str], dict[str, str]]:
    """Of ``names``: metric -> arm -> per-seed values of those the study can test; metric ->
    why the study cannot measure it (excluded); metric -> why it is undefined (untested)."""
    untrained = {c.mode: c.why_untrained for c in conditions if not c.trained}
    excluded: dict[str, str] = {}
    undefined: dict[str, str] = {}
    values: dict[str, dict[str, list[float]]] = {}
    for name in names:
        mode = name.partition(".")[0]
        if mode not in protocol_modes:
            undefined[name] = f"not in the protocol (evaluation.modes: {', '.join(protocol_modes)})"
            continue
        if mode not in modes_evaluated:
            undefined[name] = f"not evaluated (no {mode} section in every eval.json)"
            continue
        vals = per_arm_values(sweep, name)
        missing = sum(v is None for vs in vals.values() for v in vs)
        if missing:
            undefined[name] = (
                f"undefined in {missing} run(s) (e.g. no validated reach to time); not tested"
            )
            continue
        if mode in untrained:
            excluded[name] = str(untrained[mode])
            continue
        flat = [float(v) for vs in vals.values() for v in vs]  # type: ignore[arg-type]
        reason = _constant_reason(sweep, name, flat)
        if reason is not None:
            excluded[name] = reason
            continue
        values[name] = {a: [float(v) for v in vs] for a, vs in vals.items()}  # type: ignore[arg-type]
    return values, excluded, undefined


def _tests(
    sweep: SweepData,
    values: dict[str, dict[str, list[float]]],
    family: tuple[str, ...],
    secondary: tuple[str, ...],
    analysis: Analysis,
) -> tuple[tuple[Comparison, ...], tuple[Comparison, ...]]:
    """The confirmatory comparisons (every other arm against the baseline, Holm over the
    family only) and the exploratory ones (secondary metrics: unadjusted, no verdict)."""
    base = sweep.arms[0]
    jobs = [(name, arm) for name in family for arm in sweep.arms[1:]]
    raw = [
        stats.permutation_test(values[n][base], values[n][a], analysis.alternative) for n, a in jobs
    ]
    adjusted = stats.holm(raw) if len(jobs) > 1 else raw
    comparisons = tuple(
        _compare(name, arm, base, values, analysis, adjusted_p=p_adj, n_tests=len(jobs))
        for (name, arm), p_adj in zip(jobs, adjusted, strict=True)
    )
    exploratory = tuple(
        _compare(name, arm, base, values, analysis, adjusted_p=None, n_tests=1)
        for name in secondary
        if name in values
        for arm in sweep.arms[1:]
    )
    return comparisons, exploratory


def _run_values(sweep: SweepData) -> tuple[RunValues, ...]:
    """Every compared run (arm, then seed order) with each benchmark metric's value."""
    return tuple(
        RunValues(
            run_id=r.run_id,
            arm=r.arm,
            seed=r.seed,
            config_hash=r.record.config_hash,
            eval={n: metric_value(r.eval or {}, n) for n in all_metric_names()},
            target_sequence_sha256=(r.eval or {}).get("target_sequence_sha256"),
        )
        for arm in sweep.arms
        for r in sweep.arm_runs(arm)
    )


def _sequential(sweep: SweepData, analysis: Analysis) -> dict[str, Any] | None:
    """A sequential study's section, from the looks its launch journalled; None: fixed n."""
    if analysis.sequential is None:
        return None
    from ablate.report.sequential_verdict import sequential_section

    eval_sha = {r.run_id: str((r.eval or {}).get("content_sha256")) for r in sweep.runs}
    return sequential_section(sweep.path, analysis, eval_sha)


def _check_family_evaluated(
    family: tuple[str, ...],
    protocol_modes: tuple[str, ...],
    modes_evaluated: list[str],
    sweep_name: str,
) -> None:
    for name in family:
        mode = name.partition(".")[0]
        if mode not in protocol_modes:
            raise UserError(
                f"metric {name} needs the {mode} mode, which the runs' protocol does not evaluate "
                f"(evaluation.modes: {', '.join(protocol_modes)})",
                field="--metric",
            )
        if mode not in modes_evaluated:
            raise UserError(
                f"metric {name} needs the {mode} evaluation, which not every run has; "
                f"run `ablate eval {sweep_name}`",
                field="--metric",
            )


def _constant_reason(sweep: SweepData, name: str, values: list[float]) -> str | None:
    """Why a metric cannot differ between the arms here: every run of every arm gave one value."""
    if len(set(values)) != 1:
        return None
    mode, _, key = name.partition(".")
    v = values[0]
    if key == "timeout_rate" and v == 0:
        timeout = sweep.runs[0].config["evaluation"]["timeout_steps"]
        falls = sum(int((r.eval or {}).get(mode, {}).get("falls") or 0) for r in sweep.runs)
        return (
            f"0 in every run: no target reached the {timeout}-step timeout, every target ended "
            f"by a reach or a fall first ({falls} falls in all); the protocol produced no timeout to compare"
        )
    return f"every run of every arm gave {v:g}: no spread the arms could differ in"


def _compare(
    name: str,
    arm: str,
    base: str,
    values: dict[str, dict[str, list[float]]],
    analysis: Analysis,
    *,
    adjusted_p: float | None,
    n_tests: int,
) -> Comparison:
    _, mdef = checked_metric(name)
    return compare(
        name,
        values[name][base],
        values[name][arm],
        arm_x=base,
        arm_y=arm,
        higher_is_better=mdef.higher_is_better,
        paired=True,  # one seed set is enforced, and arm_runs sorts by seed
        alpha=analysis.alpha,
        adjusted_p=adjusted_p,
        n_metrics=n_tests,
        alternative=analysis.alternative,
        bounds=mdef.bounds,
    )


def _preregistration(entry: dict[str, Any] | None, a_hash: str) -> Preregistration:
    """The applied analysis (hash ``a_hash``) against the journal's entry before the first run."""
    if entry is None:
        return Preregistration(
            status="not recorded",
            text="no analysis was recorded before the first of these runs started (the runs "
            "were not started by `ablate launch`, or before it journalled analyses)",
        )
    if entry["analysis_hash"] == a_hash:
        return Preregistration(
            status="equal",
            text=f"equal to the one recorded before the first of these runs started "
            f"({entry['recorded_utc']})",
            recorded_hash=entry["analysis_hash"],
        )
    return Preregistration(
        status="differs",
        text=f"differs from the one recorded before the first of these runs started "
        f"({entry['recorded_utc']}, `{entry['analysis_hash'][:16]}`)",
        recorded_hash=entry["analysis_hash"],
    )


def _benchmark_table(
    sweep: SweepData, modes_evaluated: list[str], alpha: float
) -> tuple[BenchmarkRow, ...]:
    """Every benchmark metric of the evaluated modes, every arm, intervals in the metric's range."""
    table = []
    for name in [n for n in all_metric_names() if n.partition(".")[0] in modes_evaluated]:
        _, mdef = checked_metric(name)
        arms: dict[str, BenchmarkCell | None] = {}
        for arm, vs in per_arm_values(sweep, name).items():
            defined = [v for v in vs if v is not None]
            arms[arm] = (
                BenchmarkCell(stats.summarize(defined, alpha, mdef.bounds), len(vs) - len(defined))
                if defined
                else None
            )
        table.append(BenchmarkRow(metric=name, arms=arms))
    return tuple(table)


def _implied(sweep: SweepData, base: str) -> tuple[ArmImplication, ...]:
    """What the varied field implies for the learner (derived.learner), baseline vs each arm."""
    from ablate.spec.diff import implied_differences

    ref = sweep.arm_runs(base)[0].record.config
    out = []
    for arm in sweep.arms:
        if arm != base:
            other = sweep.arm_runs(arm)[0].record.config
            for d in implied_differences(ref, other, [sweep.varied]):
                out.append(ArmImplication(arm, d))
    return tuple(out)


def _parent_conditions(records: Path, config: dict[str, Any]) -> ParentConditions | None:
    """The parent stage's conditions (its record and telemetry under ``records``), or None."""
    from ablate.report.conditions import parent_conditions

    stage = [t for t in config.get("transfer") or [] if t.get("parent")]
    if not stage:
        return None
    run = RunDir(Path(records) / Path(stage[0]["checkpoint"]).parent.parent)
    try:
        parent = read_record(run.record)
    except UserError:
        return None  # not under this records dir: the differences say where its record is
    if parent.config_hash != stage[0]["parent"]:
        return None  # another parent in its place: not the one the children name
    final = (
        read_curves(run.telemetry).final("curriculum_level") if run.telemetry.is_file() else None
    )
    return parent_conditions(
        f"{run.path.parent.name}/{run.path.name}",
        parent.config.model_dump(mode="json"),
        None if final is None else int(final),
        branch=stage[0]["branch"],
        frozen=bool(stage[0]["frozen"]),
        frozen_actions=str(stage[0].get("frozen_actions", "sample")),
    )


def _numerics(sweep: SweepData) -> Numerics:
    """Runs per platform their training and their evaluation computed on (ablate.numerics);
    files written before the platform was recorded count as ``not recorded``."""
    trained: dict[str, int] = {}
    evaluated: dict[str, int] = {}
    for r in sweep.runs:
        t = r.dir.read_status_lenient().numerics or NOT_RECORDED
        e = (r.eval or {}).get("numerics") or NOT_RECORDED
        trained[t] = trained.get(t, 0) + 1
        evaluated[e] = evaluated.get(e, 0) + 1
    return Numerics(
        trained=dict(sorted(trained.items())), evaluated=dict(sorted(evaluated.items()))
    )
