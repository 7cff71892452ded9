"""The training-time metrics of a sweep's runs, from their telemetry, beside the benchmark."""

from __future__ import annotations

import math

from ablate.report import stats
from ablate.report.curves import COUNTERS, CURVE_RANGE, CURVES, read_curves
from ablate.report.load import SweepData
from ablate.report.model import TrainingRow
from ablate.report.stats import ArmSummary, WelchResult


def training_table(sweep: SweepData, alpha: float) -> tuple[TrainingRow, ...]:
    """One row per curve (its final value) and counter (its total) some run logged.

    The difference of each other arm against the baseline needs two runs in both.
    """
    curves = {r.run_id: read_curves(r.dir.telemetry) for r in sweep.runs}
    rows = []
    for name, (label, _) in {**CURVES, **COUNTERS}.items():
        per_arm: dict[str, ArmSummary | None] = {}
        for arm in sweep.arms:
            vals = []
            for r in sweep.arm_runs(arm):
                c = curves[r.run_id]
                v = c.total(name) if name in COUNTERS else c.final(name)
                if v is not None and math.isfinite(v):
                    vals.append(v)
            bounds = (0.0, None) if name in COUNTERS else CURVE_RANGE.get(name)
            per_arm[arm] = stats.summarize(vals, alpha, bounds) if vals else None
        if all(v is None for v in per_arm.values()):
            continue
        difference: dict[str, WelchResult] = {}
        base = sweep.arms[0]
        for arm in sweep.arms[1:]:
            bx, by = per_arm.get(base), per_arm.get(arm)
            if bx and by and bx.n >= 2 and by.n >= 2:
                dbounds = stats.difference_bounds(CURVE_RANGE.get(name))
                difference[arm] = stats.welch(bx.values, by.values, alpha, dbounds)
        rows.append(TrainingRow(metric=name, label=label, arms=per_arm, difference=difference))
    return tuple(rows)
