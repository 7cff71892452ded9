"""A benchmark metric's value in a run's ``eval.json``, and the check of a metric's name."""

from __future__ import annotations

from typing import Any

from ablate.errors import UserError
from ablate.report.load import SweepData
from ablate.report.metrics import METRIC_BY_KEY, MODES, MetricDef, all_metric_names


def checked_metric(name: str) -> tuple[str, MetricDef]:
    """``MODE.KEY`` split into its mode and definition; refuses (``--metric``) an unknown name."""
    mode, _, key = name.partition(".")
    if mode not in MODES or key not in METRIC_BY_KEY or mode not in METRIC_BY_KEY[key].modes:
        raise UserError(
            f"unknown metric {name!r}; allowed: {', '.join(all_metric_names())}", field="--metric"
        )
    return mode, METRIC_BY_KEY[key]


def metric_value(run_eval: dict[str, Any], name: str) -> float | None:
    """The value of ``MODE.KEY`` in one eval.json (a rate per 1k steps from its count); None: undefined."""
    mode, _, key = name.partition(".")
    section = run_eval.get(mode) or {}
    metric = METRIC_BY_KEY.get(key)
    if metric is not None and metric.per_1k_of is not None:
        count, steps = section.get(metric.per_1k_of), section.get("steps")
        return None if count is None or not steps else float(count) / float(steps) * 1000.0
    v = section.get(key)
    return None if v is None else float(v)


def per_arm_values(sweep: SweepData, name: str) -> dict[str, list[float | None]]:
    """Arm -> the metric of each of its runs, in seed order."""
    return {
        arm: [metric_value(r.eval or {}, name) for r in sweep.arm_runs(arm)] for arm in sweep.arms
    }
