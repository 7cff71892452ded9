"""Per run: did some level it trained on demand at least what the protocol demands?"""

from __future__ import annotations

from typing import Any

import pytest

from ablate.report.conditions import _conditions, _protocol, short_of
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec


def _config(levels: list[dict[str, Any]], **evaluation: Any) -> dict[str, Any]:
    spec = RunSpec.model_validate(
        {
            "budget": {"n_envs": 8, "iterations": 4},
            "ppo": {"minibatch_size": 64},
            "curriculum": {"schedule": "custom", "levels": levels},
            "evaluation": {"support": 0.0, "pos_threshold": 0.08, **evaluation},
        }
    )
    return resolve(spec).model_dump(mode="json")


EASY = {"support": 0.0, "pos_threshold": 0.1, "target": {"radius": [0.18, 0.30]}}
# the protocol's (0.08 m, targets 0.18-0.40 m, absolute): mixed draws absolute targets too
AS_HARD = {
    "support": 0.0,
    "pos_threshold": 0.08,
    "target": {"radius": [0.18, 0.40], "mode": "mixed"},
    "success_rate": None,
}


def _configured_short(config: dict[str, Any], mode: str = "standing") -> list[str]:
    """short_of over every configured level of ``config`` against its protocol's ``mode``."""
    trained = [_conditions(lv) for lv in config["curriculum"]["levels"]]
    return short_of(trained, _protocol(config["evaluation"], mode))


def _short(levels: list[dict[str, Any]], mode: str = "standing", **evaluation: Any) -> list[str]:
    return _configured_short(_config(levels, **evaluation), mode)


def test_a_level_at_least_as_demanding_on_every_condition_covers_the_protocol() -> None:
    assert _short([EASY, AS_HARD]) == []
    harder = {**AS_HARD, "pos_threshold": 0.05, "timeout_steps": 100}
    assert _short([harder]) == []  # a tighter threshold and less time demand more


def test_the_conditions_a_run_never_met_are_named() -> None:
    assert _short([EASY]) == ["pos_threshold", "target_radius", "target_mode"]
    relative = {**AS_HARD, "target": {"radius": [0.18, 0.40], "mode": "relative"}}
    assert _short([relative]) == ["target_mode"]
    supported = {**AS_HARD, "support": 0.3}
    assert _short([supported]) == ["support"]
    lenient = {**AS_HARD, "displacement_threshold": 0.05}
    assert _short([lenient]) == ["displacement_threshold"]


def test_one_level_must_meet_them_all_together() -> None:
    # each condition is met by some level, never by one: the closest level's gaps are named
    tight_near = {**EASY, "pos_threshold": 0.06}
    wide_loose = {**AS_HARD, "pos_threshold": 0.12}
    assert _short([tight_near, wide_loose]) == ["pos_threshold"]


def test_walking_is_covered_only_by_levels_whose_commands_span_the_protocols() -> None:
    assert _short([AS_HARD], mode="walking") == ["commands"]
    walking = {**AS_HARD, "commands": {"vx": [0.0, 0.6], "vy": [-0.1, 0.1], "vyaw": [-0.13, 0.13]}}
    assert _short([walking], mode="walking") == []
    narrow = {**walking, "commands": {"vx": [0.0, 0.5], "vy": [-0.1, 0.1], "vyaw": [-0.13, 0.13]}}
    assert _short([narrow], mode="walking") == ["commands"]


@pytest.mark.slow
def test_the_shipped_studies_levels_against_their_protocols() -> None:
    """What docs/results.md says: the G1 studies' levels include their protocols' conditions (the
    walking one's in both modes); the humanoid study's stop at targets of 0.38 m, short of
    the protocol's (the paper's) 0.40 m."""
    from pathlib import Path

    from ablate.spec.sweep.load import load_sweep
    from ablate.spec.sweep.plan import plan_sweep

    sweeps = Path(__file__).resolve().parents[2] / "sweeps"
    short = {}
    for name in ("critic_only_g1", "critic_only", "critic_only_g1_walk"):
        plan = plan_sweep(load_sweep(sweeps / f"{name}.yaml"))  # the default (quick) budget
        config = plan.runs[0].record.config.model_dump(mode="json")
        for mode in config["evaluation"]["modes"]:
            short[f"{name} {mode}"] = _configured_short(config, mode)
    assert short == {
        "critic_only_g1 standing": [],
        "critic_only standing": ["target_radius"],
        "critic_only_g1_walk standing": [],
        "critic_only_g1_walk walking": [],
    }
