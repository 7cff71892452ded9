"""``ablate report NAME`` of an imported study: ablate's statistics on the user's metrics.

The same tests and decision rule as ablate's own studies (``ablate.report.compare``:
Welch's interval, the exact permutation test, Holm over the family of metrics x other
arms, Hedges' g, the sign-flip test when the arms share their seeds) and the same design
feasibility lines (``ablate.report.design``: the smallest attainable p, power; no
smallest effect is registered, so no power figure). The report says that the analysis
was registered after the runs. It is written to ``<records>/<NAME>/report/``
(report.json, report.md); each metric value lists the files it was read from with their
sha256. Each run's source is re-verified first: a dump file that changed since import is
refused.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import atomic_write_text
from ablate.spec.analysis import arm_label
from ablate.trainers.common import sha256_file
from ablate.trainers.record import ForeignRecord
from ablate.trainers.study import Study, read_study, study_records

REGISTERED_LINE = (
    "analysis registered after the runs: this study was imported with its runs already "
    "finished, so its metrics were chosen after the results could be seen (not pre-registered)"
)


LAUNCHED_LINE = (
    "analysis registered before the runs: ablate launched this study from its sweep file, "
    "and its metrics, baseline, alpha and alternative were hashed into the plan before any "
    "run trained (pre-registered)"
)


def verify_source(rec: ForeignRecord) -> None:
    """Every dump file of the run's source still has the sha256 recorded at import."""
    root = Path(rec.provenance.source)
    base = root if root.is_dir() else root.parent
    for name, digest in rec.provenance.dump_sha256.items():
        path = base / name
        if not path.is_file():
            raise UserError(
                f"no longer holds {name}, which the run was imported from", file=str(root)
            )
        if sha256_file(path) != digest:
            raise UserError(
                f"{name} changed since the run was imported (sha256 {digest[:12]} then); "
                "re-import the study",
                file=str(root),
            )


def metric_values(
    study: Study, records: list[ForeignRecord], metrics: list[str], json_metrics: list[str]
) -> dict[str, dict[str, list[tuple[int, float, dict[str, str]]]]]:
    """metric -> arm label -> [(seed, value, {file: sha256})], seeds ascending."""
    from ablate.trainers.metrics import metric_value

    out: dict[str, dict[str, list[tuple[int, float, dict[str, str]]]]] = {}
    for name in metrics:
        per_arm: dict[str, list[tuple[int, float, dict[str, str]]]] = {}
        for run, rec in zip(study.runs, records, strict=True):
            source = Path(rec.provenance.source)
            source = source if source.is_dir() else source.parent  # a plain config file's folder
            value, used = metric_value(source, name, json_metrics)
            per_arm.setdefault(arm_label(run.value), []).append((run.seed, value, used))
        for rows in per_arm.values():
            rows.sort(key=lambda r: r[0])
        out[name] = per_arm
    return out


def import_report(
    records_dir: Path,
    name: str,
    *,
    metrics: list[str] | None = None,
    json_metrics: list[str] | None = None,
) -> dict[str, Any]:
    """report.json's content for the imported study ``name`` (written with report.md)."""
    from ablate.report import design
    from ablate.report.compare import compare
    from ablate.report.stats import holm, permutation_test

    study_dir = Path(records_dir) / name
    launched = None
    if (study_dir / "plan.json").is_file():
        from ablate.trainers.sweep.report import check_launched

        launched = check_launched(study_dir)
    study = read_study(study_dir)
    records = study_records(study_dir, study)
    for rec in records:
        verify_source(rec)
    given = bool(metrics or json_metrics)
    names = [*(metrics or []), *(json_metrics or [])] if given else list(study.analysis.metrics)
    as_json = list(json_metrics or []) if given else list(study.analysis.json_metrics)
    values = metric_values(study, records, names, as_json)
    base = arm_label(study.baseline)
    others = [arm_label(a) for a in study.arms if arm_label(a) != base]
    alpha, alternative = study.analysis.alpha, study.analysis.alternative
    family = [(m, o) for m in names for o in others]
    raw = [
        permutation_test(
            [v for _, v, _ in values[m][base]], [v for _, v, _ in values[m][o]], alternative
        )
        for m, o in family
    ]
    adjusted = holm(raw) if len(family) > 1 else raw
    comparisons = []
    for (m, o), adj in zip(family, adjusted, strict=True):
        xs, ys = values[m][base], values[m][o]
        paired = [s for s, _, _ in xs] == [s for s, _, _ in ys]
        c = compare(
            m,
            [v for _, v, _ in xs],
            [v for _, v, _ in ys],
            arm_x=base,
            arm_y=o,
            paired=paired,
            alpha=alpha,
            adjusted_p=adj,
            n_metrics=len(family),
            alternative=alternative,
        )
        comparisons.append(c)
    seeds_per_arm = min(len(values[names[0]][a]) for a in [base, *others])
    feas = design.feasibility(
        seeds_per_arm=seeds_per_arm,
        baseline=base,
        others=tuple(others),
        family=tuple(names),
        alpha=alpha,
        alternative=alternative,
        effects={},
        noise={},
        noise_source="none",
    )
    report: dict[str, Any] = {
        "sweep": name,
        "kind": study.kind,
        "imported": launched is None,
        "registered": study.analysis.registered,
        "registered_line": LAUNCHED_LINE if launched is not None else REGISTERED_LINE,
        "launch": launched,
        "metrics_from": "the report's command line"
        if given
        else ("the study (ablate import)" if launched is None else "the sweep file's plan"),
        "varied": study.varied,
        "baseline": base,
        "arms": [base, *others],
        "analysis_hash": study.analysis_hash,
        "study_hash": study.study_hash,
        "design": feas.to_json(),
        "design_lines": feas.lines(),
        "values": {
            m: {
                a: [{"seed": s, "value": v, "files": f} for s, v, f in rows]
                for a, rows in per.items()
            }
            for m, per in values.items()
        },
        "comparisons": [c.to_dict() for c in comparisons],
        "verdicts": [c.verdict for c in comparisons],
    }
    out_dir = study_dir / "report"
    out_dir.mkdir(exist_ok=True)
    atomic_write_text(
        out_dir / "report.json",
        json.dumps(report, indent=2, sort_keys=True, allow_nan=False) + "\n",
    )
    atomic_write_text(out_dir / "report.md", render_markdown(report))
    report["out_dir"] = str(out_dir)
    return report


def render_markdown(r: dict[str, Any]) -> str:
    lines = [
        f"# {'Imported' if r['imported'] else 'Launched'} study {r['sweep']} ({r['kind']} runs)",
        "",
        f"**{r['registered_line']}.**",
        "",
        f"Varied: `{r['varied']}`; baseline arm {r['baseline']}; arms: {', '.join(r['arms'])}. "
        f"Metrics from {r['metrics_from']}.",
        "",
        *([f"Determinism: {r['launch']['determinism']}", ""] if r.get("launch") else []),
        *(
            [
                "Not audited between paired runs (audit.ignore, registered before the runs): "
                + ", ".join(f"`{p}`" for p in r["launch"]["audit_ignore"]),
                "",
            ]
            if r.get("launch") and r["launch"]["audit_ignore"]
            else []
        ),
        "## Design",
        "",
        *(f"- {line}" for line in r["design_lines"]),
        "",
        "## Per arm",
        "",
        "| metric | arm | n | mean | sd | seeds |",
        "|---|---|---|---|---|---|",
    ]
    for m, per in r["values"].items():
        for arm, rows in per.items():
            vals = [row["value"] for row in rows]
            mean = sum(vals) / len(vals)
            sd = (
                (sum((v - mean) ** 2 for v in vals) / (len(vals) - 1)) ** 0.5
                if len(vals) > 1
                else 0.0
            )
            seeds = ", ".join(str(row["seed"]) for row in rows)
            lines.append(f"| {m} | {arm} | {len(vals)} | {mean:.4g} | {sd:.4g} | {seeds} |")
    lines += ["", "## Verdicts", "", *(f"- {v}" for v in r["verdicts"]), ""]
    return "\n".join(lines)


def report_lines(r: dict[str, Any]) -> list[str]:
    """What ``ablate report NAME`` prints for an imported study."""
    out = [f"report: {r['out_dir']}/report.md", r["registered_line"]]
    if r.get("launch"):
        out.append(f"determinism: {r['launch']['determinism']}")
        if r["launch"]["audit_ignore"]:
            out.append(
                "not audited between paired runs (the sweep's audit.ignore, registered before "
                "the runs): " + ", ".join(r["launch"]["audit_ignore"])
            )
    out.append(f"metrics from {r['metrics_from']}: {', '.join(r['values'])}")
    out += r["design_lines"]
    for m, per in r["values"].items():
        for arm, rows in per.items():
            vals = [row["value"] for row in rows]
            out.append(
                f"{m} [{arm}]: n={len(vals)}, mean {sum(vals) / len(vals):.4g} "
                f"(seeds {', '.join(str(row['seed']) for row in rows)})"
            )
    out += [f"- {v}" for v in r["verdicts"]]
    return out
