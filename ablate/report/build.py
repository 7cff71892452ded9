"""The ablation report: ``report.md``, ``report.json`` and figures under ``<records>/<sweep>/report/``.

``make_report(records, sweep, metrics, analysis=...)`` reads the sweep (refusing unclean
comparisons, see :mod:`ablate.report.load`), applies the sweep's pre-registered analysis
(:mod:`ablate.spec.analysis`): the confirmatory family gets verdicts, Holm-corrected over
that family only; secondary metrics get the same statistics, labelled exploratory, and
no verdict; metrics the study cannot measure (a mode no run trained for, a value every
run shares) are left out with the reason. It states the design's feasibility
(:mod:`ablate.report.design`), whether the analysis equals the one journalled before the
first run, the training's final conditions against the protocol's, puts the
training-time metrics beside the benchmark, draws the figures and writes the three
outputs atomically. Nothing is written when the comparison is refused.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RunDir, json_bytes, replace_dir
from ablate.report import stats
from ablate.report.compare import Comparison, compare
from ablate.report.load import SweepData, read_sweep
from ablate.report.metrics import (
    METRIC_BY_KEY,
    MODES,
    MetricDef,
    all_metric_names,
)
from ablate.spec.analysis import Analysis, analysis_hash
from ablate.spec.record import read_record

__all__ = ["make_report", "report_sweep", "render_markdown"]


def _metric_def(name: str) -> tuple[str, MetricDef]:
    mode, _, key = name.partition(".")
    if mode not in MODES or key not in METRIC_BY_KEY or mode not in METRIC_BY_KEY[key].modes:
        raise UserError(
            f"unknown metric {name!r}; allowed: {', '.join(all_metric_names())}", field="--metric"
        )
    return mode, METRIC_BY_KEY[key]


def _value(run_eval: dict[str, Any], name: str) -> float | None:
    mode, _, key = name.partition(".")
    section = run_eval.get(mode) or {}
    metric = METRIC_BY_KEY.get(key)
    if metric is not None and metric.per_1k_of is not None:
        count, steps = section.get(metric.per_1k_of), section.get("steps")
        return None if count is None or not steps else float(count) / float(steps) * 1000.0
    v = section.get(key)
    return None if v is None else float(v)


def _per_arm_values(sweep: SweepData, name: str) -> dict[str, list[float | None]]:
    return {arm: [_value(r.eval or {}, name) for r in sweep.arm_runs(arm)] for arm in sweep.arms}


def _journal_analysis(records: Path, sweep_name: str) -> Analysis | None:
    from ablate.rundir.analysis_journal import read_journal

    entries = read_journal(Path(records) / sweep_name)
    return Analysis.model_validate(entries[0]["analysis"]) if entries else None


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
    """Build and write the report (report.md, report.html, report.json, figures); returns report.json.

    ``analysis``: the sweep's pre-registered analysis (default: the first one its journal
    recorded, else the default analysis). ``metrics`` replaces its confirmatory family and
    ``baseline`` its baseline; either makes the report exploratory when it changes them.
    """
    from ablate.report.conditions import RunLevels, compare_conditions
    from ablate.report.curves import read_curves
    from ablate.report.preregistration import sweep_design
    from ablate.rundir.analysis_journal import preregistered_entry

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
    base_name = baseline if baseline is not None else analysis.baseline
    family = tuple(dict.fromkeys(metrics)) if metrics else analysis.primary
    for name in family:
        _metric_def(name)
    if metrics and tuple(family) != tuple(analysis.primary):
        deviations.append("the confirmatory family was chosen with --metric, not pre-registered")
    secondary = tuple(m for m in analysis.secondary if m not in family)
    sweep = read_sweep(
        Path(records),
        sweep_name,
        baseline=base_name,
        pool_parent_weights=analysis.pool_parent_weights,
    )
    first = sweep.runs[0]
    base = sweep.arms[0]
    analysis = analysis.model_copy(update={"baseline": base, "primary": family})
    seeds = [r.seed for r in sweep.arm_runs(base)]
    # the record's protocol names its modes; an eval.json section of another mode (an
    # explicit `ablate eval --mode`) is not the study's and is not reported
    protocol_modes = tuple(first.config["evaluation"]["modes"])
    modes_evaluated = [
        m for m in MODES if m in protocol_modes and all(m in (r.eval or {}) for r in sweep.runs)
    ]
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

    # ---- what the study can measure: the training's conditions against the protocol's
    curves = {r.run_id: read_curves(r.dir.telemetry) for r in sweep.runs}
    levels = []
    for r in sweep.runs:
        final = curves[r.run_id].final("curriculum_level")
        levels.append(RunLevels(r.arm, r.config, None if final is None else int(final)))
    conditions = compare_conditions(
        levels, tuple(modes_evaluated), _parent_conditions(Path(records), first.config)
    )
    untrained = {c.mode: c.why_untrained for c in conditions if not c.trained}
    excluded: dict[str, str] = {}
    undefined: dict[str, str] = {}
    values: dict[str, dict[str, list[float]]] = {}
    for name in (*family, *secondary):
        mode = name.partition(".")[0]
        if mode not in protocol_modes:
            undefined[name] = f"not in the protocol (evaluation.modes: {', '.join(protocol_modes)})"
            continue
        if mode not in modes_evaluated:
            undefined[name] = f"not evaluated (no {mode} section in every eval.json)"
            continue
        vals = _per_arm_values(sweep, name)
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
    tested_family = tuple(m for m in family if m in values)

    # ---- the confirmatory family: every other arm against the baseline, Holm over it only
    jobs = [(name, arm) for name in tested_family for arm in sweep.arms[1:]]
    raw = [
        stats.permutation_test(values[n][base], values[n][a], analysis.alternative) for n, a in jobs
    ]
    adjusted = stats.holm(raw) if len(jobs) > 1 else raw
    comparisons = [
        _compare(name, arm, base, values, analysis, adjusted_p=p_adj, n_tests=len(jobs))
        for (name, arm), p_adj in zip(jobs, adjusted, strict=True)
    ]
    # ---- secondary metrics: the same statistics, unadjusted, labelled exploratory, no verdict
    exploratory_rows = [
        _compare(name, arm, base, values, analysis, adjusted_p=None, n_tests=1)
        for name in secondary
        if name in values
        for arm in sweep.arms[1:]
    ]

    # ---- the design these seeds give, and whether the analysis was fixed before the first run
    # a sequential study's design is its looks': the seeds it may use, not the seeds it used
    design_seeds = analysis.sequential.looks[-1] if analysis.sequential else len(seeds)
    feas = sweep_design(analysis, list(sweep.arms), design_seeds, family=tested_family)
    entry = preregistered_entry(sweep.path, [r.run_id for r in sweep.runs])
    a_hash = analysis_hash(analysis)
    if entry is None:
        prereg = {
            "status": "not recorded",
            "text": "no analysis was recorded before the first of these runs started (the runs "
            "were not started by `ablate launch`, or before it journalled analyses)",
        }
    elif entry["analysis_hash"] == a_hash:
        prereg = {
            "status": "equal",
            "text": f"equal to the one recorded before the first of these runs started "
            f"({entry['recorded_utc']})",
        }
    else:
        prereg = {
            "status": "differs",
            "text": f"differs from the one recorded before the first of these runs started "
            f"({entry['recorded_utc']}, `{entry['analysis_hash'][:16]}`)",
        }
        deviations.append(
            "the analysis differs from the one recorded before the first of these runs started"
        )
    if entry is not None:
        prereg["recorded_hash"] = entry["analysis_hash"]
    exploratory_why = []
    if not feas.can_reach_alpha:
        exploratory_why.append(feas.unreachable_line())
    if not tested_family:
        exploratory_why.append("no metric of the confirmatory family can be tested")
    exploratory_why += deviations

    # ---- descriptive rows: every benchmark metric, every arm, intervals in the metric's range
    table = []
    for name in [n for n in all_metric_names() if n.partition(".")[0] in modes_evaluated]:
        vals = _per_arm_values(sweep, name)
        _, mdef = _metric_def(name)
        row: dict[str, Any] = {"metric": name, "arms": {}}
        for arm, vs in vals.items():
            defined = [v for v in vs if v is not None]
            row["arms"][arm] = (
                stats.summarize(defined, analysis.alpha, mdef.bounds).to_dict() if defined else None
            )
            row["arms"][arm] = row["arms"][arm] and {
                **row["arms"][arm],
                "undefined_runs": len(vs) - len(defined),
            }
        table.append(row)

    training = _training_table(sweep, analysis.alpha)
    numerics = _numerics(sweep)
    per_run = [
        {
            "run_id": r.run_id,
            "arm": r.arm,
            "seed": r.seed,
            "config_hash": r.record.config_hash,
            "eval": {n: _value(r.eval or {}, n) for n in all_metric_names()},
            "target_sequence_sha256": (r.eval or {}).get("target_sequence_sha256"),
        }
        for arm in sweep.arms
        for r in sweep.arm_runs(arm)
    ]
    target_hashes = sorted({str(r["target_sequence_sha256"]) for r in per_run})
    out_dir = sweep.path / "report"
    report: dict[str, Any] = {
        "sweep": sweep.name,
        "varied": sweep.varied,
        "arms": list(sweep.arms),
        "baseline": base,
        "seeds": seeds,
        "budget": first.config["budget"],
        "protocol_hash": first.eval["protocol_hash"] if first.eval else None,
        "protocol": first.config["evaluation"],
        "target_sequence_sha256": target_hashes[0] if len(target_hashes) == 1 else target_hashes,
        "alpha": analysis.alpha,
        "analysis": analysis.model_dump(mode="json"),
        "analysis_hash": a_hash,
        "analysis_source": source,
        "preregistration": prereg,
        "design": feas.to_json(),
        "design_lines": feas.lines(),
        "confirmatory": not exploratory_why,
        "exploratory_why": exploratory_why,
        "tested_metrics": list(tested_family),
        "secondary_metrics": list(secondary),
        "multiple_testing": (
            f"Holm over {len(jobs)} tests (the confirmatory family: metrics x arm pairs)"
            if len(jobs) > 1
            else "one confirmatory test, no correction"
        ),
        "excluded": excluded,
        "untested": undefined,
        "conditions": [c.to_json() for c in conditions],
        "numerics": numerics,
        "comparisons": [c.to_dict() for c in comparisons],
        "verdicts": [c.verdict for c in comparisons],
        "exploratory": [c.to_dict() for c in exploratory_rows],
        "table": table,
        "training": training,
        "runs": per_run,
        "skipped": [{"run_id": rid, "arm": a, "why": why} for rid, a, why in sweep.skipped],
        "implied": _implied(sweep, base),
        "figures": [],
    }
    pooled = {h: shas for h, shas in sweep.parent_weights.items() if len(shas) > 1}
    if pooled:  # only where the analysis said so before the runs (read_sweep refuses else)
        report["pooled_parent_weights"] = pooled
    if analysis.sequential is not None:
        from ablate.report.sequential_verdict import sequential_section

        eval_sha = {r.run_id: str((r.eval or {}).get("content_sha256")) for r in sweep.runs}
        section = sequential_section(sweep.path, analysis, eval_sha)
        report["sequential"] = section
        # the journal's decision is the verdict; the fixed-n comparisons stay, labelled
        report["verdicts"] = [section["verdict"]]
    files: dict[str, bytes] = {}
    if figures:
        from ablate.report import figures as fig

        files.update(fig.draw_all(sweep, report))
        report["figures"] = sorted(files)
    markdown_text = render_markdown(report)
    from ablate.report.html import render_html

    html = render_html(report, markdown_text, files)
    # One set, swapped in whole (ablate.io.replace_dir): never a new report.json beside an
    # old report.md; a report equal to the one on disk writes nothing.
    files |= {
        "report.json": json_bytes(report),
        "report.html": html.encode("utf-8"),
        "report.md": markdown_text.encode("utf-8"),
    }
    replace_dir(out_dir, files, what="the report")
    report["out_dir"] = str(out_dir)
    return report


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
    _, mdef = _metric_def(name)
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


def _training_table(sweep: SweepData, alpha: float) -> list[dict[str, Any]]:
    from ablate.report.curves import COUNTERS, CURVE_RANGE, CURVES, read_curves

    curves = {r.run_id: read_curves(r.dir.telemetry) for r in sweep.runs}
    rows = []
    for name, (label, _) in {**CURVES, **COUNTERS}.items():
        per_arm: dict[str, Any] = {}
        for arm in sweep.arms:
            vals = []
            for r in sweep.arm_runs(arm):
                c = curves[r.run_id]
                v = c.total(name) if name in COUNTERS else c.final(name)
                if v is not None and math.isfinite(v):
                    vals.append(v)
            bounds = (0.0, None) if name in COUNTERS else CURVE_RANGE.get(name)
            per_arm[arm] = stats.summarize(vals, alpha, bounds).to_dict() if vals else None
        if all(v is None for v in per_arm.values()):
            continue
        row: dict[str, Any] = {"metric": name, "label": label, "arms": per_arm, "difference": {}}
        base = sweep.arms[0]
        for arm in sweep.arms[1:]:
            bx, by = per_arm.get(base), per_arm.get(arm)
            if bx and by and bx["n"] >= 2 and by["n"] >= 2:
                dbounds = stats.difference_bounds(CURVE_RANGE.get(name))
                row["difference"][arm] = stats.welch(
                    bx["values"], by["values"], alpha, dbounds
                ).to_dict()
        rows.append(row)
    return rows


# --------------------------------------------------------------------------- markdown


def _num(v: float | None, percent: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if percent:
        return f"{100 * v:.1f}%"
    a = abs(v)
    if a != 0 and (a < 0.01 or a >= 1e5):
        return f"{v:.3g}"
    return f"{v:.3f}" if a < 10 else f"{v:.1f}"


def _cell(s: dict[str, Any] | None, percent: bool) -> str:
    if not s:
        return "n/a"
    ci = "" if s["n"] < 2 else f" [{_num(s['ci_low'], percent)}, {_num(s['ci_high'], percent)}]"
    undefined = f" ({s['undefined_runs']} undefined)" if s.get("undefined_runs") else ""
    return f"{_num(s['mean'], percent)}{ci}{undefined}"


def _implied(sweep: SweepData, base: str) -> list[dict[str, Any]]:
    """What the varied field implies for the learner (derived.learner), baseline vs each arm."""
    from ablate.spec.diff import implied_differences

    ref = sweep.arm_runs(base)[0].record.config
    out = []
    for arm in sweep.arms:
        if arm != base:
            other = sweep.arm_runs(arm)[0].record.config
            for d in implied_differences(ref, other, [sweep.varied]):
                out.append({"arm": arm, **d.to_json()})
    return out


def _pairing(r: dict[str, Any]) -> list[str]:
    """The pairing sentence: the one varied field, the seed, and what the field implies."""
    seeds = f"Seeds per arm: {len(r['seeds'])} ({', '.join(map(str, r['seeds']))}); "
    implied = r.get("implied") or []
    if not implied:
        return [
            seeds + f"every pair of runs differs only in `{r['varied']}` and the seed "
            "(checked field by field)."
        ]
    # the blank line ends the paragraph: without it Markdown runs the list into the sentence
    lines = [
        seeds + f"every pair of runs differs in one field, `{r['varied']}`, and the seed "
        f"(checked field by field); `{r['varied']}` implies these differences in the learner "
        "(`derived.learner`, baseline vs arm):",
        "",
    ]
    lines += [f"- {d['what']} (`{d['arm']}`): {d['a']} vs {d['b']}" for d in implied]
    return [*lines, ""]


def _sided(alternative: str, base: str, other: str) -> str:
    if alternative == "two-sided":
        return f"two-sided ({other} - {base})"
    return f"one-sided ({other} - {base} {'>' if alternative == 'greater' else '<'} 0)"


def _parent_conditions(records: Path, config: dict[str, Any]) -> Any:
    """The parent stage's conditions (its record and telemetry under ``records``), or None."""
    from ablate.report.conditions import parent_conditions
    from ablate.report.curves import read_curves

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


NOT_RECORDED = "not recorded"


def _numerics(sweep: Any) -> dict[str, dict[str, int]]:
    """Runs per platform their training and their evaluation computed on (ablate.numerics):
    ``{"trained": {platform: runs}, "evaluated": {platform: runs}}``; files written before
    the platform was recorded count as ``not recorded``."""
    trained: dict[str, int] = {}
    evaluated: dict[str, int] = {}
    for r in sweep.runs:
        t = r.dir.read_status_lenient().numerics or NOT_RECORDED
        e = (r.eval or {}).get("numerics") or NOT_RECORDED
        trained[t] = trained.get(t, 0) + 1
        evaluated[e] = evaluated.get(e, 0) + 1
    return {"trained": dict(sorted(trained.items())), "evaluated": dict(sorted(evaluated.items()))}


def _numerics_lines(r: dict[str, Any]) -> list[str]:
    numerics = r.get("numerics")
    if not numerics:
        return []
    lines = [
        "## Numerics",
        "",
        "The same record and seed give the same bits only on the same platform (CPU "
        "instruction set, numpy, MuJoCo, torch): on another, every run is, in effect, another "
        "seed of the same configuration.",
        "",
    ]
    for what, counts in (("Trained", numerics["trained"]), ("Evaluated", numerics["evaluated"])):
        lines += [f"- {what} on: " + "; ".join(f"{p} ({n} runs)" for p, n in counts.items()) + "."]
    return lines


def _conditions_lines(r: dict[str, Any]) -> list[str]:
    lines = [
        "## Training conditions against the protocol",
        "",
        "Per evaluation mode, the protocol's conditions (`config.evaluation`) against those of the "
        "last curriculum level reached (the final `curriculum_level` of each run's telemetry) and "
        "the last one configured.",
        "",
        "| mode | condition | protocol | last level reached | last level configured |",
        "|---|---|---|---|---|",
    ]
    from ablate.report.conditions import show_condition

    for c in r["conditions"]:
        reached = c["last_reached"]
        idx = c["last_reached_index"]
        for key, value in c["protocol"].items():
            lines.append(
                f"| {c['mode']} | {key} | {show_condition(value)} | "
                + (f"L{idx}: {show_condition(reached[key])}" if reached else "n/a (no telemetry)")
                + f" | L{c['last_configured_index']}: {show_condition(c['last_configured'][key])} |"
            )
    lines.append("")
    for c in r["conditions"]:
        levels = "; ".join(
            f"{arm} {', '.join('?' if lv is None else f'L{lv}' for lv in lvs)}"
            for arm, lvs in c["reached"].items()
        )
        if c["mode"] == r["conditions"][0]["mode"]:
            lines.append(f"- Final levels per run: {levels}.")
        if c["mode"] == r["conditions"][0]["mode"] and c.get("parent"):
            from ablate.report.conditions import ParentConditions

            lines.append(f"- Parent stage: {ParentConditions(**c['parent']).line()}.")
        state = "trained" if c["trained"] else f"not trained: {c['why_untrained']}"
        diffs = "; ".join(c["differences"]) if c["differences"] else "none"
        lines.append(f"- {c['mode']}: {state}. Differences from the protocol: {diffs}.")
        if c["short"]:
            lines.append(
                f"- {c['mode']}: runs that trained on conditions at least as demanding as the "
                f"protocol's (one level met or exceeded every row above): {_coverage(c)}."
            )
    return lines


def _coverage(c: dict[str, Any]) -> str:
    """Per arm, how many runs trained on the protocol's conditions, and what the others lacked."""
    parts = []
    for arm, runs in c["short"].items():
        text = f"{arm} {sum(not keys for keys in runs)} of {len(runs)}"
        lacked = Counter(k for keys in runs for k in keys)
        if lacked:
            text += ", the others short on " + ", ".join(f"{k} {n}" for k, n in lacked.items())
        parts.append(text)
    return "; ".join(parts)


def _beyond_training_lines(r: dict[str, Any]) -> list[str]:
    """A verdict's caveat: runs measured on conditions no level they trained on met."""
    out = []
    for c in r["conditions"]:
        runs = [keys for per_arm in c["short"].values() for keys in per_arm]
        beyond = sum(bool(keys) for keys in runs)
        if not c["trained"] or not beyond:
            continue
        out.append(
            f"- {c['mode']}: {beyond} of {len(runs)} runs never trained on conditions as "
            f"demanding as the protocol's; they are in the test as measured (trained on them: "
            f"{_coverage(c)}; see Training conditions against the protocol)."
        )
    return out


def _permutation_line() -> str:
    from ablate.report.stats import MAX_EXACT_SPLITS, MONTE_CARLO_SEED, MONTE_CARLO_SPLITS

    return (
        f"Permutation and sign-flip p are exact (every split or sign pattern) up to "
        f"{MAX_EXACT_SPLITS:,} of them, beyond that Monte Carlo over {MONTE_CARLO_SPLITS:,} "
        f"random ones (seed {MONTE_CARLO_SEED}), p = (1 + as extreme) / (1 + draws)."
    )


def render_markdown(r: dict[str, Any]) -> str:
    arms = r["arms"]
    base = r["baseline"]
    a = r["analysis"]
    cmp_by = {(c["metric"], c["arm_y"]): c for c in r["comparisons"]}
    exp_by = {(c["metric"], c["arm_y"]): c for c in r["exploratory"]}
    lines = [
        f"# Ablation report: {r['sweep']}",
        "",
        f"Varied field: `{r['varied']}`; arms: {', '.join(f'`{a}`' for a in arms)} (baseline `{base}`).",
        *_pairing(r),
        f"Budget: {r['budget']['n_envs']} envs x {r['budget']['iterations']} iterations x "
        f"{r['budget']['rollout_steps']} steps.",
        f"Evaluation protocol `{str(r['protocol_hash'])[:16]}`: {r['protocol']['n_envs']} env(s) x "
        f"{r['protocol']['steps_per_mode']} steps per mode, "
        f"seed {r['protocol']['seed']}, position threshold {r['protocol']['pos_threshold']} m, displacement "
        f"{r['protocol']['displacement_threshold']} m, timeout {r['protocol']['timeout_steps']} steps, "
        f"support {r['protocol']['support']}.",
        f"Target sequence sha256: `{r['target_sequence_sha256']}`.",
        f"Analysis `{r['analysis_hash'][:16]}` (from {r['analysis_source']}): "
        f"{r['preregistration']['text']}.",
        f"Confirmatory family: {', '.join(f'`{m}`' for m in a['primary'])}; alpha {a['alpha']:g}, "
        f"{_sided(a['alternative'], base, arms[1] if len(arms) == 2 else 'each arm')}; secondary "
        f"(exploratory, no verdict): {', '.join(f'`{m}`' for m in r['secondary_metrics']) or 'none'}.",
        "",
        "## Verdict",
        "",
    ]
    if r["exploratory_why"]:
        lines += [f"**Exploratory:** {why}." for why in r["exploratory_why"]] + [""]
    n_est = sum(c["established"] for c in r["comparisons"])
    if r.get("sequential"):
        from ablate.report.sequential_verdict import markdown_lines

        lines += [f"- {v}" for v in r["verdicts"]] + [""] + markdown_lines(r["sequential"])
        lines.append("Fixed-n statistics of the same data (not the verdict) follow.")
        lines.append("")
    elif r["comparisons"]:
        lines += [
            f"{n_est} of {len(r['comparisons'])} confirmatory differences established at "
            f"n={len(r['seeds'])} seeds per arm.",
            "",
        ]
    if r.get("sequential"):
        pass
    elif r["verdicts"]:
        lines += [f"- {v}" for v in r["verdicts"]]
    else:
        lines.append("- No metric of the confirmatory family could be tested.")
    lines += _beyond_training_lines(r)
    lines += [
        f"- Children of parent config `{h[:12]}` pooled across {len(shas)} parent checkpoints "
        f"({', '.join(f'`{x[:12]}`' for x in shas)}), as the analysis pre-registered "
        "(`pool_parent_weights: true`)."
        for h, shas in (r.get("pooled_parent_weights") or {}).items()
    ]
    lines += [
        f"- {m}: left out, the study cannot measure it: {why}." for m, why in r["excluded"].items()
    ]
    # one line per reason: a protocol without walking leaves out every walking metric alike
    by_reason: dict[str, list[str]] = {}
    for m, why in r["untested"].items():
        by_reason.setdefault(why, []).append(m)
    lines += [f"- {', '.join(ms)}: {why}." for why, ms in by_reason.items()]
    lines += [
        "",
        f"Tests: {r['multiple_testing']}; secondary metrics are not corrected and get no verdict. "
        f'"Established" needs the permutation p (Holm-adjusted over the family) to be at most '
        f"alpha = {r['alpha']} and Welch's interval to exclude 0 on the pre-registered side. "
        f"{_permutation_line()}",
        "",
        "## Design",
        "",
    ]
    lines += [f"- {line}" for line in r["design_lines"]]
    lines += [
        "",
        "## Benchmark (Table II, with 95% t-intervals over seeds, clipped to the metric's range)",
        "",
    ]
    head = ["Metric"] + [f"{x}" for x in arms]
    for x in arms[1:]:
        head += [
            f"{x} - {base} [Welch 95% CI]",
            "permutation p (adj.)",
            "Hedges' g",
            f"P({x} better)",
        ]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    current_mode = None
    for row in r["table"]:
        mode, _, key = row["metric"].partition(".")
        mdef = METRIC_BY_KEY[key]
        if mode != current_mode:
            lines.append(f"| *{mode.capitalize()} evaluation:* " + "| " * (len(head) - 1) + "|")
            current_mode = mode
        cells = [mdef.label] + [_cell(row["arms"].get(x), mdef.percent) for x in arms]
        for x in arms[1:]:
            c = cmp_by.get((row["metric"], x))
            e = exp_by.get((row["metric"], x))
            if c is None and e is None:
                note = "(left out)" if row["metric"] in r["excluded"] else "(not tested)"
                cells += [note, "", "", ""]
                continue
            w = (c or e)["welch"]  # type: ignore[index]
            p = (
                f"{_num(c['decision_p'])} ({_num(c['permutation_p_adjusted'])})"
                if c
                else f"{_num(e['decision_p'])} (exploratory)"  # type: ignore[index]
            )
            cells += [
                f"{_num(w['difference'], mdef.percent)} [{_num(w['ci_low'], mdef.percent)}, {_num(w['ci_high'], mdef.percent)}]",
                p,
                _num((c or e)["hedges_g"]),  # type: ignore[index]
                _num((c or e)["probability_of_improvement"]),  # type: ignore[index]
            ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [""] + _conditions_lines(r)
    numerics_lines = _numerics_lines(r)
    if numerics_lines:
        lines += ["", *numerics_lines]
    lines += ["", "## Training-time metrics of the same runs", ""]
    if r["training"]:
        head = ["Metric"] + list(arms) + [f"{x} - {base} [Welch 95% CI]" for x in arms[1:]]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in r["training"]:
            cells = [row["label"]] + [_cell(row["arms"].get(x), False) for x in arms]
            for x in arms[1:]:
                d = row["difference"].get(x)
                cells.append(
                    f"{_num(d['difference'])} [{_num(d['ci_low'])}, {_num(d['ci_high'])}]"
                    if d
                    else "n/a"
                )
            lines.append("| " + " | ".join(cells) + " |")
        lines += [
            "",
            "Where a training-time difference and the benchmark difference point different ways, the "
            "training metric is the one to distrust: it is measured on each run's own curriculum level.",
        ]
    else:
        lines.append("No training telemetry found.")
    every = r["comparisons"] + r["exploratory"]
    if every:
        lines += [
            "",
            "## Paired and resampling checks",
            "",
            "| Metric | arms | role | observed difference | sign-flip p (paired by seed) "
            "| bootstrap 95% CI (approximate) |",
            "|---|---|---|---|---|---|",
        ]
        for c in every:
            boot = c["bootstrap_ci"]
            role = "confirmatory" if c in r["comparisons"] else "exploratory"
            lines.append(
                f"| {c['metric']} | {c['arm_y']} vs {c['arm_x']} | {role} | {_num(c['welch']['difference'])} "
                f"| {_num(c['sign_flip_p'])} (min {_num(c['min_sign_flip_p'])}) "
                f"| {'n < 10: not given' if boot is None else f'[{_num(boot[0])}, {_num(boot[1])}]'} |"
            )
    lines += ["", "## Per-seed values", ""]
    # one column per run (arm, seed), one row per metric: readable with many metrics
    runs = r["runs"]
    lines += [
        "| metric | " + " | ".join(f"{run['arm']} s{run['seed']}" for run in runs) + " |",
        "|" + "---|" * (len(runs) + 1),
    ]
    for row in r["table"]:
        name = row["metric"]
        percent = METRIC_BY_KEY[name.partition(".")[2]].percent
        lines.append(
            f"| {name} | " + " | ".join(_num(run["eval"].get(name), percent) for run in runs) + " |"
        )
    lines += ["", "Runs: " + ", ".join(f"`{run['run_id']}`" for run in runs) + "."]
    if r["skipped"]:
        lines += [
            "",
            "Not compared: " + ", ".join(f"{s['run_id']} ({s['why']})" for s in r["skipped"]) + ".",
        ]
    if r["figures"]:
        lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in r["figures"]]
    return "\n".join(lines) + "\n"
