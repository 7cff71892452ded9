"""The first-divergence audit on the shipped sweeps: arms part at the critic, seeds at the reset."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from ablate.learn.audit import STAGES, audit_pair
from ablate.spec.schema import RunConfig
from ablate.spec.sweep import load_sweep, plan_sweep
from tests.helpers import REPO

SHIPPED = ("critic_only", "network_only", "credit_only")


def _arms(sweep: str, seed: int = 1) -> list[RunConfig]:
    plan = plan_sweep(load_sweep(REPO / "sweeps" / f"{sweep}.yaml"), budget="smoke")
    return [r.record.config for r in plan.runs if r.seed == seed]


@pytest.mark.parametrize("sweep", SHIPPED)
@pytest.mark.slow
def test_each_pair_of_each_sweep_parts_first_at_the_critic(sweep: str) -> None:
    a, b = _arms(sweep)
    result = audit_pair(a, b)
    assert [s.stage for s in result.stages] == list(STAGES)
    assert result.first_divergence == "critic", [s.to_json() for s in result.stages]
    # every module both arms have starts byte-identical (actors, and any shared critic part)
    assert result.shared_modules and all(result.shared_modules.values()), result.shared_modules
    assert {"actor.loco", "actor.arm"} <= set(result.shared_modules)
    stages = {s.stage: s for s in result.stages}
    assert stages["first reset"].agree and stages["targets"].agree
    assert stages["first rollout actions"].agree


def test_shared_critic_modules_are_named_alike_across_topologies() -> None:
    a, b = _arms("credit_only")  # unified vs multi_head: one network, other heads
    assert audit_pair(a, b).shared_modules["critic.trunk.unified"] is True


def test_seeds_that_differ_part_at_the_first_reset() -> None:
    a = _arms("critic_only", seed=1)[1]
    b = _arms("critic_only", seed=2)[1]
    result = audit_pair(a, b, n_envs=2)
    assert result.first_divergence == "first reset"
    assert result.n_envs == 2


@pytest.mark.slow
def test_cli_audits_a_sweeps_seed_pair() -> None:
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "ablate",
            "audit",
            str(REPO / "sweeps" / "critic_only.yaml"),
            "--seed",
            "1",
            "--budget",
            "smoke",
            "--json",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    data = json.loads(out.stdout)
    assert data["first_divergence"] == "critic"
    assert data["a"].startswith("critic_only-unified-s1-")


@pytest.mark.slow
def test_cli_refuses_a_sweep_without_seed() -> None:
    out = subprocess.run(
        [sys.executable, "-m", "ablate", "audit", str(REPO / "sweeps" / "critic_only.yaml")],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2
    assert out.stderr.startswith("ablate: error: ") and "--seed" in out.stderr
    assert out.stderr.count("\n") == 1
