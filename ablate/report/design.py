"""What a design can show before any compute is spent: attainable p, power and seeds needed.

The decision rule these numbers are about is the one the report applies (see
:func:`ablate.report.compare.compare`): a difference is *established* when the exact
permutation p of ``mean(y) - mean(x)`` is at most the family's Holm-adjusted alpha and
Welch's interval (two-sided ``1 - alpha``, or its one-sided bound for a one-sided
alternative) excludes 0 on the same side.

* **Attainable p.** With ``n`` seeds per arm the exact permutation p cannot go below
  ``2 / C(2n, n)`` (two-sided) or ``1 / C(2n, n)`` (one-sided), and Holm's first step
  needs ``m * p <= alpha`` for a family of ``m`` tests. A design whose floor fails that
  can never establish anything: it is *exploratory* whatever the data.
* **Power** of that same rule for a true difference ``effect`` with per-seed SDs
  ``sd_x, sd_y`` (normal per-seed values): the fraction of simulated studies the rule
  establishes, each with its exact permutation p over all ``C(2n, n)`` splits. Holm is
  taken at its first-step level ``alpha / m`` (exact for one test, a lower bound else).
  Seeded Monte Carlo, :data:`DRAWS` draws, so the same inputs give the same number; its
  standard error is at most ``0.5 / sqrt(DRAWS)`` = 0.011, and :data:`TOLERANCE` (0.035)
  is the stated accuracy. Above :data:`EXACT_MAX_SEEDS` per arm the permutation p of
  each draw is itself estimated from :data:`RANDOM_SPLITS` seeded random splits.
* **Seeds needed**: the fewest seeds per arm, never fewer than the attainable-p floor
  allows, at which that power reaches the target (80%).

Pure numpy/scipy (no torch): ``ablate plan`` imports it.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

import numpy as np
from scipy import stats as sps

from ablate.report.stats import min_permutation_p

Alternative = Literal["two-sided", "greater", "less"]

DRAWS = 2000
TOLERANCE = 0.035
SEED = 20181012  # fixed: the power of one design is one number
EXACT_MAX_SEEDS = 8  # C(16, 8) = 12,870 splits per draw
RANDOM_SPLITS = 5_000
MAX_SEEDS = 200
_CHUNK_CELLS = 4_000_000  # draws x splits evaluated at once (32 MB of float64)


def floor_seeds(n_tests: int, alpha: float, alternative: Alternative = "two-sided") -> int:
    """The fewest seeds per arm with which Holm's first step can reach ``alpha`` over ``n_tests``."""
    n = 2
    while n_tests * min_permutation_p(n, n, alternative) > alpha:
        n += 1
    return n


@functools.lru_cache(maxsize=64)
def _split_weights(n_x: int, n_y: int, random_splits: int | None) -> np.ndarray:
    """(splits, n_x + n_y): row s gives ``mean(y) - mean(x)`` of split s as a dot product.

    Exact: every split. Otherwise ``random_splits`` seeded random splits plus the observed one.
    Pooled values are ordered x first, then y, so the observed split is "the last n_y".
    """
    n = n_x + n_y
    if random_splits is None:
        idx = np.array(list(itertools.combinations(range(n), n_y)), dtype=np.intp)
    else:
        rng = np.random.default_rng(SEED + n)
        idx = np.argsort(rng.random((random_splits, n)), axis=1)[:, :n_y]
        idx = np.vstack([np.arange(n_x, n)[None, :], idx])
    w = np.full((idx.shape[0], n), -1.0 / n_x)
    np.put_along_axis(w, idx, 1.0 / n_y, axis=1)
    return w


def permutation_p(
    x: np.ndarray, y: np.ndarray, alternative: Alternative = "two-sided"
) -> np.ndarray:
    """Permutation p of ``mean(y) - mean(x)`` for a batch of studies: x (R, n_x), y (R, n_y) -> (R,).

    Exact (every split) up to :data:`EXACT_MAX_SEEDS` per arm; beyond, estimated from
    :data:`RANDOM_SPLITS` seeded random splits (plus the observed one).
    """
    r, n_x = x.shape
    n_y = y.shape[1]
    exact = max(n_x, n_y) <= EXACT_MAX_SEEDS
    w = _split_weights(n_x, n_y, None if exact else RANDOM_SPLITS)
    mirrored = exact and n_x == n_y
    if mirrored:
        # Each split's complement has the opposite statistic: half the splits carry it all.
        w = w[w[:, 0] > 0]
    pooled = np.concatenate([x, y], axis=1)
    observed = y.mean(axis=1) - x.mean(axis=1)
    out = np.empty(r)
    step = max(1, _CHUNK_CELLS // w.shape[0])
    for lo in range(0, r, step):
        null = pooled[lo : lo + step] @ w.T  # (chunk, splits)
        obs = observed[lo : lo + step, None]
        tol = 1e-9 * np.maximum(1.0, np.abs(null).max(axis=1, keepdims=True))
        if alternative == "two-sided":
            p = (np.abs(null) >= np.abs(obs) - tol).mean(axis=1)
        else:
            sign = 1.0 if alternative == "greater" else -1.0
            p = (sign * null >= sign * obs - tol).mean(axis=1)
            if mirrored:
                p = (p + (-sign * null >= sign * obs - tol).mean(axis=1)) / 2
        out[lo : lo + step] = p
    return out


def welch_excludes_zero(
    x: np.ndarray, y: np.ndarray, alpha: float, alternative: Alternative, sign: float
) -> np.ndarray:
    """Whether Welch's interval of ``mean(y) - mean(x)`` excludes 0 on the side of ``sign``: (R,) bool.

    Two-sided: the ``1 - alpha`` interval; one-sided: its ``1 - alpha`` bound.
    """
    n_x, n_y = x.shape[1], y.shape[1]
    vx = x.var(axis=1, ddof=1) / n_x
    vy = y.var(axis=1, ddof=1) / n_y
    se = np.sqrt(vx + vy)
    with np.errstate(divide="ignore", invalid="ignore"):
        df = (vx + vy) ** 2 / (vx**2 / (n_x - 1) + vy**2 / (n_y - 1))
        t = (y.mean(axis=1) - x.mean(axis=1)) / se
    q = 1 - alpha / 2 if alternative == "two-sided" else 1 - alpha
    crit = sps.t.ppf(q, np.where(np.isfinite(df), df, 1e9))
    return np.nan_to_num(sign * t, nan=0.0) > crit


@functools.lru_cache(maxsize=256)
def rule_power(
    n: int,
    effect: float,
    sd_x: float,
    sd_y: float | None = None,
    *,
    alpha: float = 0.05,
    n_tests: int = 1,
    alternative: Alternative = "two-sided",
    draws: int = DRAWS,
    seed: int = SEED,
) -> float:
    """Power of the report's rule at ``n`` seeds per arm for a true ``mean(y) - mean(x) = effect``.

    Per-seed values are normal with SDs ``sd_x`` (baseline) and ``sd_y`` (default ``sd_x``);
    the permutation test is taken at ``alpha / n_tests`` (Holm's first step), Welch at
    ``alpha``. 0 exactly when the attainable p cannot reach ``alpha / n_tests``.
    """
    sd_y = sd_x if sd_y is None else sd_y
    if n < 2 or min_permutation_p(n, n, alternative) > alpha / n_tests:
        return 0.0
    if alternative == "greater" and effect <= 0 or alternative == "less" and effect >= 0:
        return 0.0  # the rule only establishes the pre-registered direction
    if effect == 0:
        return 0.0
    rng = np.random.default_rng([seed, n])
    x = rng.standard_normal((draws, n)) * sd_x
    y = rng.standard_normal((draws, n)) * sd_y + effect
    established = rule_decisions(
        x, y, alpha=alpha, n_tests=n_tests, alternative=alternative, sign=math.copysign(1, effect)
    )
    return float(established.mean())


def rule_decisions(
    x: np.ndarray,
    y: np.ndarray,
    *,
    alpha: float,
    n_tests: int,
    alternative: Alternative,
    sign: float,
) -> np.ndarray:
    """The report's verdict for a batch of studies x (R, n_x), y (R, n_y): established on ``sign``'s side, (R,) bool."""
    passed = welch_excludes_zero(x, y, alpha, alternative, sign)
    if passed.any():
        p = permutation_p(x[passed], y[passed], alternative)
        passed[passed] = p <= alpha / n_tests + 1e-12
    return passed


@functools.lru_cache(maxsize=64)
def seeds_needed(
    effect: float,
    sd_x: float,
    sd_y: float | None = None,
    *,
    power: float = 0.8,
    alpha: float = 0.05,
    n_tests: int = 1,
    alternative: Alternative = "two-sided",
    draws: int = DRAWS,
) -> int | None:
    """Fewest seeds per arm (>= the attainable-p floor) at which :func:`rule_power` >= ``power``.

    None when no effect is given or more than :data:`MAX_SEEDS` would be needed.
    """
    sd_y = sd_x if sd_y is None else sd_y
    if effect == 0 or not math.isfinite(effect):
        return None
    low = floor_seeds(n_tests, alpha, alternative)

    def ok(n: int) -> bool:
        return (
            rule_power(
                n,
                effect,
                sd_x,
                sd_y,
                alpha=alpha,
                n_tests=n_tests,
                alternative=alternative,
                draws=draws,
            )
            >= power
        )

    # A normal-theory first guess, then walk: a handful of simulations, not one per n.
    tails = 2 if alternative == "two-sided" else 1
    z = sps.norm.ppf(1 - alpha / n_tests / tails) + sps.norm.ppf(power)
    guess = math.ceil(z**2 * (sd_x**2 + sd_y**2) / effect**2) if sd_x + sd_y > 0 else low
    n = min(max(low, guess), MAX_SEEDS)
    if ok(n):
        while n - 1 >= low and ok(n - 1):
            n -= 1
        return n
    while n < MAX_SEEDS:
        n += 1
        if ok(n):
            return n
    return None


# --------------------------------------------------------------------------- a design's feasibility


@dataclass(frozen=True)
class TestPower:
    """The power of one confirmatory test for the smallest effect of interest."""

    metric: str
    effect: float | None
    sd_baseline: float | None
    sd_other: float | None
    noise_source: str  # "analysis.noise_sd", "pilot <dir>", or "none"
    power: float | None
    seeds_needed: int | None


@dataclass(frozen=True)
class Feasibility:
    """What a design (seeds per arm, arms, confirmatory family, alpha) can show; ``--json`` carries it."""

    seeds_per_arm: int
    baseline: str
    others: tuple[str, ...]
    family: tuple[str, ...]
    n_tests: int
    alpha: float
    alternative: Alternative
    holm_first_alpha: float
    min_p: float
    can_reach_alpha: bool
    floor_seeds_per_arm: int
    target_power: float
    tests: tuple[TestPower, ...] = field(default=())
    draws: int = DRAWS
    tolerance: float = TOLERANCE

    @property
    def exploratory(self) -> bool:
        return not self.can_reach_alpha

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["exploratory"] = self.exploratory
        out["rule"] = RULE
        return out

    def unreachable_line(self) -> str:
        """The one plain line a design that can never reach alpha gets."""
        return (
            f"this design cannot reach alpha = {self.alpha:g}: with {self.seeds_per_arm} seeds per arm "
            f"the smallest exact p is {_g(self.min_p)}"
            + (f" (x {self.n_tests} tests under Holm)" if self.n_tests > 1 else "")
            + f"; its verdicts are exploratory (at least {self.floor_seeds_per_arm} seeds per arm can reach it)"
        )

    def lines(self) -> list[str]:
        direction = _direction(self.alternative, self.baseline, self.others)
        fam = ", ".join(self.family) if self.family else "(empty)"
        out = [
            f"design: {self.seeds_per_arm} seeds per arm; confirmatory family {fam} "
            f"({self.n_tests} test{'s' if self.n_tests != 1 else ''}), alpha {self.alpha:g} {direction}"
            + (
                f", Holm: the first test needs p <= {_g(self.holm_first_alpha)}"
                if self.n_tests > 1
                else ""
            )
        ]
        if self.can_reach_alpha:
            out.append(
                f"smallest attainable p: {_g(self.min_p)} ({_test_name(self.seeds_per_arm)}, "
                f"{self.seeds_per_arm} vs {self.seeds_per_arm}) <= {_g(self.holm_first_alpha)}: "
                "this design can reach alpha"
            )
        else:
            out.append(self.unreachable_line())
        for t in self.tests:
            if t.effect is None:
                out.append(f"power ({t.metric}): no smallest effect of interest given")
                continue
            if t.power is None:
                out.append(
                    f"power ({t.metric}): no noise estimate (give analysis.noise_sd or --pilot DIR)"
                )
                continue
            sd = (
                _g(t.sd_baseline)
                if t.sd_baseline == t.sd_other
                else f"{_g(t.sd_baseline)} / {_g(t.sd_other)}"
            )
            need = (
                f"{t.seeds_needed} seeds per arm"
                if t.seeds_needed is not None
                else f"more than {MAX_SEEDS} seeds per arm"
            )
            out.append(
                f"power ({t.metric}): {t.power:.2f} for a difference of {_g(t.effect)} with per-seed sd {sd} "
                f"({t.noise_source}); {self.target_power:.0%} power needs {need} "
                f"(seeded Monte Carlo, {self.draws} draws, +-{self.tolerance})"
            )
        return out


RULE = (
    "established when the permutation p (exact, or Monte Carlo beyond enumeration) <= the "
    "Holm-adjusted alpha and Welch's interval excludes 0 in the same direction"
)


def _test_name(seeds_per_arm: int) -> str:
    from ablate.report.stats import MONTE_CARLO_SPLITS, permutation_is_exact

    if permutation_is_exact(seeds_per_arm, seeds_per_arm):
        return "exact permutation"
    return f"Monte Carlo permutation over {MONTE_CARLO_SPLITS:,} random splits"


def _g(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def _direction(alternative: Alternative, baseline: str, others: tuple[str, ...]) -> str:
    other = others[0] if len(others) == 1 else "each other arm"
    if alternative == "two-sided":
        return f"two-sided ({other} - {baseline})"
    sign = ">" if alternative == "greater" else "<"
    return f"one-sided ({other} - {baseline} {sign} 0)"


def feasibility(
    *,
    seeds_per_arm: int,
    baseline: str,
    others: tuple[str, ...],
    family: tuple[str, ...],
    alpha: float,
    alternative: Alternative,
    effects: dict[str, float | None],
    noise: dict[str, tuple[float, float]],
    noise_source: str,
    target_power: float = 0.8,
) -> Feasibility:
    """The design's feasibility. ``noise``: metric -> (sd of the baseline arm, sd of the other)."""
    n_tests = max(1, len(family) * len(others))
    first = alpha / n_tests
    p_min = min_permutation_p(seeds_per_arm, seeds_per_arm, alternative)
    tests = []
    for metric in family:
        effect = effects.get(metric)
        sds = noise.get(metric)
        if effect is None or sds is None:
            tests.append(
                TestPower(metric, effect, None, None, noise_source if sds else "none", None, None)
            )
            continue
        signed = -effect if alternative == "less" else effect
        kw: dict[str, Any] = {"alpha": alpha, "n_tests": n_tests, "alternative": alternative}
        tests.append(
            TestPower(
                metric=metric,
                effect=effect,
                sd_baseline=sds[0],
                sd_other=sds[1],
                noise_source=noise_source,
                power=rule_power(seeds_per_arm, signed, sds[0], sds[1], **kw),
                seeds_needed=seeds_needed(signed, sds[0], sds[1], power=target_power, **kw),
            )
        )
    return Feasibility(
        seeds_per_arm=seeds_per_arm,
        baseline=baseline,
        others=others,
        family=family,
        n_tests=n_tests,
        alpha=alpha,
        alternative=alternative,
        holm_first_alpha=first,
        min_p=p_min,
        can_reach_alpha=n_tests * p_min <= alpha,
        floor_seeds_per_arm=floor_seeds(n_tests, alpha, alternative),
        target_power=target_power,
        tests=tuple(tests),
    )
