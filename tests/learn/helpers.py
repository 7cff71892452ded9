"""Smoke-budget records of the critic_only sweep, for training tests; small learner configs."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from ablate.learn.config import LearnerConfig
from ablate.spec.schema import (
    ActorSpec,
    CriticSpec,
    LogStdSpec,
    NetworkSpec,
    OptimizerSpec,
    PPOSpec,
)
from tests.helpers import REPO, require_g1

SWEEP = REPO / "sweeps" / "critic_only.yaml"


def smoke_runs(tmp: Path, *sets: str, seed: int = 1) -> dict[str, Path]:
    """Materialise the smoke budget's runs for one seed; topology -> run dir.

    Without the sweep's parent stage: these tests train single runs from scratch
    (tests/run/test_stages.py trains the stages).
    """
    from ablate.spec.sweep import load_sweep, materialize, plan_sweep

    sweep = dataclasses.replace(load_sweep(SWEEP), parent=None)
    plan = plan_sweep(sweep, seeds=1, budget="smoke", sets=list(sets))
    plan_seeded = [r for r in plan.runs if r.seed == 1]
    assert plan_seeded
    dirs = materialize(plan, tmp)
    return {r.record.config.critic.topology: d for r, d in zip(plan.runs, dirs, strict=True)}


def g1_sets() -> list[str]:
    """``--set``s that put a sweep on the G1 (the calling test is skipped where it is absent)."""
    return ["robot.name=unitree_g1_23dof", f"robot.mjcf={require_g1()}"]


def small_learner(hidden: tuple[int, ...] = (16,), **fields: Any) -> LearnerConfig:
    """Two small branches (obs 7 and 5, actions 4 and 3), the schema's defaults but ``hidden``
    layers and a learned std, then ``fields`` as :func:`with_fields` takes them."""
    base = LearnerConfig(
        branches=("loco", "arm"),
        obs_dims={"loco": 7, "arm": 5},
        action_dims={"loco": 4, "arm": 3},
        actor=ActorSpec(network=NetworkSpec(hidden=hidden), std=LogStdSpec(mode="learned")),
        critic=CriticSpec(network=NetworkSpec(hidden=hidden)),
        optimizer=OptimizerSpec(),
        ppo=PPOSpec(minibatch_size=32),
        rollout_steps=4,
        iterations=1,
    )
    return with_fields(base, **fields)


def with_fields(base: LearnerConfig, **fields: Any) -> LearnerConfig:
    """``base`` with fields replaced, each in its section (validated by the schema):
    ``topology``, ``reward_routing``, ``critic_hidden`` (critic); ``actor_hidden``,
    ``std_mode`` (actor); ``split`` (optimizer); ``obs_dims``, ``frozen_branches``,
    ``mean_action_branches`` (the learner's own); any other name a ``ppo`` field."""

    def section(model: Any, names: dict[str, str]) -> Any:
        update = {path: fields.pop(name) for name, path in names.items() if name in fields}
        data = model.model_dump()
        for path, value in update.items():
            *parents, leaf = path.split(".")
            node = data
            for p in parents:
                node = node[p]
            node[leaf] = value
        return type(model).model_validate(data)

    critic = section(
        base.critic,
        {
            "topology": "topology",
            "reward_routing": "reward_routing",
            "critic_hidden": "network.hidden",
        },
    )
    actor = section(base.actor, {"actor_hidden": "network.hidden", "std_mode": "std.mode"})
    optimizer = section(base.optimizer, {"split": "split"})
    own = {
        k: fields.pop(k)
        for k in ("obs_dims", "frozen_branches", "mean_action_branches")
        if k in fields
    }
    ppo = type(base.ppo).model_validate({**base.ppo.model_dump(), **fields})
    return dataclasses.replace(
        base, critic=critic, actor=actor, optimizer=optimizer, ppo=ppo, **own
    )
