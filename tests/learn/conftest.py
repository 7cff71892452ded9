"""Smoke-budget records of the critic_only sweep, for training tests."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch as th

REPO = Path(__file__).resolve().parents[2]
SWEEP = REPO / "sweeps" / "critic_only.yaml"
G1_MJCF = REPO.parent / "shared" / "robots" / "unitree_g1_23dof" / "g1_23dof.xml"


@pytest.fixture(autouse=True)
def _single_thread() -> None:
    th.set_num_threads(1)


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
    if not G1_MJCF.is_file():
        pytest.skip(f"G1 model absent at {G1_MJCF}")
    return ["robot.name=unitree_g1_23dof", f"robot.mjcf={G1_MJCF}"]
