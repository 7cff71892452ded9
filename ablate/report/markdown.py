"""``report.md``: a :class:`~ablate.report.model.Report` as Markdown (``report.html`` renders it)."""

from __future__ import annotations

import math
from collections import Counter

from ablate.report.compare import Comparison
from ablate.report.conditions import ModeConditions, show_condition
from ablate.report.metrics import METRIC_BY_KEY
from ablate.report.model import Report
from ablate.report.stats import ArmSummary


def render_markdown(r: Report) -> str:
    """The whole ``report.md``: header, verdict, design, benchmark, conditions, numerics,
    training-time metrics, paired checks, per-seed values, runs and figures."""
    lines = [
        *_header_lines(r),
        "",
        "## Verdict",
        "",
        *_verdict_lines(r),
        "",
        f"Tests: {r.multiple_testing}; secondary metrics are not corrected and get no verdict. "
        f'"Established" needs the permutation p (Holm-adjusted over the family) to be at most '
        f"alpha = {r.alpha} and Welch's interval to exclude 0 on the pre-registered side. "
        f"{_permutation_line()}",
        "",
        "## Design",
        "",
        *[f"- {line}" for line in r.design.lines()],
        "",
        "## Benchmark (Table II, with 95% t-intervals over seeds, clipped to the metric's range)",
        "",
        *_benchmark_lines(r),
        "",
        *_conditions_lines(r),
        "",
        *_numerics_lines(r),
        "",
        "## Training-time metrics of the same runs",
        "",
        *_training_lines(r),
        *_paired_lines(r),
        "",
        "## Per-seed values",
        "",
        *_per_seed_lines(r),
    ]
    if r.skipped:
        lines += [
            "",
            "Not compared: " + ", ".join(f"{s.run_id} ({s.why})" for s in r.skipped) + ".",
        ]
    if r.figures:
        lines += ["", "## Figures", ""] + [f"![{f}]({f})" for f in r.figures]
    return "\n".join(lines) + "\n"


def _num(v: float | None, percent: bool = False) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    if percent:
        return f"{100 * v:.1f}%"
    a = abs(v)
    if a != 0 and (a < 0.01 or a >= 1e5):
        return f"{v:.3g}"
    return f"{v:.3f}" if a < 10 else f"{v:.1f}"


def _cell(s: ArmSummary | None, percent: bool, undefined_runs: int = 0) -> str:
    if s is None:
        return "n/a"
    ci = "" if s.n < 2 else f" [{_num(s.ci_low, percent)}, {_num(s.ci_high, percent)}]"
    undefined = f" ({undefined_runs} undefined)" if undefined_runs else ""
    return f"{_num(s.mean, percent)}{ci}{undefined}"


def _header_lines(r: Report) -> list[str]:
    arms, base, a, p = r.arms, r.baseline, r.analysis, r.protocol
    targets = r.target_sequences
    # several sequences (a refused report never gets here) show as the list they are
    target = targets[0] if len(targets) == 1 else str(list(targets))
    return [
        f"# Ablation report: {r.sweep}",
        "",
        f"Varied field: `{r.varied}`; arms: {', '.join(f'`{x}`' for x in arms)} (baseline `{base}`).",
        *_pairing(r),
        f"Budget: {r.budget['n_envs']} envs x {r.budget['iterations']} iterations x "
        f"{r.budget['rollout_steps']} steps.",
        f"Evaluation protocol `{str(r.protocol_hash)[:16]}`: {p['n_envs']} env(s) x "
        f"{p['steps_per_mode']} steps per mode, "
        f"seed {p['seed']}, position threshold {p['pos_threshold']} m, displacement "
        f"{p['displacement_threshold']} m, timeout {p['timeout_steps']} steps, "
        f"support {p['support']}.",
        f"Target sequence sha256: `{target}`.",
        f"Analysis `{r.analysis_hash[:16]}` (from {r.analysis_source}): {r.preregistration.text}.",
        f"Confirmatory family: {', '.join(f'`{m}`' for m in a.primary)}; alpha {a.alpha:g}, "
        f"{_sided(a.alternative, base, arms[1] if len(arms) == 2 else 'each arm')}; secondary "
        f"(exploratory, no verdict): {', '.join(f'`{m}`' for m in r.secondary_metrics) or 'none'}.",
    ]


def _pairing(r: Report) -> list[str]:
    """The pairing sentence: the one varied field, the seed, and what the field implies."""
    seeds = f"Seeds per arm: {len(r.seeds)} ({', '.join(map(str, r.seeds))}); "
    if not r.implied:
        return [
            seeds + f"every pair of runs differs only in `{r.varied}` and the seed "
            "(checked field by field)."
        ]
    # the blank line ends the paragraph: without it Markdown runs the list into the sentence
    lines = [
        seeds + f"every pair of runs differs in one field, `{r.varied}`, and the seed "
        f"(checked field by field); `{r.varied}` implies these differences in the learner "
        "(`derived.learner`, baseline vs arm):",
        "",
    ]
    lines += [
        f"- {i.difference.what} (`{i.arm}`): {i.difference.a} vs {i.difference.b}"
        for i in r.implied
    ]
    return [*lines, ""]


def _sided(alternative: str, base: str, other: str) -> str:
    if alternative == "two-sided":
        return f"two-sided ({other} - {base})"
    return f"one-sided ({other} - {base} {'>' if alternative == 'greater' else '<'} 0)"


def _verdict_lines(r: Report) -> list[str]:
    lines = []
    if r.exploratory_why:
        lines += [f"**Exploratory:** {why}." for why in r.exploratory_why] + [""]
    if r.sequential is not None:
        from ablate.report.sequential_verdict import markdown_lines

        lines += [f"- {v}" for v in r.verdicts] + [""] + markdown_lines(r.sequential)
        lines += ["Fixed-n statistics of the same data (not the verdict) follow.", ""]
    else:
        if r.comparisons:
            n_est = sum(c.established for c in r.comparisons)
            lines += [
                f"{n_est} of {len(r.comparisons)} confirmatory differences established at "
                f"n={len(r.seeds)} seeds per arm.",
                "",
            ]
        if r.verdicts:
            lines += [f"- {v}" for v in r.verdicts]
        else:
            lines.append("- No metric of the confirmatory family could be tested.")
    lines += _beyond_training_lines(r)
    lines += [
        f"- Children of parent config `{h[:12]}` pooled across {len(shas)} parent checkpoints "
        f"({', '.join(f'`{x[:12]}`' for x in shas)}), as the analysis pre-registered "
        "(`pool_parent_weights: true`)."
        for h, shas in r.pooled_parent_weights.items()
    ]
    lines += [
        f"- {m}: left out, the study cannot measure it: {why}." for m, why in r.excluded.items()
    ]
    # one line per reason: a protocol without walking leaves out every walking metric alike
    by_reason: dict[str, list[str]] = {}
    for m, why in r.untested.items():
        by_reason.setdefault(why, []).append(m)
    lines += [f"- {', '.join(ms)}: {why}." for why, ms in by_reason.items()]
    return lines


def _beyond_training_lines(r: Report) -> list[str]:
    """A verdict's caveat: runs measured on conditions no level they trained on met."""
    out = []
    for c in r.conditions:
        runs = [keys for per_arm in c.short.values() for keys in per_arm]
        beyond = sum(bool(keys) for keys in runs)
        if not c.trained or not beyond:
            continue
        out.append(
            f"- {c.mode}: {beyond} of {len(runs)} runs never trained on conditions as "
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


def _benchmark_lines(r: Report) -> list[str]:
    """Table II: every benchmark metric per arm, each other arm's difference and its tests."""
    arms, base = r.arms, r.baseline
    cmp_by = {(c.metric, c.arm_y): c for c in r.comparisons}
    exp_by = {(c.metric, c.arm_y): c for c in r.exploratory}
    head = ["Metric"] + [f"{x}" for x in arms]
    for x in arms[1:]:
        head += [
            f"{x} - {base} [Welch 95% CI]",
            "permutation p (adj.)",
            "Hedges' g",
            f"P({x} better)",
        ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    current_mode = None
    for row in r.table:
        mode, _, key = row.metric.partition(".")
        mdef = METRIC_BY_KEY[key]
        if mode != current_mode:
            lines.append(f"| *{mode.capitalize()} evaluation:* " + "| " * (len(head) - 1) + "|")
            current_mode = mode
        cells = [mdef.label]
        for x in arms:
            cell = row.arms.get(x)
            cells.append(
                _cell(None, mdef.percent)
                if cell is None
                else _cell(cell.summary, mdef.percent, cell.undefined_runs)
            )
        for x in arms[1:]:
            c = cmp_by.get((row.metric, x))
            e = exp_by.get((row.metric, x))
            shown = c if c is not None else e
            if shown is None:
                note = "(left out)" if row.metric in r.excluded else "(not tested)"
                cells += [note, "", "", ""]
                continue
            w = shown.welch
            assert w is not None  # every arm has at least three runs (read_sweep)
            p = (
                f"{_num(c.decision_p)} ({_num(c.permutation_p_adjusted)})"
                if c is not None
                else f"{_num(shown.decision_p)} (exploratory)"
            )
            cells += [
                f"{_num(w.difference, mdef.percent)} [{_num(w.ci_low, mdef.percent)}, {_num(w.ci_high, mdef.percent)}]",
                p,
                _num(shown.hedges_g),
                _num(shown.probability_of_improvement),
            ]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _conditions_lines(r: Report) -> list[str]:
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
    for c in r.conditions:
        reached = c.last_reached
        idx = c.last_reached_index
        for key, value in c.protocol.items():
            lines.append(
                f"| {c.mode} | {key} | {show_condition(value)} | "
                + (f"L{idx}: {show_condition(reached[key])}" if reached else "n/a (no telemetry)")
                + f" | L{c.last_configured_index}: {show_condition(c.last_configured[key])} |"
            )
    lines.append("")
    for c in r.conditions:
        levels = "; ".join(
            f"{arm} {', '.join('?' if lv is None else f'L{lv}' for lv in lvs)}"
            for arm, lvs in c.reached.items()
        )
        if c.mode == r.conditions[0].mode:
            lines.append(f"- Final levels per run: {levels}.")
        if c.mode == r.conditions[0].mode and c.parent is not None:
            lines.append(f"- Parent stage: {c.parent.line()}.")
        state = "trained" if c.trained else f"not trained: {c.why_untrained}"
        diffs = "; ".join(c.differences) if c.differences else "none"
        lines.append(f"- {c.mode}: {state}. Differences from the protocol: {diffs}.")
        if c.short:
            lines.append(
                f"- {c.mode}: runs that trained on conditions at least as demanding as the "
                f"protocol's (one level met or exceeded every row above): {_coverage(c)}."
            )
    return lines


def _coverage(c: ModeConditions) -> str:
    """Per arm, how many runs trained on the protocol's conditions, and what the others lacked."""
    parts = []
    for arm, runs in c.short.items():
        text = f"{arm} {sum(not keys for keys in runs)} of {len(runs)}"
        lacked = Counter(k for keys in runs for k in keys)
        if lacked:
            text += ", the others short on " + ", ".join(f"{k} {n}" for k, n in lacked.items())
        parts.append(text)
    return "; ".join(parts)


def _numerics_lines(r: Report) -> list[str]:
    lines = [
        "## Numerics",
        "",
        "The same record and seed give the same bits only on the same platform (CPU "
        "instruction set, numpy, MuJoCo, torch): on another, every run is, in effect, another "
        "seed of the same configuration.",
        "",
    ]
    for what, counts in (("Trained", r.numerics.trained), ("Evaluated", r.numerics.evaluated)):
        lines += [f"- {what} on: " + "; ".join(f"{p} ({n} runs)" for p, n in counts.items()) + "."]
    return lines


def _training_lines(r: Report) -> list[str]:
    arms, base = r.arms, r.baseline
    if not r.training:
        return ["No training telemetry found."]
    head = ["Metric"] + list(arms) + [f"{x} - {base} [Welch 95% CI]" for x in arms[1:]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in r.training:
        cells = [row.label] + [_cell(row.arms.get(x), False) for x in arms]
        for x in arms[1:]:
            d = row.difference.get(x)
            cells.append(
                f"{_num(d.difference)} [{_num(d.ci_low)}, {_num(d.ci_high)}]" if d else "n/a"
            )
        lines.append("| " + " | ".join(cells) + " |")
    return lines + [
        "",
        "Where a training-time difference and the benchmark difference point different ways, the "
        "training metric is the one to distrust: it is measured on each run's own curriculum level.",
    ]


def _paired_lines(r: Report) -> list[str]:
    every: list[tuple[Comparison, str]] = [(c, "confirmatory") for c in r.comparisons]
    every += [(e, "exploratory") for e in r.exploratory]
    if not every:
        return []
    lines = [
        "",
        "## Paired and resampling checks",
        "",
        "| Metric | arms | role | observed difference | sign-flip p (paired by seed) "
        "| bootstrap 95% CI (approximate) |",
        "|---|---|---|---|---|---|",
    ]
    for c, role in every:
        boot = c.bootstrap_ci
        w = c.welch
        assert w is not None  # every arm has at least three runs (read_sweep)
        lines.append(
            f"| {c.metric} | {c.arm_y} vs {c.arm_x} | {role} | {_num(w.difference)} "
            f"| {_num(c.sign_flip_p)} (min {_num(c.min_sign_flip_p)}) "
            f"| {'n < 10: not given' if boot is None else f'[{_num(boot[0])}, {_num(boot[1])}]'} |"
        )
    return lines


def _per_seed_lines(r: Report) -> list[str]:
    # one column per run (arm, seed), one row per metric: readable with many metrics
    runs = r.runs
    lines = [
        "| metric | " + " | ".join(f"{run.arm} s{run.seed}" for run in runs) + " |",
        "|" + "---|" * (len(runs) + 1),
    ]
    for row in r.table:
        name = row.metric
        percent = METRIC_BY_KEY[name.partition(".")[2]].percent
        lines.append(
            f"| {name} | " + " | ".join(_num(run.eval.get(name), percent) for run in runs) + " |"
        )
    return lines + ["", "Runs: " + ", ".join(f"`{run.run_id}`" for run in runs) + "."]
