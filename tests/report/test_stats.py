"""The statistics against known answers (the issue's list, Colas et al. 2018, rliable)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from ablate.report import compare, stats


def test_summary_t_interval():
    s = stats.summarize([1.0, 2.0, 3.0, 4.0])
    assert s.n == 4 and s.mean == 2.5 and s.median == 2.5
    assert s.sd == pytest.approx(np.std([1, 2, 3, 4], ddof=1))
    half = sps.t.ppf(0.975, 3) * s.sd / 2
    assert (s.ci_low, s.ci_high) == pytest.approx((2.5 - half, 2.5 + half))
    assert s.values == (1.0, 2.0, 3.0, 4.0)


def test_permutation_3v3_fully_separated():
    x, y = [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]
    assert stats.permutation_test(x, y) == pytest.approx(0.10)
    assert stats.permutation_test(x, y, "greater") == pytest.approx(0.05)
    assert stats.permutation_test(x, y, "less") == pytest.approx(1.0)
    assert stats.min_permutation_p(3, 3) == pytest.approx(0.10)


def test_permutation_4v4_fully_separated():
    assert stats.permutation_test([1, 2, 3, 4], [10, 11, 12, 13]) == pytest.approx(2 / 70)
    assert round(stats.permutation_test([1, 2, 3, 4], [10, 11, 12, 13]), 4) == 0.0286


def test_permutation_overlapping_arms_is_not_small():
    p = stats.permutation_test([1.0, 3.0, 5.0], [2.0, 4.0, 6.0])
    assert p > 0.5


def test_sign_flip_minimum_n5():
    x = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    assert stats.sign_flip_test(x, x + np.array([0.1, 0.5, 0.2, 0.9, 0.3])) == pytest.approx(0.0625)
    assert stats.min_sign_flip_p(5) == pytest.approx(0.0625)
    # One pair of opposite sign: no longer the extreme pattern.
    assert stats.sign_flip_test(x, x + np.array([0.1, 0.5, 0.2, 0.9, -0.3])) > 0.0625


def test_welch_from_summary_statistics():
    w = stats.welch_from_stats(3523, 1341, 5, 4905, 990, 5)
    assert w.difference == 1382
    assert round(w.p, 3) == 0.104
    assert w.ci_low < 0 < w.ci_high


def test_welch_matches_scipy_on_values():
    rng = np.random.default_rng(0)
    x, y = rng.normal(0, 1, 6), rng.normal(1, 2, 5)
    w = stats.welch(x, y)
    ref = sps.ttest_ind(y, x, equal_var=False)
    assert w.t == pytest.approx(ref.statistic)
    assert w.p == pytest.approx(ref.pvalue)


def test_colas_power():
    assert round(stats.colas_beta(1382, 1341, 990, 5), 2) == 0.51
    assert round(stats.colas_beta(1382, 1341, 990, 10), 3) == 0.196


def test_smallest_detectable_effect_inverts_beta():
    e = stats.smallest_detectable_effect(1341, 990, 5, power=0.8)
    assert stats.colas_beta(e, 1341, 990, 5) == pytest.approx(0.2, abs=1e-9)
    assert stats.colas_beta(e * 0.9, 1341, 990, 5) > 0.2


def test_seeds_needed_is_the_first_n_with_enough_power():
    n = stats.seeds_needed(1382, 1341, 990)
    assert n == 10  # Colas et al.: beta(10) = 0.196 <= 0.2, beta(9) > 0.2
    assert stats.colas_beta(1382, 1341, 990, n) <= 0.2 < stats.colas_beta(1382, 1341, 990, n - 1)
    assert stats.seeds_needed(0.0, 1.0, 1.0) is None


def test_probability_of_improvement_rliable_vector():
    x = [[1, 2], [2, 2], [1, 1], [2, 1]]
    y = [[1, 1], [2, 2], [3, 3]]
    assert stats.probability_of_improvement(x, y) == pytest.approx(1 / 3)
    # Mann-Whitney U / (n_x n_y) per task, as scipy computes U.
    u = sps.mannwhitneyu([1, 2, 1, 2], [1, 2, 3]).statistic
    assert u / 12 == pytest.approx(1 / 3)


def test_hedges_g():
    x, y = [1.0, 2.0, 3.0], [2.0, 3.0, 4.0]
    d = 1.0 / 1.0  # pooled SD 1
    j = math.gamma(2) / (math.sqrt(2) * math.gamma(1.5))
    assert stats.hedges_g(x, y) == pytest.approx(j * d)
    assert stats.hedges_g(y, x) == pytest.approx(-j * d)


def test_bootstrap_only_from_ten_seeds():
    assert stats.bootstrap_ci(range(9), range(9)) is None
    lo, hi = stats.bootstrap_ci(np.arange(10.0), np.arange(10.0) + 5)
    assert lo < 5 < hi


def test_holm():
    assert stats.holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])
    assert stats.holm([0.5, 0.9]) == pytest.approx([1.0, 1.0])


def test_verdict_3v3_cannot_be_established():
    c = compare.compare(
        "validated_reach_rate",
        [0.1, 0.2, 0.3],
        [0.7, 0.8, 0.9],
        arm_x="unified",
        arm_y="per_branch",
    )
    assert not c.established
    assert c.permutation_p == pytest.approx(0.10)
    assert "not established at n=3 vs 3; the smallest possible exact p is 0.1" in c.verdict
    assert "no difference" not in c.verdict.lower()
    # the old one-sided-Welch power sentence modelled another test than the rule applied
    assert "would be detected" not in c.verdict and "seeds per arm" not in c.verdict


def test_verdict_established_at_5v5():
    c = compare.compare(
        "m", [1.0, 1.1, 0.9, 1.05, 0.95], [2.0, 2.1, 1.9, 2.05, 1.95], arm_x="a", arm_y="b"
    )
    assert c.permutation_p == pytest.approx(2 / 252)
    assert (
        c.established
        and "established at n=5 vs 5" in c.verdict
        and "not established" not in c.verdict
    )
    assert c.probability_of_improvement == 1.0


def test_verdict_not_established_gives_the_difference_and_interval():
    c = compare.compare("m", [1.0, 2.0, 3.0, 4.0, 5.0], [1.5, 2.5, 3.0, 4.5, 5.0])
    assert not c.established
    assert "no difference" not in c.verdict.lower()
    assert "observed difference 0.3" in c.verdict and "Welch 95% CI" in c.verdict


def test_one_sided_rule_establishes_only_its_direction():
    x, y = [1.0, 1.1, 0.9, 1.05, 0.95], [2.0, 2.1, 1.9, 2.05, 1.95]
    greater = compare.compare("m", x, y, alternative="greater")
    assert greater.established and greater.decision_p == pytest.approx(1 / 252)
    less = compare.compare("m", x, y, alternative="less")
    assert not less.established and less.decision_p == pytest.approx(1.0)


def test_rate_intervals_stay_in_the_unit_interval():
    s = stats.summarize([0.0, 0.02, 0.12], bounds=(0.0, 1.0))
    assert s.clipped and s.ci_low == 0.0 and s.ci_high < 1.0
    raw = stats.summarize([0.0, 0.02, 0.12])
    assert raw.ci_low < 0 and not raw.clipped
    c = compare.compare("rate", [0.0, 0.01, 0.9], [0.98, 1.0, 0.99], bounds=(0.0, 1.0))
    for lo, hi in ((c.x.ci_low, c.x.ci_high), (c.y.ci_low, c.y.ci_high)):
        assert 0.0 <= lo <= hi <= 1.0
    assert -1.0 <= c.welch.ci_low <= c.welch.ci_high <= 1.0


def test_lower_is_better_flips_probability_of_improvement():
    c = compare.compare("time", [20.0, 22.0, 24.0], [6.0, 7.0, 8.0], higher_is_better=False)
    assert c.probability_of_improvement == 1.0


def test_compare_many_holm_corrects_and_says_so():
    values = {
        "a": ([1.0, 1.1, 0.9, 1.05, 0.95], [2.0, 2.1, 1.9, 2.05, 1.95]),
        "b": ([1.0, 2.0, 3.0, 4.0, 5.0], [1.5, 2.5, 3.0, 4.5, 5.0]),
    }
    a, b = compare.compare_many(values)
    assert a.permutation_p_adjusted == pytest.approx(2 * a.permutation_p)
    assert "Holm-corrected over 2 tests" in a.verdict
    assert a.to_dict()["x"]["n"] == 5


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_values = st.lists(st.integers(-50, 50).map(float), min_size=2, max_size=5)


@settings(max_examples=60, deadline=None)
@given(_values, _values)
def test_permutation_p_is_symmetric_and_bounded(x, y):
    p = stats.permutation_test(x, y)
    assert p == pytest.approx(stats.permutation_test(y, x))
    assert stats.min_permutation_p(len(x), len(y)) - 1e-12 <= p <= 1.0
    # one-sided in the observed direction never exceeds two-sided
    direction = "greater" if np.mean(y) >= np.mean(x) else "less"
    assert stats.permutation_test(x, y, direction) <= p + 1e-12


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=8))
def test_holm_is_monotone_and_no_smaller_than_raw(p):
    adj = stats.holm(p)
    assert all(a >= r - 1e-15 for a, r in zip(adj, p, strict=True))
    order = np.argsort(p, kind="stable")
    ranked = [adj[i] for i in order]
    assert ranked == sorted(ranked) and max(adj) <= 1.0


def test_beyond_enumeration_the_permutation_test_is_monte_carlo_and_agrees_with_exact() -> None:
    # 11 vs 11 (705,432 splits) is enumerated, 12 vs 12 (2,704,156) is not: a power
    # analysis asking for 17-20 seeds per arm used to end the report in a ValueError
    assert stats.permutation_is_exact(11, 11) and not stats.permutation_is_exact(12, 12)
    rng = np.random.default_rng(5)
    x, y = rng.normal(0.0, 1.0, 11), rng.normal(0.6, 1.0, 11)
    exact = stats.permutation_test(x, y)
    # the same data through the Monte Carlo path: close to the exact p (binomial error of
    # 200,000 draws at p ~ 0.1 is ~0.0007), and the same on every call
    limit = stats.MAX_EXACT_SPLITS
    try:
        stats.MAX_EXACT_SPLITS = 1000
        assert not stats.permutation_is_exact(11, 11)
        mc = stats.permutation_test(x, y)
        assert mc == stats.permutation_test(x, y)
    finally:
        stats.MAX_EXACT_SPLITS = limit
    assert abs(mc - exact) < 0.004, (mc, exact)
    # fully separated 17 vs 17: no random split is as extreme, p is the Monte Carlo floor
    a, b = np.arange(17.0), np.arange(17.0) + 100.0
    floor = 1 / (1 + stats.MONTE_CARLO_SPLITS)
    assert stats.permutation_test(a, b) == pytest.approx(floor, rel=0.5)
    assert stats.min_permutation_p(17, 17) == pytest.approx(floor)
    assert stats.permutation_test(a, a + 0.0) == 1.0  # no difference: every split as extreme


def test_beyond_enumeration_the_sign_flip_test_is_monte_carlo() -> None:
    assert stats.sign_flip_is_exact(20) and not stats.sign_flip_is_exact(21)
    d = np.linspace(0.5, 1.5, 24)
    p = stats.sign_flip_test(np.zeros(24), d)
    assert p == pytest.approx(1 / (1 + stats.MONTE_CARLO_SPLITS), rel=0.5)
    assert stats.min_sign_flip_p(24) == pytest.approx(1 / (1 + stats.MONTE_CARLO_SPLITS))


def test_a_17_seed_comparison_names_its_monte_carlo_test() -> None:
    x = np.linspace(0.0, 0.1, 17)
    c = compare.compare("standing.validated_reach_rate", x, x + 0.2, arm_x="u", arm_y="p")
    assert c.established and not c.permutation_exact
    assert "Monte Carlo permutation p" in c.verdict
