"""The ablation report: ``report.md``, ``report.json`` and figures under ``<records>/<sweep>/report/``.

``make_report(records, sweep, metrics)`` reads the sweep (refusing unclean comparisons,
see :mod:`ablate.report.load`), compares every non-baseline arm to the baseline on the
benchmark metrics of ``eval.json`` (Holm-corrected over all tests), puts the
training-time metrics of the same runs beside them, draws the figures and writes the
three outputs atomically. Nothing is written when the comparison is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import atomic_write_json, atomic_write_text
from ablate.report import stats
from ablate.report.load import SweepData, read_sweep

MODES = ("standing", "walking")


@dataclass(frozen=True)
class MetricDef:
    key: str  # field of one mode in eval.json
    label: str  # Table II's row name
    higher_is_better: bool
    percent: bool = False
    modes: tuple[str, ...] = MODES


BENCHMARK_METRICS: tuple[MetricDef, ...] = (
    MetricDef("validated_reach_rate", "Validated reach rate", True, percent=True),
    MetricDef("position_only_rate", "Position-only rate", True, percent=True),
    MetricDef("mean_time_to_reach_steps", "Avg. time-to-reach (steps)", False),
    MetricDef("validated_per_1k_steps", "Validated / 1K steps", True),
    MetricDef("timeout_rate", "Timeout rate", False, percent=True),
    MetricDef("mean_displacement_m", "Avg. displacement (m)", True),
    MetricDef("arm_action_magnitude", "Arm action magnitude", True),
    MetricDef("falls", "Falls", False),
    MetricDef(
        "velocity_tracking_error_xy_mps", "Velocity tracking error (m/s)", False, modes=("walking",)
    ),
)
METRIC_BY_KEY = {m.key: m for m in BENCHMARK_METRICS}
# Tested by default: the rates and speeds the paper's finding rests on.
DEFAULT_TESTED = tuple(
    f"{mode}.{key}"
    for mode in MODES
    for key in (
        "validated_reach_rate",
        "mean_time_to_reach_steps",
        "validated_per_1k_steps",
        "timeout_rate",
    )
)


def all_metric_names() -> list[str]:
    return [f"{mode}.{m.key}" for mode in MODES for m in BENCHMARK_METRICS if mode in m.modes]


def _metric_def(name: str) -> tuple[str, MetricDef]:
    mode, _, key = name.partition(".")
    if mode not in MODES or key not in METRIC_BY_KEY or mode not in METRIC_BY_KEY[key].modes:
        raise UserError(
            f"unknown metric {name!r}; allowed: {', '.join(all_metric_names())}", field="--metric"
        )
    return mode, METRIC_BY_KEY[key]


def _value(run_eval: dict[str, Any], name: str) -> float | None:
    mode, _, key = name.partition(".")
    v = (run_eval.get(mode) or {}).get(key)
    return None if v is None else float(v)


def _per_arm_values(sweep: SweepData, name: str) -> dict[str, list[float | None]]:
    return {arm: [_value(r.eval or {}, name) for r in sweep.arm_runs(arm)] for arm in sweep.arms}


def make_report(
    records: Path,
    sweep_name: str,
    metrics: list[str] | None = None,
    *,
    baseline: str | None = None,
    alpha: float = 0.05,
    figures: bool = True,
) -> dict[str, Any]:
    """Build and write the report (report.md, report.html, report.json, figures); returns report.json."""
    tested = list(dict.fromkeys(metrics)) if metrics else list(DEFAULT_TESTED)
    for name in tested:
        _metric_def(name)
    sweep = read_sweep(Path(records), sweep_name, baseline=baseline)
    first = sweep.runs[0]
    base = sweep.arms[0]
    seeds = [r.seed for r in sweep.arm_runs(base)]
    modes_evaluated = [m for m in MODES if all(m in (r.eval or {}) for r in sweep.runs)]
    for name in tested:
        if name.partition(".")[0] not in modes_evaluated:
            raise UserError(
                f"metric {name} needs the {name.partition('.')[0]} evaluation, which not every run has; "
                f"run `ablate eval {sweep_name} --mode both`",
                field="--metric",
            )

    # ---- the tests: every non-baseline arm against the baseline, Holm over all of them
    undefined: dict[str, str] = {}
    jobs: list[tuple[str, str, list[float], list[float]]] = []
    for name in tested:
        vals = _per_arm_values(sweep, name)
        if any(v is None for vs in vals.values() for v in vs):
            missing = sum(v is None for vs in vals.values() for v in vs)
            undefined[name] = (
                f"undefined in {missing} run(s) (e.g. no validated reach to time); not tested"
            )
            continue
        for arm in sweep.arms[1:]:
            jobs.append((name, arm, [float(v) for v in vals[base]], [float(v) for v in vals[arm]]))  # type: ignore[arg-type]
    raw = [stats.permutation_test(x, y) for _, _, x, y in jobs]
    adjusted = stats.holm(raw) if len(jobs) > 1 else raw
    comparisons = []
    for (name, arm, x, y), p_adj in zip(jobs, adjusted, strict=True):
        _, mdef = _metric_def(name)
        comparisons.append(
            stats.compare(
                name,
                x,
                y,
                arm_x=base,
                arm_y=arm,
                higher_is_better=mdef.higher_is_better,
                paired=True,  # one seed set is enforced, and arm_runs sorts by seed
                alpha=alpha,
                adjusted_p=p_adj,
                n_metrics=len(jobs),
            )
        )

    # ---- descriptive rows: every benchmark metric, every arm
    table = []
    for name in [n for n in all_metric_names() if n.partition(".")[0] in modes_evaluated]:
        vals = _per_arm_values(sweep, name)
        row: dict[str, Any] = {"metric": name, "arms": {}}
        for arm, vs in vals.items():
            defined = [v for v in vs if v is not None]
            row["arms"][arm] = stats.summarize(defined, alpha).to_dict() if defined else None
            row["arms"][arm] = row["arms"][arm] and {
                **row["arms"][arm],
                "undefined_runs": len(vs) - len(defined),
            }
        table.append(row)

    training = _training_table(sweep, alpha)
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
        "alpha": alpha,
        "tested_metrics": tested,
        "multiple_testing": (
            f"Holm over {len(jobs)} tests (metrics x arm pairs)"
            if len(jobs) > 1
            else "one test, no correction"
        ),
        "untested": undefined,
        "comparisons": [c.to_dict() for c in comparisons],
        "verdicts": [c.verdict for c in comparisons],
        "table": table,
        "training": training,
        "runs": per_run,
        "skipped": [{"run_id": rid, "arm": a, "why": why} for rid, a, why in sweep.skipped],
        "figures": [],
    }
    files: dict[str, bytes] = {}
    if figures:
        from ablate.report import figures as fig

        files.update(fig.draw_all(sweep, report))
        report["figures"] = sorted(files)
    # Figures, then report.json, then report.md last: a report.md on disk means a complete report.
    for fname, data in files.items():
        from ablate.io import atomic_write_bytes

        atomic_write_bytes(out_dir / fname, data)
    atomic_write_json(out_dir / "report.json", report)
    markdown_text = render_markdown(report)
    from ablate.report.html import render_html

    atomic_write_text(out_dir / "report.html", render_html(report, markdown_text, files))
    atomic_write_text(out_dir / "report.md", markdown_text)
    report["out_dir"] = str(out_dir)
    return report


def _training_table(sweep: SweepData, alpha: float) -> list[dict[str, Any]]:
    from ablate.report.curves import COUNTERS, CURVES, read_curves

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
            per_arm[arm] = stats.summarize(vals, alpha).to_dict() if vals else None
        if all(v is None for v in per_arm.values()):
            continue
        row: dict[str, Any] = {"metric": name, "label": label, "arms": per_arm, "difference": {}}
        base = sweep.arms[0]
        for arm in sweep.arms[1:]:
            bx, by = per_arm.get(base), per_arm.get(arm)
            if bx and by and bx["n"] >= 2 and by["n"] >= 2:
                row["difference"][arm] = stats.welch(bx["values"], by["values"], alpha).to_dict()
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


def render_markdown(r: dict[str, Any]) -> str:
    arms = r["arms"]
    base = r["baseline"]
    cmp_by = {(c["metric"], c["arm_y"]): c for c in r["comparisons"]}
    lines = [
        f"# Ablation report: {r['sweep']}",
        "",
        f"Varied field: `{r['varied']}`; arms: {', '.join(f'`{a}`' for a in arms)} (baseline `{base}`).",
        f"Seeds per arm: {len(r['seeds'])} ({', '.join(map(str, r['seeds']))}); every pair of runs differs only in "
        f"`{r['varied']}` and the seed (checked field by field).",
        f"Budget: {r['budget']['n_envs']} envs x {r['budget']['iterations']} iterations x "
        f"{r['budget']['rollout_steps']} steps.",
        f"Evaluation protocol `{str(r['protocol_hash'])[:16]}`: {r['protocol']['steps_per_mode']} steps per mode, "
        f"seed {r['protocol']['seed']}, position threshold {r['protocol']['pos_threshold']} m, displacement "
        f"{r['protocol']['displacement_threshold']} m, timeout {r['protocol']['timeout_steps']} steps, "
        f"support {r['protocol']['support']}.",
        f"Target sequence sha256: `{r['target_sequence_sha256']}`.",
        "",
        "## Verdict",
        "",
    ]
    n_est = sum(c["established"] for c in r["comparisons"])
    if r["comparisons"]:
        seeds = len(r["seeds"])
        lines += [
            f"{n_est} of {len(r['comparisons'])} tested differences established at n={seeds} seeds per arm.",
            "",
        ]
    if r["verdicts"]:
        lines += [f"- {v}" for v in r["verdicts"]]
    else:
        lines.append("- No metric could be tested.")
    lines += [f"- {m}: {why}." for m, why in r["untested"].items()]
    lines += [
        "",
        f'Tests: {r["multiple_testing"]}. "Established" needs Welch\'s 95% interval to exclude 0 and the exact '
        f"permutation p (Holm-adjusted where several tests) to be at most alpha = {r['alpha']}.",
        "",
        "## Benchmark (Table II, with 95% t-intervals over seeds)",
        "",
    ]
    head = ["Metric"] + [f"{a}" for a in arms]
    for a in arms[1:]:
        head += [f"{a} - {base} [Welch 95% CI]", "exact p (adj.)", "Hedges' g", f"P({a} better)"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    current_mode = None
    for row in r["table"]:
        mode, _, key = row["metric"].partition(".")
        mdef = METRIC_BY_KEY[key]
        if mode != current_mode:
            lines.append(f"| *{mode.capitalize()} evaluation:* " + "| " * (len(head) - 1) + "|")
            current_mode = mode
        cells = [mdef.label] + [_cell(row["arms"].get(a), mdef.percent) for a in arms]
        for a in arms[1:]:
            c = cmp_by.get((row["metric"], a))
            if c is None:
                cells += ["(not tested)", "", "", ""]
                continue
            w = c["welch"]
            cells += [
                f"{_num(w['difference'], mdef.percent)} [{_num(w['ci_low'], mdef.percent)}, {_num(w['ci_high'], mdef.percent)}]",
                f"{_num(c['permutation_p'])} ({_num(c['permutation_p_adjusted'])})",
                _num(c["hedges_g"]),
                _num(c["probability_of_improvement"]),
            ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## Training-time metrics of the same runs", ""]
    if r["training"]:
        head = ["Metric"] + list(arms) + [f"{a} - {base} [Welch 95% CI]" for a in arms[1:]]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for row in r["training"]:
            cells = [row["label"]] + [_cell(row["arms"].get(a), False) for a in arms]
            for a in arms[1:]:
                d = row["difference"].get(a)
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
    lines += ["", "## Power (Colas et al. 2018, one-sided Welch, alpha 0.05, 80% power)", ""]
    if r["comparisons"]:
        lines += [
            "| Metric | arms | observed difference | smallest detectable with these seeds | seeds per arm needed "
            "| exact sign-flip p (paired by seed) | bootstrap 95% CI (approximate) |",
            "|---|---|---|---|---|---|---|",
        ]
        for c in r["comparisons"]:
            boot = c["bootstrap_ci"]
            lines.append(
                f"| {c['metric']} | {c['arm_y']} vs {c['arm_x']} | {_num(c['welch']['difference'])} "
                f"| {_num(c['smallest_detectable_effect'])} | {c['seeds_needed'] if c['seeds_needed'] else 'n/a'} "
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
