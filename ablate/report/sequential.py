"""Group-sequential designs: stop a study at the look where the answer is decided.

A sequential design fixes, before any run, the *looks* (seeds per arm at each interim
analysis, e.g. ``(3, 5, 7, 10)``) and an alpha-spending *boundary* (Lan-DeMets):

* ``obrien_fleming``: ``alpha(t) = 2 - 2 Phi(z_{1-alpha/2} / sqrt(t))`` two-sided
  (``1 - Phi(z_{1-alpha} / sqrt(t))`` one-sided): almost nothing is spent early.
* ``pocock``: ``alpha(t) = alpha ln(1 + (e - 1) t)``: evenly spent.

``t_k = looks[k] / looks[-1]`` is the information fraction. The nominal level of look k
is the one at which a standard normal statistic with the independent-increments
covariance of a score process (``corr(Z_i, Z_j) = sqrt(t_i / t_j)``) first crosses with
probability ``alpha(t_k) - alpha(t_{k-1})``; the levels are computed by recursive
numerical integration of the continuation density (Armitage, McPherson and Rowe 1969;
Jennison and Turnbull 2000, ch. 19) on a fixed grid, so the same design gives the same
numbers.

At look k the report's fixed-design rule is applied at the look's nominal level instead of
alpha: established when the permutation p of ``mean(y) - mean(x)`` is at most
``nominal_k / n_tests`` and Welch's ``1 - nominal_k`` interval excludes 0 on the same side.
An optional, non-binding futility threshold stops an interim look whose permutation p
exceeds it; the boundaries ignore it, so the type-I error can only fall.

The spending boundaries are exact for normal statistics; the permutation test's p is
discrete at small n (at 3 seeds per arm it is never below 0.1), so the rule's actual
operating characteristics are measured by seeded simulation of the rule itself
(:func:`operating_characteristics`), never assumed.

Pure numpy/scipy (no torch): ``ablate plan`` imports it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
from scipy import optimize
from scipy import stats as sps

from ablate.report.design import (
    DRAWS,
    SEED,
    Alternative,
    permutation_p,
    seeds_needed,
    welch_excludes_zero,
)
from ablate.report.stats import min_permutation_p

Boundary = Literal["obrien_fleming", "pocock"]
Decision = Literal["efficacy", "futility", "continue", "none"]
BOUNDARIES: tuple[str, ...] = ("obrien_fleming", "pocock")

#: Grid of the continuation density, points per unit sd of the score process: the nominal
#: levels are accurate to ~1e-8 at this spacing (checked against the one-look case).
GRID_PER_SD = 64
#: The score's continuation region is cut at this many sd (one-sided lower side).
GRID_SDS = 8.0


def spent(boundary: Boundary, alpha: float, t: float, alternative: Alternative) -> float:
    """Alpha spent up to information fraction ``t`` in (0, 1]."""
    if t <= 0:
        return 0.0
    t = min(t, 1.0)
    if boundary == "pocock":
        return alpha * math.log(1 + (math.e - 1) * t)
    if boundary == "obrien_fleming":
        if alternative == "two-sided":
            return float(2 - 2 * sps.norm.cdf(sps.norm.ppf(1 - alpha / 2) / math.sqrt(t)))
        return float(1 - sps.norm.cdf(sps.norm.ppf(1 - alpha) / math.sqrt(t)))
    raise ValueError(f"boundary must be one of {', '.join(BOUNDARIES)}, got {boundary!r}")


def _simpson_weights(n: int, h: float) -> np.ndarray:
    """Composite Simpson weights on ``n`` (odd) equally spaced points, spacing ``h``."""
    w = np.ones(n)
    w[1:-1:2] = 4.0
    w[2:-1:2] = 2.0
    return w * h / 3.0


def _grid(lo: float, hi: float, sd: float) -> np.ndarray:
    n = max(3, int(math.ceil((hi - lo) / sd * GRID_PER_SD)))
    n += 1 - n % 2  # odd, for Simpson
    return np.linspace(lo, hi, n)


def _crossing(
    c: float,
    grid: np.ndarray | None,
    density: np.ndarray | None,
    sd: float,
    root_t: float,
    two: bool,
) -> float:
    """P(not stopped before, and the score crosses ``c sqrt(t)`` at this look)."""
    b = c * root_t
    if grid is None or density is None:  # the first look: S_1 ~ N(0, t_1)
        upper = float(sps.norm.sf(b / sd))
        return 2 * upper if two else upper
    w = _simpson_weights(grid.size, grid[1] - grid[0])
    up = sps.norm.sf((b - grid) / sd)
    if two:
        up = up + sps.norm.cdf((-b - grid) / sd)
    return float(np.sum(w * density * up))


def _excess(c: float, *args: Any) -> float:
    *crossing_args, target = args
    return _crossing(c, *crossing_args) - target


@functools.lru_cache(maxsize=256)
def critical_values(
    fractions: tuple[float, ...], boundary: Boundary, alpha: float, alternative: Alternative
) -> tuple[float, ...]:
    """The z boundary ``c_k`` of each look (reject when ``|Z_k| >= c_k``, one-sided ``Z_k >= c_k``).

    ``fractions``: the information fraction of each look, increasing, the last 1.
    """
    two = alternative == "two-sided"
    out: list[float] = []
    # The score S_k = Z_k sqrt(t_k) has independent normal increments of variance dt.
    # density: the sub-density of S at the last look on ``grid``, for paths not yet stopped.
    grid: np.ndarray | None = None
    density: np.ndarray | None = None
    t_prev = 0.0
    for k, t in enumerate(fractions):
        target = spent(boundary, alpha, t, alternative) - spent(
            boundary, alpha, t_prev, alternative
        )
        sd = math.sqrt(t - t_prev)
        root_t = math.sqrt(t)

        if target <= 1e-15:
            c = math.inf
        else:
            args = (grid, density, sd, root_t, two, target)
            c = float(optimize.brentq(_excess, 0.0, 40.0, args=args, xtol=1e-12))
        out.append(c)
        if k + 1 == len(fractions):
            break
        b = c * root_t if math.isfinite(c) else GRID_SDS * max(root_t, 1.0) * 2
        lo = -b if two else -GRID_SDS * root_t
        new_grid = _grid(lo, b, sd)
        if grid is None:
            new_density = sps.norm.pdf(new_grid / sd) / sd
        else:
            w = _simpson_weights(grid.size, grid[1] - grid[0])
            kernel = sps.norm.pdf((new_grid[:, None] - grid[None, :]) / sd) / sd
            new_density = kernel @ (w * density)
        grid, density, t_prev = new_grid, new_density, t
    return tuple(out)


def nominal_levels(
    looks: tuple[int, ...], boundary: Boundary, alpha: float, alternative: Alternative
) -> tuple[float, ...]:
    """The p-value level of each look: ``P(|Z| >= c_k)`` (one-sided ``P(Z >= c_k)``)."""
    fractions = tuple(n / looks[-1] for n in looks)
    tails = 2.0 if alternative == "two-sided" else 1.0
    return tuple(
        float(tails * sps.norm.sf(c)) if math.isfinite(c) else 0.0
        for c in critical_values(fractions, boundary, alpha, alternative)
    )


@dataclass(frozen=True)
class LookDecision:
    """What the rule says at one look: ``efficacy``, ``futility`` or ``continue`` (last look: ``none``)."""

    look: int
    seeds_per_arm: int
    level: float
    p: float
    decision: Decision


def decide_look(
    x: np.ndarray,
    y: np.ndarray,
    *,
    level: float,
    last: bool,
    n_tests: int,
    alternative: Alternative,
    futility: float | None,
    sign: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The rule at one look for a batch x (R, n), y (R, n): (efficacy, futility, p), each (R,).

    ``sign``: the direction the rule may establish (two-sided: the observed one per row).
    """
    p = permutation_p(x, y, alternative)
    if alternative == "two-sided":
        sides = np.where(y.mean(axis=1) >= x.mean(axis=1), 1.0, -1.0)
        welch = np.where(
            sides > 0,
            welch_excludes_zero(x, y, level, alternative, 1.0),
            welch_excludes_zero(x, y, level, alternative, -1.0),
        )
    else:
        welch = welch_excludes_zero(x, y, level, alternative, sign)
    efficacy = welch & (p <= level / n_tests + 1e-12)
    stop_futile = np.zeros_like(efficacy)
    if futility is not None and not last:
        stop_futile = ~efficacy & (p > futility)
    return efficacy, stop_futile, p


@dataclass(frozen=True)
class OperatingCharacteristics:
    """A sequential rule's behaviour by seeded simulation, beside the fixed design of the same power."""

    looks: tuple[int, ...]
    boundary: str
    alpha: float
    alternative: str
    futility: float | None
    nominal_levels: tuple[float, ...]
    type_one_error: float
    type_one_error_se: float
    effect: float | None
    sd: float | None
    sd_other: float | None
    power: float | None
    expected_seeds_null: float
    expected_seeds_effect: float | None
    stop_at_look_effect: tuple[float, ...] | None
    max_seeds: int
    fixed_seeds_same_power: int | None
    draws: int
    #: seeds per arm of the looks whose nominal level is below the smallest attainable p
    cannot_stop: tuple[int, ...] = ()

    @property
    def controls_alpha(self) -> bool:
        """Type-I error within alpha plus two Monte Carlo standard errors."""
        return self.type_one_error <= self.alpha + 2 * self.type_one_error_se

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out["controls_alpha"] = self.controls_alpha
        return out

    def lines(self) -> list[str]:
        looks = ", ".join(map(str, self.looks))
        levels = ", ".join(f"{v:.3g}" for v in self.nominal_levels)
        out = [
            f"sequential design: looks at {looks} seeds per arm, {self.boundary} spending of "
            f"alpha {self.alpha:g}"
            + (f", non-binding futility above p {self.futility:g}" if self.futility else "")
            + f"; nominal levels {levels}",
            f"type-I error {self.type_one_error:.3f} (+-{self.type_one_error_se:.3f}, seeded "
            f"simulation of the rule, {self.draws} draws); expected seeds per arm under no "
            f"effect {self.expected_seeds_null:.1f} of at most {self.max_seeds}",
        ]
        if self.cannot_stop:
            out.append(
                f"the look(s) at {', '.join(map(str, self.cannot_stop))} seeds per arm cannot stop "
                "for a difference: their nominal level is below the smallest p the permutation "
                "test can give there (their share of alpha is spent on nothing)"
            )
        if not self.controls_alpha:
            out.append(
                f"this sequential rule does not hold alpha {self.alpha:g}: its simulated type-I "
                f"error is {self.type_one_error:.3f}; choose other looks or another boundary"
            )
        if self.power is not None and self.expected_seeds_effect is not None:
            fixed = (
                f"{self.fixed_seeds_same_power} seeds per arm"
                if self.fixed_seeds_same_power is not None
                else "no fixed design within the seed limit"
            )
            sd = (
                f"{self.sd:.3g}"
                if self.sd_other in (None, self.sd)
                else f"{self.sd:.3g} / {self.sd_other:.3g}"
            )
            out.append(
                f"power {self.power:.2f} for a difference of {self.effect:.3g} with per-seed sd "
                f"{sd}; expected seeds per arm under it {self.expected_seeds_effect:.1f}; "
                f"the fixed design of the same power needs {fixed}"
            )
        return out


def _simulate(
    looks: tuple[int, ...],
    levels: tuple[float, ...],
    *,
    effect: float,
    sd: float,
    sd_other: float,
    n_tests: int,
    alternative: Alternative,
    futility: float | None,
    draws: int,
    seed: int,
) -> tuple[float, float, np.ndarray]:
    """(P(efficacy), mean seeds per arm used, P(stop at look k)) for a true difference ``effect``."""
    rng = np.random.default_rng([seed, *looks, int(round(effect * 1e9))])
    x = rng.standard_normal((draws, looks[-1])) * sd
    y = rng.standard_normal((draws, looks[-1])) * sd_other + effect
    sign = 1.0 if alternative != "less" else -1.0
    running = np.ones(draws, dtype=bool)
    efficacy = np.zeros(draws, dtype=bool)
    used = np.full(draws, looks[-1], dtype=float)
    stops = np.zeros(len(looks))
    for k, (n, level) in enumerate(zip(looks, levels, strict=True)):
        idx = np.flatnonzero(running)
        if idx.size == 0:
            break
        last = k + 1 == len(looks)
        eff, fut, _ = decide_look(
            x[idx, :n],
            y[idx, :n],
            level=level,
            last=last,
            n_tests=n_tests,
            alternative=alternative,
            futility=futility,
            sign=sign,
        )
        stop = eff | fut | last
        efficacy[idx[eff]] = True
        used[idx[stop]] = n
        stops[k] = stop.sum() / draws
        running[idx[stop]] = False
    return float(efficacy.mean()), float(used.mean()), stops


@functools.lru_cache(maxsize=64)
def operating_characteristics(
    looks: tuple[int, ...],
    boundary: Boundary,
    *,
    alpha: float = 0.05,
    alternative: Alternative = "two-sided",
    n_tests: int = 1,
    futility: float | None = None,
    effect: float | None = None,
    sd: float | None = None,
    sd_other: float | None = None,
    target_power: float = 0.8,
    draws: int = DRAWS,
    seed: int = SEED,
) -> OperatingCharacteristics:
    """Type-I error, power, expected and maximum seeds per arm of the rule, by seeded simulation.

    Per-seed values are normal with sd ``sd`` (baseline) and ``sd_other`` (default ``sd``);
    where no sd is given, 1 (the type-I error of a location test does not depend on the
    scale); ``effect`` is the smallest effect of interest.
    """
    levels = nominal_levels(looks, boundary, alpha, alternative)
    kw: dict[str, Any] = {
        "n_tests": n_tests,
        "alternative": alternative,
        "futility": futility,
        "draws": draws,
        "seed": seed,
    }
    sd_other = sd if sd_other is None else sd_other
    null_sd, null_other = (sd, sd_other) if sd else (1.0, 1.0)
    t1, seeds_null, _ = _simulate(
        looks, levels, effect=0.0, sd=null_sd, sd_other=null_other or null_sd, **kw
    )
    power = seeds_effect = fixed = None
    stops: tuple[float, ...] | None = None
    if effect is not None and sd:
        signed = -abs(effect) if alternative == "less" else abs(effect)
        power, seeds_effect, stop_k = _simulate(
            looks, levels, effect=signed, sd=sd, sd_other=sd_other or sd, **kw
        )
        stops = tuple(float(s) for s in stop_k)
        fixed = seeds_needed(
            signed,
            sd,
            sd_other or sd,
            power=min(max(power, target_power), 0.99),
            alpha=alpha,
            n_tests=n_tests,
            alternative=alternative,
        )
    return OperatingCharacteristics(
        looks=looks,
        boundary=boundary,
        alpha=alpha,
        alternative=alternative,
        futility=futility,
        nominal_levels=levels,
        type_one_error=t1,
        type_one_error_se=math.sqrt(max(t1 * (1 - t1), 1e-12) / draws),
        effect=effect,
        sd=sd,
        sd_other=sd_other,
        power=power,
        expected_seeds_null=seeds_null,
        expected_seeds_effect=seeds_effect,
        stop_at_look_effect=stops,
        max_seeds=looks[-1],
        fixed_seeds_same_power=fixed,
        draws=draws,
        cannot_stop=tuple(
            n
            for n, level in zip(looks, levels, strict=True)
            if min_permutation_p(n, n, alternative) > level / n_tests
        ),
    )


def decide_one(
    x: np.ndarray,
    y: np.ndarray,
    *,
    level: float,
    last: bool,
    n_tests: int = 1,
    alternative: Alternative = "two-sided",
    futility: float | None = None,
) -> tuple[Decision, float]:
    """The rule at one look for one study's per-seed values x (n,), y (n,): (decision, p)."""
    eff, fut, p = decide_look(
        x[None, :],
        y[None, :],
        level=level,
        last=last,
        n_tests=n_tests,
        alternative=alternative,
        futility=futility,
        sign=-1.0 if alternative == "less" else 1.0,
    )
    decision: Decision = (
        "efficacy" if eff[0] else "futility" if fut[0] else "none" if last else "continue"
    )
    return decision, float(p[0])


def apply_looks(
    x: np.ndarray,
    y: np.ndarray,
    looks: tuple[int, ...],
    boundary: Boundary,
    *,
    alpha: float = 0.05,
    alternative: Alternative = "two-sided",
    n_tests: int = 1,
    futility: float | None = None,
) -> list[LookDecision]:
    """The rule applied look by look to one study's per-seed values (seed order = look order).

    Returns the decisions up to the look that stops (or every look the data cover).
    """
    levels = nominal_levels(looks, boundary, alpha, alternative)
    out: list[LookDecision] = []
    for k, (n, level) in enumerate(zip(looks, levels, strict=True)):
        if x.size < n or y.size < n:
            break
        decision, p = decide_one(
            x[:n],
            y[:n],
            level=level,
            last=k + 1 == len(looks),
            n_tests=n_tests,
            alternative=alternative,
            futility=futility,
        )
        out.append(LookDecision(k + 1, n, level, p, decision))
        if decision != "continue":
            break
    return out
