"""Smoke-budget records of the critic_only sweep, for training tests."""

from __future__ import annotations

from pathlib import Path

from tests.helpers import REPO, require_g1

SWEEP = REPO / "sweeps" / "critic_only.yaml"


def smoke_runs(tmp: Path, *sets: str, seed: int = 1) -> dict[str, Path]:
    """Materialise the smoke budget's runs for one seed; topology -> run dir.

    Without the sweep's parent stage: these tests train single runs from scratch
    (tests/run/test_stages.py trains the stages).
    """
    import dataclasses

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
