"""Statistics for comparing two arms of an ablation over a handful of seeds.

Pure numpy/scipy, no torch. Every function takes per-seed values (1-d arrays of
shape ``(n,)``) and returns plain floats or small frozen dataclasses, so the report
can serialise them and the tests can check them against published answers.

The conventions, stated once:

* ``x`` is the baseline arm, ``y`` the alternative; a difference is ``mean(y) - mean(x)``.
* Intervals are 95% by default (``alpha = 0.05``), two-sided.
* Exact tests enumerate every split (permutation) or every sign pattern (sign-flip),
  so their p-values are exact, and so is the floor they cannot go under with few
  seeds (3 vs 3: 2/20 = 0.10 two-sided). With more seeds than enumeration allows
  (``MAX_EXACT_SPLITS``) they are Monte Carlo tests over a fixed set of random splits.
* Intervals respect the metric's range: given ``bounds`` (rates ``(0, 1)``, counts
  ``(0, None)``), a t-interval is clipped to it. Clipping keeps the coverage exactly
  (the true mean lies in the range, so it is in the clipped interval whenever it is in
  the unclipped one) and only removes values the metric cannot take; a difference of
  two such means is clipped to ``(low - high, high - low)``.
* The power of the report's decision rule is :mod:`ablate.report.design`'s. The
  Colas, Sigaud and Oudeyer (2018) one-sided Welch formulas below are kept as
  references (the tests compare against them); the verdict does not use them.

The comparison of two arms that the report makes from these, and its verdict sentence,
are :mod:`ablate.report.compare`'s.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
from scipy import stats as sps

Alternative = Literal["two-sided", "greater", "less"]

# Exact enumeration up to this many splits / sign patterns (11 vs 11 seeds; 20 pairs).
# Beyond it a test draws MONTE_CARLO_SPLITS random splits (sign patterns) from
# MONTE_CARLO_SEED, the same ones on every run, and its p is (1 + as extreme) / (1 + draws)
# (Phipson and Smyth 2010: a valid p, never 0, never below 1 / (1 + draws)); the report says
# which test gave each p.
MAX_EXACT_SPLITS = 2_000_000
MONTE_CARLO_SPLITS = 200_000
MONTE_CARLO_SEED = 0
_MC_CHUNK = 20_000  # draws generated at once


def as_1d(values: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64).reshape(-1)
    if a.size == 0:
        raise ValueError(f"{name} is empty")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} holds a non-finite value: {a.tolist()}")
    return a


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


@dataclass(frozen=True)
class Result:
    def to_dict(self) -> dict[str, Any]:
        return _jsonable(asdict(self))


# --------------------------------------------------------------------------- one arm


@dataclass(frozen=True)
class ArmSummary(Result):
    """Per-arm description of one metric over seeds."""

    values: tuple[float, ...]
    n: int
    mean: float
    sd: float  # sample SD (ddof=1); nan at n = 1
    median: float
    ci_low: float  # t-interval for the mean, clipped to the metric's bounds; nan at n = 1
    ci_high: float
    clipped: bool = False  # an end of the t-interval lay outside the bounds and was clipped


Bounds = tuple[float | None, float | None]


def clip_interval(lo: float, hi: float, bounds: Bounds | None) -> tuple[float, float, bool]:
    """``(lo, hi)`` clipped to ``bounds``; the third value says whether anything was clipped."""
    if bounds is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return lo, hi, False
    low, high = bounds
    new_lo = lo if low is None else max(lo, low)
    new_hi = hi if high is None else min(hi, high)
    return new_lo, new_hi, (new_lo, new_hi) != (lo, hi)


def difference_bounds(bounds: Bounds | None) -> Bounds | None:
    """The range of a difference of two means that each lie in ``bounds``."""
    if bounds is None or bounds[0] is None or bounds[1] is None:
        return None
    return (bounds[0] - bounds[1], bounds[1] - bounds[0])


def summarize(
    values: Sequence[float] | np.ndarray, alpha: float = 0.05, bounds: Bounds | None = None
) -> ArmSummary:
    """Mean, sample SD, median and the ``1 - alpha`` t-interval of the mean of ``values`` (n,).

    ``bounds``: the range of the metric (``None`` ends: unbounded); the interval is clipped to it.
    """
    a = as_1d(values, "values")
    n = a.size
    mean = float(a.mean())
    clipped = False
    if n > 1:
        sd = float(a.std(ddof=1))
        half = float(sps.t.ppf(1 - alpha / 2, n - 1)) * sd / math.sqrt(n)
        lo, hi, clipped = clip_interval(mean - half, mean + half, bounds)
    else:
        sd, lo, hi = math.nan, math.nan, math.nan
    return ArmSummary(tuple(float(v) for v in a), n, mean, sd, float(np.median(a)), lo, hi, clipped)


# --------------------------------------------------------------------------- Welch


@dataclass(frozen=True)
class WelchResult(Result):
    difference: float  # mean_y - mean_x
    ci_low: float
    ci_high: float
    t: float
    df: float
    p: float  # two-sided
    clipped: bool = False  # the interval was clipped to the range a difference can take


def welch_df(sd_x: float, n_x: int, sd_y: float, n_y: int) -> float:
    """Welch-Satterthwaite degrees of freedom."""
    vx, vy = sd_x**2 / n_x, sd_y**2 / n_y
    denom = vx**2 / (n_x - 1) + vy**2 / (n_y - 1)
    return (vx + vy) ** 2 / denom if denom > 0 else math.inf


def welch_from_stats(
    mean_x: float, sd_x: float, n_x: int, mean_y: float, sd_y: float, n_y: int, alpha: float = 0.05
) -> WelchResult:
    """Welch's unequal-variance t-test and interval for ``mean_y - mean_x`` from summary statistics."""
    if n_x < 2 or n_y < 2:
        raise ValueError(f"Welch's test needs at least 2 values per arm, got {n_x} and {n_y}")
    diff = mean_y - mean_x
    se = math.sqrt(sd_x**2 / n_x + sd_y**2 / n_y)
    df = welch_df(sd_x, n_x, sd_y, n_y)
    if se == 0.0:
        # Both arms constant: the difference is known exactly, and a test is meaningless.
        t = math.inf if diff > 0 else -math.inf if diff < 0 else math.nan
        p = 0.0 if diff != 0 else 1.0
        return WelchResult(diff, diff, diff, t, math.inf, p)
    t = diff / se
    p = float(2 * sps.t.sf(abs(t), df))
    half = float(sps.t.ppf(1 - alpha / 2, df)) * se
    return WelchResult(diff, diff - half, diff + half, t, df, p)


def welch(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    alpha: float = 0.05,
    bounds: Bounds | None = None,
) -> WelchResult:
    """Welch's test for per-seed values ``x`` (n_x,) and ``y`` (n_y,).

    ``bounds``: the range of the difference (see :func:`difference_bounds`); the interval is clipped to it.
    """
    a, b = as_1d(x, "x"), as_1d(y, "y")
    if a.size < 2 or b.size < 2:
        raise ValueError(f"Welch's test needs at least 2 values per arm, got {a.size} and {b.size}")
    w = welch_from_stats(
        float(a.mean()),
        float(a.std(ddof=1)),
        a.size,
        float(b.mean()),
        float(b.std(ddof=1)),
        b.size,
        alpha,
    )
    lo, hi, clipped = clip_interval(w.ci_low, w.ci_high, bounds)
    return WelchResult(w.difference, lo, hi, w.t, w.df, w.p, clipped) if clipped else w


# --------------------------------------------------------------------------- exact tests


def _tail_hits(null: np.ndarray, observed: float, alternative: Alternative) -> np.ndarray:
    """(k,) bool: the null statistics at least as extreme as ``observed``."""
    # A relative tolerance so that float noise in the sums does not drop the observed split itself.
    tol = 1e-12 * max(1.0, abs(observed), float(np.max(np.abs(null))))
    if alternative == "two-sided":
        return np.abs(null) >= abs(observed) - tol
    if alternative == "greater":
        return null >= observed - tol
    if alternative == "less":
        return null <= observed + tol
    raise ValueError(f"alternative must be two-sided, greater or less, got {alternative!r}")


def _tail_p(null: np.ndarray, observed: float, alternative: Alternative) -> float:
    return float(_tail_hits(null, observed, alternative).mean())


def _monte_carlo_p(null: np.ndarray, observed: float, alternative: Alternative) -> float:
    hits = int(np.count_nonzero(_tail_hits(null, observed, alternative)))
    return (1 + hits) / (1 + null.size)


def permutation_is_exact(n_x: int, n_y: int) -> bool:
    """Whether :func:`permutation_test` enumerates every split at these arm sizes."""
    return math.comb(n_x + n_y, n_y) <= MAX_EXACT_SPLITS


def sign_flip_is_exact(n: int) -> bool:
    """Whether :func:`sign_flip_test` enumerates every sign pattern of ``n`` pairs."""
    return 2**n <= MAX_EXACT_SPLITS


@functools.lru_cache(maxsize=4)
def _random_splits(n: int, n_y: int) -> np.ndarray:
    """(MONTE_CARLO_SPLITS, n_y) indices into the pooled values: each row one random split's y."""
    rng = np.random.default_rng(MONTE_CARLO_SEED)
    rows = []
    for start in range(0, MONTE_CARLO_SPLITS, _MC_CHUNK):
        k = min(_MC_CHUNK, MONTE_CARLO_SPLITS - start)
        rows.append(np.argsort(rng.random((k, n)), axis=1)[:, :n_y])
    out = np.concatenate(rows)
    out.flags.writeable = False
    return out


@functools.lru_cache(maxsize=4)
def _random_signs(n: int) -> np.ndarray:
    """(MONTE_CARLO_SPLITS, n) random signs, +1 or -1 with probability 1/2 each."""
    rng = np.random.default_rng(MONTE_CARLO_SEED)
    out = np.where(rng.random((MONTE_CARLO_SPLITS, n)) < 0.5, 1.0, -1.0)
    out.flags.writeable = False
    return out


def permutation_test(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    alternative: Alternative = "two-sided",
) -> float:
    """Permutation p-value for ``mean(y) - mean(x)``: exact over all C(n_x + n_y, n_y) splits
    where they can be enumerated (:func:`permutation_is_exact`), else Monte Carlo.

    ``greater``: the alternative that ``y`` is larger. The observed split counts as
    one of the splits, so p is never below ``1 / C(n_x + n_y, n_y)`` (Monte Carlo: never
    below ``1 / (1 + MONTE_CARLO_SPLITS)``).
    """
    a, b = as_1d(x, "x"), as_1d(y, "y")
    pooled = np.concatenate([a, b])
    n, ny = pooled.size, b.size
    total = pooled.sum()
    exact = permutation_is_exact(a.size, b.size)
    if exact:
        idx = np.array(list(itertools.combinations(range(n), ny)), dtype=np.intp)
    else:
        idx = _random_splits(n, ny)
    sum_y = pooled[idx].sum(axis=1)
    null = sum_y / ny - (total - sum_y) / (n - ny)
    observed = float(b.mean() - a.mean())
    return (
        _tail_p(null, observed, alternative)
        if exact
        else _monte_carlo_p(null, observed, alternative)
    )


def min_permutation_p(n_x: int, n_y: int, alternative: Alternative = "two-sided") -> float:
    """The smallest p the exact permutation test can give with these arm sizes (fully separated arms)."""
    splits = math.comb(n_x + n_y, n_y)
    # Two-sided, the mirror split is as extreme only when the arms are the same size.
    extreme = 2 if (alternative == "two-sided" and n_x == n_y) else 1
    if not permutation_is_exact(n_x, n_y):
        return max(extreme / splits, 1 / (1 + MONTE_CARLO_SPLITS))
    return extreme / splits


def sign_flip_test(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    alternative: Alternative = "two-sided",
) -> float:
    """Paired sign-flip p-value for the mean of ``y - x``: exact over all 2**n sign patterns
    where they can be enumerated (:func:`sign_flip_is_exact`), else Monte Carlo.

    ``x[i]`` and ``y[i]`` are the two arms' values at the same seed.
    """
    a, b = as_1d(x, "x"), as_1d(y, "y")
    if a.size != b.size:
        raise ValueError(f"paired values need equal lengths, got {a.size} and {b.size}")
    d = b - a
    if sign_flip_is_exact(d.size):
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=d.size)))
        return _tail_p((signs * d).mean(axis=1), float(d.mean()), alternative)
    null = (_random_signs(d.size) * d).mean(axis=1)
    return _monte_carlo_p(null, float(d.mean()), alternative)


def min_sign_flip_p(n: int, alternative: Alternative = "two-sided") -> float:
    """The smallest p the paired sign-flip test can give with ``n`` pairs."""
    floor = (2 if alternative == "two-sided" else 1) / 2**n
    return floor if sign_flip_is_exact(n) else max(floor, 1 / (1 + MONTE_CARLO_SPLITS))


# --------------------------------------------------------------------------- effect sizes


def hedges_g(x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray) -> float:
    """Hedges' g of ``y`` over ``x``: Cohen's d on the pooled SD, times the small-sample correction J."""
    a, b = as_1d(x, "x"), as_1d(y, "y")
    nx, ny = a.size, b.size
    if nx < 2 or ny < 2:
        return math.nan
    df = nx + ny - 2
    pooled = math.sqrt(((nx - 1) * a.var(ddof=1) + (ny - 1) * b.var(ddof=1)) / df)
    diff = float(b.mean() - a.mean())
    if pooled == 0.0:
        return math.nan if diff == 0 else math.copysign(math.inf, diff)
    # Exact correction J = Gamma(df/2) / (sqrt(df/2) Gamma((df-1)/2)), in logs for stability.
    j = math.exp(math.lgamma(df / 2) - math.lgamma((df - 1) / 2)) / math.sqrt(df / 2)
    return j * diff / pooled


def probability_of_improvement(
    x: Sequence[float] | Sequence[Sequence[float]] | np.ndarray,
    y: Sequence[float] | Sequence[Sequence[float]] | np.ndarray,
) -> float:
    """P(X > Y), ties counted half: Mann-Whitney U / (n_x n_y), averaged over tasks (as rliable).

    ``x`` is ``(n_x,)`` or ``(n_x runs, n_tasks)``, ``y`` likewise with the same tasks.
    Note the direction: this is the probability that a run of ``x`` beats one of ``y``.
    """
    a = np.asarray(x, dtype=np.float64)
    b = np.asarray(y, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None]
    if b.ndim == 1:
        b = b[:, None]
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"x and y need the same tasks, got shapes {a.shape} and {b.shape}")
    per_task = []
    for k in range(a.shape[1]):
        xk, yk = a[:, k][:, None], b[:, k][None, :]
        u = float((xk > yk).sum() + 0.5 * (xk == yk).sum())
        per_task.append(u / (a.shape[0] * b.shape[0]))
    return float(np.mean(per_task))


# --------------------------------------------------------------------------- power (Colas et al. 2018)


def colas_beta(effect: float, sd_x: float, sd_y: float, n: int, alpha: float = 0.05) -> float:
    """Type-II error of a one-sided Welch test at level ``alpha`` with ``n`` seeds per arm.

    beta = F_t(t_{1-alpha, nu} - effect / sqrt((sd_x^2 + sd_y^2) / n); nu), with nu the
    Welch-Satterthwaite df at ``n`` per arm (Colas et al. 2018, eq. for beta).
    """
    if n < 2:
        return math.nan
    var = sd_x**2 + sd_y**2
    if var == 0.0:
        return 0.0 if effect != 0 else 1.0 - alpha
    nu = welch_df(sd_x, n, sd_y, n)
    return float(sps.t.cdf(sps.t.ppf(1 - alpha, nu) - abs(effect) / math.sqrt(var / n), nu))


def smallest_detectable_effect(
    sd_x: float, sd_y: float, n: int, power: float = 0.8, alpha: float = 0.05
) -> float:
    """The smallest true difference a one-sided Welch test detects with ``power`` at ``n`` seeds per arm.

    Solves colas_beta(effect) = 1 - power: effect = (t_{1-alpha} + t_{power}) * sqrt((sd_x^2+sd_y^2)/n).
    """
    if n < 2:
        return math.nan
    var = sd_x**2 + sd_y**2
    nu = welch_df(sd_x, n, sd_y, n) if var > 0 else math.inf
    return float((sps.t.ppf(1 - alpha, nu) + sps.t.ppf(power, nu)) * math.sqrt(var / n))


def seeds_needed(
    effect: float,
    sd_x: float,
    sd_y: float,
    power: float = 0.8,
    alpha: float = 0.05,
    max_n: int = 10_000,
) -> int | None:
    """Fewest seeds per arm for which colas_beta(effect) <= 1 - power; None if beyond ``max_n`` or effect is 0."""
    if effect == 0 or not math.isfinite(effect):
        return None
    if sd_x**2 + sd_y**2 == 0.0:
        return 2
    for n in range(2, max_n + 1):
        if colas_beta(effect, sd_x, sd_y, n, alpha) <= 1 - power:
            return n
    return None


# --------------------------------------------------------------------------- bootstrap, multiplicity


BOOTSTRAP_MIN_N = 10


def bootstrap_ci(
    x: Sequence[float] | np.ndarray,
    y: Sequence[float] | np.ndarray,
    alpha: float = 0.05,
    n_resamples: int = 10_000,
    seed: int = 0,
) -> tuple[float, float] | None:
    """Approximate percentile-bootstrap interval of ``mean(y) - mean(x)``; None below n = 10 per arm.

    With fewer seeds the bootstrap distribution is too coarse to mean anything, so none is given.
    Seeded, so a report is reproducible.
    """
    a, b = as_1d(x, "x"), as_1d(y, "y")
    if min(a.size, b.size) < BOOTSTRAP_MIN_N:
        return None
    rng = np.random.default_rng(seed)
    ma = a[rng.integers(0, a.size, (n_resamples, a.size))].mean(axis=1)
    mb = b[rng.integers(0, b.size, (n_resamples, b.size))].mean(axis=1)
    lo, hi = np.quantile(mb - ma, [alpha / 2, 1 - alpha / 2])
    return float(lo), float(hi)


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm-Bonferroni adjusted p-values, in the input order (monotone, capped at 1)."""
    p = np.asarray(p_values, dtype=np.float64)
    m = p.size
    order = np.argsort(p, kind="stable")
    adjusted = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        adjusted[i] = running
    return adjusted.tolist()
