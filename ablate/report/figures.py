"""The report's figures (matplotlib, Agg, PNG bytes): learning curves and per-seed benchmark dots."""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np

from ablate.metric_catalogue import METRIC_BY_KEY
from ablate.report.curves import CURVE_RANGE, CURVES, band, read_curves
from ablate.report.load import SweepData
from ablate.report.model import Report

COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e")


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    # metadata=None-ish: no software/creation-time chunks, so equal data gives equal bytes
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
    return buf.getvalue()


def learning_curves(sweep: SweepData) -> bytes:
    """Mean and 95% t-band over seeds per arm, faint per-seed lines, one panel per series."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    per_arm = {
        arm: [read_curves(r.dir.telemetry) for r in sweep.arm_runs(arm)] for arm in sweep.arms
    }
    names = list(CURVES)
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.4), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        label = CURVES[name][0]
        drawn = False
        for color, (arm, curves) in zip(COLORS, per_arm.items(), strict=False):
            for c in curves:
                if name in c.series:
                    ax.plot(c.iteration, c.series[name], color=color, alpha=0.25, lw=0.8)
            b = band(curves, name)
            if b is None:
                continue
            it, mean, lo, hi = b
            low, high = CURVE_RANGE.get(name, (None, None))
            lo, hi = np.clip(lo, low, high), np.clip(hi, low, high)
            ax.plot(it, mean, color=color, lw=2, label=f"{arm} (n={len(curves)})")
            ax.fill_between(it, lo, hi, color=color, alpha=0.18, lw=0)
            drawn = True
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("iteration")
        if drawn:
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, "not in telemetry", ha="center", va="center", transform=ax.transAxes)
    fig.suptitle(
        f"{sweep.name}: {sweep.varied} (mean, 95% band over seeds; faint: each seed)", fontsize=11
    )
    fig.tight_layout()
    data = _png(fig)
    plt.close(fig)
    return data


def benchmark_dots(report: Report) -> bytes:
    """One panel per benchmark metric: each seed a dot, the arm's mean with its 95% t-interval."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in report.table if any(r.arms.get(a) for a in report.arms)]
    ncol = 4
    nrow = max(1, int(np.ceil(len(rows) / ncol)))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 2.9 * nrow), squeeze=False)
    arms = report.arms
    for ax, row in zip(axes.flat, rows, strict=False):
        mode, _, key = row.metric.partition(".")
        for i, (arm, color) in enumerate(zip(arms, COLORS, strict=False)):
            cell = row.arms.get(arm)
            if cell is None:
                continue
            s = cell.summary
            vals = np.asarray(s.values)
            jitter = np.linspace(-0.08, 0.08, vals.size) if vals.size > 1 else np.zeros(1)
            ax.scatter(i + jitter, vals, color=color, s=22, alpha=0.8, zorder=3)
            if s.n >= 2 and math.isfinite(s.ci_low):
                ax.errorbar(
                    i + 0.25,
                    s.mean,
                    yerr=[[s.mean - s.ci_low], [s.ci_high - s.mean]],
                    fmt="o",
                    color="black",
                    ms=4,
                    capsize=3,
                )
            else:
                ax.plot(i + 0.25, s.mean, "o", color="black", ms=4)
        ax.set_xticks(range(len(arms)), arms, fontsize=8)
        ax.set_xlim(-0.5, len(arms) - 0.3)
        ax.set_title(f"{mode}: {METRIC_BY_KEY[key].label}", fontsize=9)
    for ax in list(axes.flat)[len(rows) :]:
        ax.axis("off")
    fig.suptitle("benchmark per seed (dots) with mean and 95% t-interval (black)", fontsize=11)
    fig.tight_layout()
    data = _png(fig)
    plt.close(fig)
    return data


def draw_all(sweep: SweepData, report: Report) -> dict[str, bytes]:
    """The report's figures, file name -> PNG bytes."""
    return {"learning_curves.png": learning_curves(sweep), "benchmark.png": benchmark_dots(report)}
