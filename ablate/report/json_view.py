"""``report.json``: a :class:`~ablate.report.model.Report` as JSON (NaN written as null)."""

from __future__ import annotations

from typing import Any

from ablate.report.model import BenchmarkCell, Report


def _cell(cell: BenchmarkCell | None) -> dict[str, Any] | None:
    if cell is None:
        return None
    return {**cell.summary.to_dict(), "undefined_runs": cell.undefined_runs}


def report_json(report: Report) -> dict[str, Any]:
    """The document ``report.json`` holds (``ablate.io.json_bytes`` writes it, keys sorted)."""
    r = report
    targets = r.target_sequences
    out: dict[str, Any] = {
        "sweep": r.sweep,
        "varied": r.varied,
        "arms": list(r.arms),
        "baseline": r.baseline,
        "seeds": list(r.seeds),
        "budget": r.budget,
        "protocol_hash": r.protocol_hash,
        "protocol": r.protocol,
        # one sequence as a string; several (a refused report never gets here) as a list
        "target_sequence_sha256": targets[0] if len(targets) == 1 else list(targets),
        "alpha": r.alpha,
        "analysis": r.analysis.model_dump(mode="json"),
        "analysis_hash": r.analysis_hash,
        "analysis_source": r.analysis_source,
        "preregistration": {
            "status": r.preregistration.status,
            "text": r.preregistration.text,
            **(
                {}
                if r.preregistration.recorded_hash is None
                else {"recorded_hash": r.preregistration.recorded_hash}
            ),
        },
        "design": r.design.to_json(),
        "design_lines": r.design.lines(),
        "confirmatory": r.confirmatory,
        "exploratory_why": list(r.exploratory_why),
        "tested_metrics": list(r.tested_metrics),
        "secondary_metrics": list(r.secondary_metrics),
        "multiple_testing": r.multiple_testing,
        "excluded": dict(r.excluded),
        "untested": dict(r.untested),
        "conditions": [c.to_json() for c in r.conditions],
        "numerics": {"trained": dict(r.numerics.trained), "evaluated": dict(r.numerics.evaluated)},
        "comparisons": [c.to_dict() for c in r.comparisons],
        "verdicts": list(r.verdicts),
        "exploratory": [c.to_dict() for c in r.exploratory],
        "table": [
            {"metric": row.metric, "arms": {a: _cell(c) for a, c in row.arms.items()}}
            for row in r.table
        ],
        "training": [
            {
                "metric": row.metric,
                "label": row.label,
                "arms": {a: None if s is None else s.to_dict() for a, s in row.arms.items()},
                "difference": {a: w.to_dict() for a, w in row.difference.items()},
            }
            for row in r.training
        ],
        "runs": [
            {
                "run_id": run.run_id,
                "arm": run.arm,
                "seed": run.seed,
                "config_hash": run.config_hash,
                "eval": dict(run.eval),
                "target_sequence_sha256": run.target_sequence_sha256,
            }
            for run in r.runs
        ],
        "skipped": [{"run_id": s.run_id, "arm": s.arm, "why": s.why} for s in r.skipped],
        "implied": [{"arm": i.arm, **i.difference.to_json()} for i in r.implied],
        "figures": list(r.figures),
    }
    if r.pooled_parent_weights:
        out["pooled_parent_weights"] = dict(r.pooled_parent_weights)
    if r.sequential is not None:
        out["sequential"] = r.sequential
    return out
