"""The design's power is that of the rule the report applies, checked against simulations.

Tolerance: the design's power is a seeded Monte Carlo over ``design.DRAWS`` (2,000)
draws, the check below another over ``CHECK_DRAWS`` (4,000) with another seed; their
difference has a standard error of at most sqrt(0.25/2000 + 0.25/4000) = 0.014, and
``TOL`` = 0.05 is more than 3.5 of them.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats as sps

from ablate.report import compare, design, stats

TOL = 0.05
CHECK_DRAWS = 4000


def _exact_p_two_sided(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """An independent exact permutation test: every split as a boolean mask, (R,) p-values."""
    r, n = x.shape
    pooled = np.concatenate([x, y], axis=1)
    masks = np.zeros((math.comb(2 * n, n), 2 * n), dtype=bool)
    for i, ys in enumerate(itertools.combinations(range(2 * n), n)):
        masks[i, list(ys)] = True
    out = np.empty(r)
    for lo in range(0, r, 250):  # 250 draws at a time: 25 MB at 8 vs 8
        chunk = pooled[lo : lo + 250]
        sum_y = chunk @ masks.T.astype(float)
        null = sum_y / n - (chunk.sum(axis=1, keepdims=True) - sum_y) / n
        obs = chunk[:, n:].mean(axis=1, keepdims=True) - chunk[:, :n].mean(axis=1, keepdims=True)
        out[lo : lo + 250] = (np.abs(null) >= np.abs(obs) - 1e-9).mean(axis=1)
    return out


def _simulated_power(n: int, effect: float, sd: float, alpha: float = 0.05) -> float:
    """The rule as the report states it, simulated independently of ablate.report.design."""
    rng = np.random.default_rng(7)
    x = rng.normal(0.0, sd, (CHECK_DRAWS, n))
    y = rng.normal(effect, sd, (CHECK_DRAWS, n))
    vx, vy = x.var(axis=1, ddof=1) / n, y.var(axis=1, ddof=1) / n
    df = (vx + vy) ** 2 / (vx**2 / (n - 1) + vy**2 / (n - 1))
    half = sps.t.ppf(1 - alpha / 2, df) * np.sqrt(vx + vy)
    diff = y.mean(axis=1) - x.mean(axis=1)
    welch_ok = diff - half > 0
    return float((welch_ok & (_exact_p_two_sided(x, y) <= alpha)).mean())


def test_the_independent_permutation_test_is_the_reports():
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=(5, 5)), rng.normal(0.5, 1, (5, 5))
    ours = _exact_p_two_sided(x, y)
    assert ours == pytest.approx([stats.permutation_test(x[i], y[i]) for i in range(5)])


@pytest.mark.parametrize("n", [3, 5, 8])
@pytest.mark.parametrize("alternative", ["two-sided", "greater"])
def test_rule_decisions_equal_the_reports_verdict_draw_by_draw(n, alternative):
    rng = np.random.default_rng(n)
    x = rng.normal(0.0, 0.1, (25, n))
    y = rng.normal(0.12, 0.1, (25, n))
    ours = design.rule_decisions(x, y, alpha=0.05, n_tests=1, alternative=alternative, sign=1.0)
    theirs = [
        compare.compare("m", x[i], y[i], alternative=alternative).established for i in range(25)
    ]
    assert ours.tolist() == theirs
    if n >= 5:
        assert 0 < ours.sum() < 25  # the draws straddle the boundary: the check can fail


@pytest.mark.parametrize("n", [3, 5, 8])
@pytest.mark.parametrize("effect", [0.1, 0.2])
def test_power_matches_a_simulation_of_the_rule(n, effect):
    got = design.rule_power(n, effect, 0.1)
    want = _simulated_power(n, effect, 0.1)
    assert got == pytest.approx(want, abs=TOL)
    if n == 3:
        assert got == 0.0  # 3 vs 3: the exact p cannot go below 0.10


@pytest.mark.parametrize("effect", [0.2, 0.25])
def test_seeds_needed_is_where_the_simulated_power_crosses_80_percent(effect):
    n = design.seeds_needed(effect, 0.1)
    assert n is not None and n >= design.floor_seeds(1, 0.05)
    assert _simulated_power(n, effect, 0.1) >= 0.8 - TOL
    assert _simulated_power(n - 1, effect, 0.1) < 0.8 + TOL


def test_the_issue_oracles_3v3_effect_02_sd_01():
    # the report's old formula (Colas et al.'s one-sided Welch power, analytic)
    assert 1 - stats.colas_beta(0.2, 0.1, 0.1, 3) == pytest.approx(0.62, abs=0.01)
    rng = np.random.default_rng(11)
    x = rng.normal(0.0, 0.1, (20000, 3))
    y = rng.normal(0.2, 0.1, (20000, 3))
    t, p = sps.ttest_ind(y, x, axis=1, equal_var=False)
    assert float(((p / 2 < 0.05) & (t > 0)).mean()) == pytest.approx(0.58, abs=0.02)
    assert float(((p < 0.05) & (t > 0)).mean()) == pytest.approx(0.37, abs=0.02)
    assert design.rule_power(3, 0.2, 0.1) == 0.0


def test_holm_family_raises_the_floor():
    assert stats.min_permutation_p(3, 3) == pytest.approx(0.1)
    assert design.floor_seeds(1, 0.05) == 4  # 2/70 = 0.029
    assert design.floor_seeds(7, 0.05) == 6  # 5 per arm: 7 x 2/252 = 0.056 > 0.05
    assert design.floor_seeds(1, 0.05, "greater") == 3  # one-sided 1/20 = 0.05
    f = design.feasibility(
        seeds_per_arm=5,
        baseline="u",
        others=("p",),
        family=("a",) * 7,
        alpha=0.05,
        alternative="two-sided",
        effects={},
        noise={},
        noise_source="none",
    )
    assert not f.can_reach_alpha and f.exploratory and "cannot reach alpha" in f.lines()[1]


def test_power_is_deterministic_and_fast_enough_for_plan():
    import time

    design.rule_power.cache_clear()
    t0 = time.perf_counter()
    a = design.rule_power(8, 0.1, 0.1)
    elapsed = time.perf_counter() - t0
    design.rule_power.cache_clear()
    assert design.rule_power(8, 0.1, 0.1) == a
    assert elapsed < 30  # a sanity bound on a loaded machine, not a benchmark


def test_feasibility_lines_for_3_5_8_seeds():
    lines = {}
    for n in (3, 5, 8):
        f = design.feasibility(
            seeds_per_arm=n,
            baseline="unified",
            others=("per_branch",),
            family=("standing.validated_reach_rate",),
            alpha=0.05,
            alternative="two-sided",
            effects={"standing.validated_reach_rate": 0.1},
            noise={"standing.validated_reach_rate": (0.1, 0.1)},
            noise_source="analysis.noise_sd",
        )
        lines[n] = f.lines()
        assert f.to_json()["exploratory"] == (n == 3)
    assert "cannot reach alpha = 0.05" in lines[3][1]
    assert "power (standing.validated_reach_rate): 0.00" in lines[3][2]
    assert "can reach alpha" in lines[5][1] and "can reach alpha" in lines[8][1]
