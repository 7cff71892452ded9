"""The shipped sequential designs: each rule holds its alpha, and keeps the fixed design's power.

The type-I error is simulated afresh (another seed than `ablate plan`'s, twice its draws)
at equal per-seed sds and, for the G1 studies, at the unequal sds of the pilot that sized
them (the sweep files' comments), where the permutation test runs above its level. The
power and expected seeds are `ablate plan`'s own numbers (its seed), the ones the sweep
files state.
"""

from __future__ import annotations

import math

import pytest

from ablate.report.design import SEED, rule_power
from ablate.report.sequential import operating_characteristics
from ablate.spec.analysis import Sequential
from ablate.spec.sweep import load_sweep
from ablate.spec.sweep.load import Sweep
from tests.helpers import SWEEPS

#: draws of the fresh type-I simulation; its standard error at alpha 0.05 is ~0.0034
DRAWS = 4000
#: Monte Carlo tolerance: three standard errors of the simulated rate at alpha
SES = 3.0

#: per shipped sequential sweep: (per-seed sd of the baseline, of the other arm, the fixed
#: design's seeds per arm), as the sweep file states them
SHIPPED = {
    "critic_only": (0.06, 0.06, 7),  # analysis.noise_sd
    "critic_only_g1": (0.037, 0.134, 17),  # the 4-seed pilot's sds
    "critic_only_g1_walk": (0.161, 0.025, 23),  # the 3-seed pilot's sds
}

pytestmark = pytest.mark.xdist_group("shipped_designs")


def _design(name: str) -> tuple[Sweep, Sequential, float]:
    """The shipped sweep, its sequential design and its smallest effect of interest."""
    sweep = load_sweep(SWEEPS / f"{name}.yaml")
    seq = sweep.analysis.sequential
    assert seq is not None, f"{name}.yaml has no sequential design"
    assert len(sweep.analysis.primary) == 1
    effect = sweep.analysis.per_metric(sweep.analysis.primary[0], "smallest_effect")
    assert effect is not None
    return sweep, seq, effect


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_the_shipped_rule_holds_its_alpha(name: str) -> None:
    sweep, seq, _ = _design(name)
    alpha = sweep.analysis.alpha
    sd_x, sd_y, _ = SHIPPED[name]
    tolerance = SES * math.sqrt(alpha * (1 - alpha) / DRAWS)
    for sds in ({"sd": None, "sd_other": None}, {"sd": sd_x, "sd_other": sd_y}):
        oc = operating_characteristics(
            seq.looks,
            seq.boundary,
            alpha=alpha,
            alternative=sweep.analysis.alternative,
            futility=seq.futility,
            draws=DRAWS,
            seed=SEED + 1,
            **sds,
        )
        assert oc.type_one_error <= alpha + tolerance, (name, sds, oc.type_one_error)
        assert oc.cannot_stop == ()  # every look can stop for a difference


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_the_shipped_rule_keeps_the_fixed_designs_power_with_fewer_seeds(name: str) -> None:
    sweep, seq, effect = _design(name)
    sd_x, sd_y, fixed_seeds = SHIPPED[name]
    kw = {"alpha": sweep.analysis.alpha, "alternative": sweep.analysis.alternative}
    oc = operating_characteristics(
        seq.looks, seq.boundary, futility=seq.futility, effect=effect, sd=sd_x, sd_other=sd_y, **kw
    )
    fixed = rule_power(fixed_seeds, effect, sd_x, sd_y, **kw)
    assert oc.power is not None and oc.expected_seeds_effect is not None
    assert oc.power >= fixed >= sweep.analysis.power
    assert oc.expected_seeds_effect < fixed_seeds
    assert seq.looks[-1] == len(sweep.seeds)
