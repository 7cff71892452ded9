"""The shipped locomotion parents (sweeps/parents/): what their comment blocks promise holds."""

from __future__ import annotations

from pathlib import Path

import pytest

from ablate.spec.record import load_spec
from ablate.spec.resolve import resolve

PARENTS = sorted((Path(__file__).parents[2] / "sweeps" / "parents").glob("*.yaml"))


def test_there_are_parents_for_both_robots() -> None:
    names = {p.stem for p in PARENTS}
    assert {"loco_humanoid", "loco_g1"} <= names


@pytest.mark.parametrize("path", PARENTS, ids=lambda p: p.stem)
def test_a_parent_trains_the_loco_branch_alone_and_is_evaluated_where_it_ends(path: Path) -> None:
    config = resolve(load_spec(path), base_dir=path.parent)
    assert config.seed is not None
    assert config.actions.arm.zeroed and not config.actions.loco.zeroed
    levels = config.curriculum.levels
    assert levels is not None and levels[-1].success_rate is None
    # every level but the terminal one fades by falls, and the support never rises
    assert all(level.advance_by == "fall_rate" for level in levels[:-1])
    supports = [level.support for level in levels]
    assert supports == sorted(supports, reverse=True)
    # the protocol measures the robot at the support the parent ends on
    assert config.evaluation.support == levels[-1].support
