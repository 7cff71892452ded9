"""Resolved run records for the sim tests, on both robots."""

from __future__ import annotations

from typing import Any

from ablate.spec.schema import RunConfig, RunSpec
from tests.helpers import require_g1

ROBOTS = ("humanoid", "unitree_g1_23dof")


def _spec_dict(robot: str, overrides: dict[str, Any]) -> dict[str, Any]:
    data: dict[str, Any] = {
        "robot": {"name": robot},
        "seed": 0,
        "budget": {"n_envs": 8},
        "ppo": {"minibatch_size": 64},
        # the mechanics tests script episodes from their first step; staggered starts are
        # tested on their own (test_task_fields.py)
        "task": {"stagger_episodes": False},
    }
    if robot == "unitree_g1_23dof" and "robot.mjcf" not in overrides:
        # Unitree's model; skips the calling test where it is absent
        data["robot"]["mjcf"] = str(require_g1())
    for dotted, value in overrides.items():
        node = data
        *path, last = dotted.split(".")
        for key in path:
            node = node.setdefault(key, {})
        node[last] = value
    return data


def make_config(robot: str = "humanoid", **overrides: Any) -> RunConfig:
    """Resolve a spec with dotted-path overrides (``make_config(**{"budget.n_envs": 4})``)."""
    from ablate.spec.resolve import resolve

    return resolve(RunSpec.model_validate(_spec_dict(robot, overrides)))


def custom_levels(**fields: Any) -> list[dict[str, Any]]:
    """One custom curriculum level (a terminal one) with the given fields."""
    level: dict[str, Any] = {"success_rate": None}
    level.update(fields)
    return [level]
