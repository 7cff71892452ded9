"""Group-sequential boundaries and the rule's operating characteristics (ablate.report.sequential)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from ablate.report.sequential import (
    apply_looks,
    critical_values,
    nominal_levels,
    operating_characteristics,
    spent,
)


def test_one_look_is_the_fixed_design() -> None:
    (c,) = critical_values((1.0,), "obrien_fleming", 0.05, "two-sided")
    assert c == pytest.approx(sps.norm.ppf(0.975), abs=1e-9)
    (c,) = critical_values((1.0,), "pocock", 0.05, "greater")
    assert c == pytest.approx(sps.norm.ppf(0.95), abs=1e-9)


@pytest.mark.parametrize("boundary", ["obrien_fleming", "pocock"])
@pytest.mark.parametrize("alternative", ["two-sided", "greater"])
def test_boundaries_spend_alpha_as_declared(boundary: str, alternative: str) -> None:
    # An independent check of the recursive integration: Brownian paths crossing the
    # boundaries spend, look by look, what the spending function says (within 4 SE).
    t = np.array([0.3, 0.5, 0.7, 1.0])
    c = np.array(critical_values(tuple(t), boundary, 0.05, alternative))  # type: ignore[arg-type]
    rng = np.random.default_rng(7)
    paths = 400_000
    z = (rng.standard_normal((paths, t.size)) * np.sqrt(np.diff(np.r_[0, t]))).cumsum(1) / np.sqrt(
        t
    )
    stat = np.abs(z) if alternative == "two-sided" else z
    alive = np.ones(paths, dtype=bool)
    crossed = 0.0
    for k in range(t.size):
        hit = alive & (stat[:, k] >= c[k])
        crossed += hit.mean()
        alive &= ~hit
        want = spent(boundary, 0.05, float(t[k]), alternative)  # type: ignore[arg-type]
        assert abs(crossed - want) <= 4 * math.sqrt(want * (1 - want) / paths) + 1e-4


def test_obrien_fleming_spends_little_early_pocock_evenly() -> None:
    of = nominal_levels((3, 5, 7, 10), "obrien_fleming", 0.05, "two-sided")
    po = nominal_levels((3, 5, 7, 10), "pocock", 0.05, "two-sided")
    assert of[0] < 0.001 < po[0]
    assert list(of) == sorted(of)
    assert max(po) - min(po) < 0.01
    assert of[-1] < 0.05 and po[-1] < 0.05


DESIGNS = [
    ((3, 5, 7, 10), "obrien_fleming", None),
    ((4, 7, 10), "pocock", None),
    ((3, 5, 7, 10), "obrien_fleming", 0.5),
]


@pytest.mark.parametrize(("looks", "boundary", "futility"), DESIGNS)
def test_type_one_error_within_alpha(looks, boundary, futility) -> None:
    oc = operating_characteristics(looks, boundary, futility=futility, draws=4000)
    assert oc.type_one_error <= 0.05 + 3 * oc.type_one_error_se
    assert oc.controls_alpha


@pytest.mark.parametrize(("looks", "boundary", "futility"), DESIGNS)
def test_power_and_expected_seeds_match_an_independent_simulation(
    looks, boundary, futility
) -> None:
    # The batch simulation against the one-study path (apply_looks) on other seeded draws.
    effect, sd = 0.1, 0.06
    oc = operating_characteristics(looks, boundary, futility=futility, effect=effect, sd=sd)
    rng = np.random.default_rng(99)
    studies = 400
    wins, used = 0, 0
    for _ in range(studies):
        x = rng.standard_normal(looks[-1]) * sd
        y = rng.standard_normal(looks[-1]) * sd + effect
        decisions = apply_looks(x, y, looks, boundary, futility=futility)
        wins += decisions[-1].decision == "efficacy"
        used += decisions[-1].seeds_per_arm
    assert oc.power is not None and oc.expected_seeds_effect is not None
    se = math.sqrt(oc.power * (1 - oc.power) / studies) + math.sqrt(
        oc.power * (1 - oc.power) / oc.draws
    )
    assert abs(wins / studies - oc.power) <= 4 * se + 0.01
    assert abs(used / studies - oc.expected_seeds_effect) <= 0.6
    assert oc.expected_seeds_effect < looks[-1]


def test_a_clear_difference_stops_early_and_none_runs_to_the_last_look() -> None:
    rng = np.random.default_rng(3)
    x = rng.standard_normal(10) * 0.15 + 0.11
    y = rng.standard_normal(10) * 0.15 + 0.63
    decided = apply_looks(x, y, (3, 5, 7, 10), "pocock")
    assert decided[-1].decision == "efficacy" and decided[-1].seeds_per_arm < 10
    same = apply_looks(x, x[::-1].copy(), (3, 5, 7, 10), "obrien_fleming")
    assert [d.decision for d in same] == ["continue", "continue", "continue", "none"]


def test_operating_characteristics_are_seeded() -> None:
    a = operating_characteristics((3, 6), "pocock", effect=0.2, sd=0.1, draws=500, seed=1)
    operating_characteristics.cache_clear()
    b = operating_characteristics((3, 6), "pocock", effect=0.2, sd=0.1, draws=500, seed=1)
    assert a == b


def test_a_fixed_design_hashes_as_before_and_a_sequential_one_does_not() -> None:
    from pydantic import ValidationError

    from ablate.spec.analysis import Analysis, analysis_hash

    fixed = Analysis()
    assert "sequential" not in fixed.model_dump(mode="json")
    seq = Analysis(sequential={"looks": [3, 5, 7]})
    assert seq.model_dump(mode="json")["sequential"] == {
        "looks": [3, 5, 7],
        "boundary": "obrien_fleming",
        "futility": None,
    }
    assert analysis_hash(seq) != analysis_hash(fixed)
    assert analysis_hash(Analysis(sequential={"looks": [3, 5, 7], "boundary": "pocock"})) != (
        analysis_hash(seq)
    )
    for bad in ([5, 3], [3], [2, 4], [3, 3, 5]):
        with pytest.raises(ValidationError):
            Analysis(sequential={"looks": bad})


def test_pooling_parent_weights_is_pre_registered_and_hashed_only_when_asked() -> None:
    from ablate.spec.analysis import Analysis, analysis_hash

    assert "pool_parent_weights" not in Analysis().model_dump(mode="json")
    pooled = Analysis(pool_parent_weights=True)
    assert pooled.model_dump(mode="json")["pool_parent_weights"] is True
    assert analysis_hash(pooled) != analysis_hash(Analysis())
