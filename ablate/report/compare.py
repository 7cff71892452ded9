"""The comparison of two arms on one metric, and the one sentence it supports.

:func:`compare` applies the report's decision rule to the statistics of
:mod:`ablate.report.stats` (x the baseline arm, y the alternative, per-seed values of shape
``(n,)``); :func:`compare_many` does so for a family of metrics, Holm-corrected;
:func:`verdict_text` says what the data support, in one sentence.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ablate.report.stats import (
    Alternative,
    ArmSummary,
    Bounds,
    Result,
    WelchResult,
    as_1d,
    bootstrap_ci,
    difference_bounds,
    hedges_g,
    holm,
    min_permutation_p,
    min_sign_flip_p,
    permutation_is_exact,
    permutation_test,
    probability_of_improvement,
    sign_flip_test,
    summarize,
    welch,
)


@dataclass(frozen=True)
class Comparison(Result):
    """Everything the report says about one metric between arm x (baseline) and arm y."""

    metric: str
    arm_x: str
    arm_y: str
    x: ArmSummary
    y: ArmSummary
    welch: WelchResult | None
    alternative: Alternative  # the pre-registered sign of mean(y) - mean(x)
    permutation_p: float  # two-sided
    permutation_p_one_sided: float  # alternative: the difference has the observed sign
    decision_p: float  # the permutation p under ``alternative``: what the verdict tests
    min_permutation_p: float  # under ``alternative``
    permutation_exact: bool  # every split enumerated; False: Monte Carlo (stats.MONTE_CARLO_SPLITS)
    permutation_p_adjusted: float  # decision_p, Holm over the family; equal to it for one test
    hedges_g: float
    probability_of_improvement: float  # P(y better than x), direction-aware
    sign_flip_p: float | None  # None when seeds do not match one-to-one
    min_sign_flip_p: float | None
    bootstrap_ci: tuple[float, float] | None  # approximate; only at n >= 10
    established: bool
    verdict: str


def compare(
    metric: str,
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    *,
    arm_x: str = "x",
    arm_y: str = "y",
    higher_is_better: bool = True,
    paired: bool = False,
    alpha: float = 0.05,
    adjusted_p: float | None = None,
    n_metrics: int = 1,
    alternative: Alternative = "two-sided",
    bounds: Bounds | None = None,
) -> Comparison:
    """Compare one metric between two arms; ``paired`` when ``x[i]`` and ``y[i]`` share a seed.

    The decision rule: established when the exact permutation p under ``alternative``
    (Holm-adjusted: ``adjusted_p``, over ``n_metrics`` tests; see :func:`compare_many`) is
    at most ``alpha`` and Welch's interval excludes 0 on the alternative's side (two-sided:
    the ``1 - alpha`` interval; one-sided: its ``1 - alpha`` bound). ``bounds``: the
    metric's range, which the intervals are clipped to.
    """
    a, b = as_1d(x, "x"), as_1d(y, "y")
    sx, sy = summarize(a, alpha, bounds), summarize(b, alpha, bounds)
    dbounds = difference_bounds(bounds)
    w = welch(a, b, alpha, dbounds) if min(a.size, b.size) >= 2 else None
    p2 = permutation_test(a, b, "two-sided")
    diff = float(b.mean() - a.mean())
    p1 = permutation_test(a, b, "greater" if diff >= 0 else "less")
    p_decision = p2 if alternative == "two-sided" else permutation_test(a, b, alternative)
    p_adj = p_decision if adjusted_p is None else adjusted_p
    poi = probability_of_improvement(b, a) if higher_is_better else probability_of_improvement(a, b)
    flip = sign_flip_test(a, b) if paired and a.size == b.size else None
    if w is None:
        excludes = False
    elif alternative == "two-sided":
        excludes = w.ci_low > 0 or w.ci_high < 0
    else:
        # the one-sided 1 - alpha bound is the two-sided 1 - 2 alpha interval's end
        one = welch(a, b, 2 * alpha)
        excludes = one.ci_low > 0 if alternative == "greater" else one.ci_high < 0
    established = bool(excludes and p_adj <= alpha)
    cmp = Comparison(
        metric=metric,
        arm_x=arm_x,
        arm_y=arm_y,
        x=sx,
        y=sy,
        welch=w,
        alternative=alternative,
        permutation_p=p2,
        permutation_p_one_sided=p1,
        decision_p=p_decision,
        min_permutation_p=min_permutation_p(a.size, b.size, alternative),
        permutation_exact=permutation_is_exact(a.size, b.size),
        permutation_p_adjusted=p_adj,
        hedges_g=hedges_g(a, b),
        probability_of_improvement=poi,
        sign_flip_p=flip,
        min_sign_flip_p=min_sign_flip_p(a.size) if flip is not None else None,
        bootstrap_ci=bootstrap_ci(a, b, alpha),
        established=established,
        verdict="",
    )
    return replace(cmp, verdict=verdict_text(cmp, alpha, n_metrics))


def compare_many(
    values: dict[str, tuple[Sequence[float], Sequence[float]]],
    *,
    higher_is_better: dict[str, bool] | None = None,
    arm_x: str = "x",
    arm_y: str = "y",
    paired: bool = False,
    alpha: float = 0.05,
    alternative: Alternative = "two-sided",
) -> list[Comparison]:
    """Compare several metrics (one family); the decision p-values are Holm-corrected across them."""
    names = list(values)
    raw = [permutation_test(values[m][0], values[m][1], alternative) for m in names]
    adjusted = holm(raw) if len(names) > 1 else raw
    hib = higher_is_better or {}
    return [
        compare(
            m,
            values[m][0],
            values[m][1],
            arm_x=arm_x,
            arm_y=arm_y,
            higher_is_better=hib.get(m, True),
            paired=paired,
            alpha=alpha,
            adjusted_p=adj,
            n_metrics=len(names),
            alternative=alternative,
        )
        for m, adj in zip(names, adjusted, strict=True)
    ]


def _fmt(v: float) -> str:
    if not math.isfinite(v):
        return str(v)
    return f"{v:.3g}"


def verdict_text(c: Comparison, alpha: float, n_metrics: int) -> str:
    """The one sentence the data support. Never "no difference"; the design's power is the report's."""
    nx, ny = c.x.n, c.y.n
    diff = c.y.mean - c.x.mean
    holm_note = f", Holm-corrected over {n_metrics} tests" if n_metrics > 1 else ""
    sided = "" if c.alternative == "two-sided" else f" one-sided ({c.alternative})"
    test = "exact" if c.permutation_exact else "Monte Carlo permutation"
    p_name = f"adjusted {test}{sided} p" if n_metrics > 1 else f"{test}{sided} p"
    if c.welch is None:
        return f"{c.metric}: not established at n={nx} vs {ny}; too few seeds for an interval."
    w = c.welch
    ci = f"Welch 95% CI [{_fmt(w.ci_low)}, {_fmt(w.ci_high)}]"
    if c.established:
        direction = "higher" if diff > 0 else "lower"
        text = (
            f"{c.metric}: {c.arm_y} is {direction} than {c.arm_x} by {_fmt(abs(diff))} "
            f"({ci}; {p_name} = {_fmt(c.permutation_p_adjusted)}{holm_note}): established at n={nx} vs {ny}."
        )
        return text
    if c.x.sd == 0 and c.y.sd == 0 and c.x.mean == c.y.mean:
        text = (
            f"{c.metric}: not established at n={nx} vs {ny}; every seed of both arms gave {_fmt(c.x.mean)}, "
            f"with no spread across seeds, so these runs cannot separate the arms on this metric; "
            f"the smallest possible {test} p is {_fmt(c.min_permutation_p)}."
        )
        return text
    floor = c.min_permutation_p * max(1, n_metrics)
    if floor > alpha:
        holm_floor = f" (x {n_metrics} tests under Holm: {_fmt(floor)})" if n_metrics > 1 else ""
        text = (
            f"{c.metric}: not established at n={nx} vs {ny}; the smallest possible {test} p is "
            f"{_fmt(c.min_permutation_p)}{holm_floor} (> alpha = {alpha:g}), observed difference {_fmt(diff)} "
            f"({ci}, {p_name} = {_fmt(c.permutation_p_adjusted)}{holm_note})."
        )
    else:
        text = (
            f"{c.metric}: not established at n={nx} vs {ny} (observed difference {_fmt(diff)}, {ci}, "
            f"{p_name} = {_fmt(c.permutation_p_adjusted)}{holm_note})."
        )
    return text
