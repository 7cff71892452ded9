"""A foreign sweep on mjlab's Cartpole task (CPU, smoke budget): planned, launched with its
own ``train``, audited from each run's params/env.yaml and agent.yaml, reported."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import ablate
from tests.trainers.conftest import MJLAB_TASK, MJLAB_WEIGHT_ARM, mjlab_train_command

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("launch_mjlab")]

TRAIN = mjlab_train_command()
if TRAIN is None:
    pytest.skip(
        "mjlab is not installed (scripts/bootstrap.sh makes .venv-mjlab)", allow_module_level=True
    )


def test_a_two_seed_mjlab_sweep_launches_audits_and_reports(tmp_path: Path) -> None:
    sweep = tmp_path / "mj.yaml"
    sweep.write_text(
        f"""name: mj
base:
  trainer:
    kind: mjlab
    command: [{TRAIN}]
    task: {MJLAB_TASK}
    args: [--gpu-ids, None, --agent.logger, tensorboard]
  overrides:
    env.scene.num-envs: 2
    agent.num-steps-per-env: 8
    agent.max-iterations: 1
vary:
  env.rewards.smooth-reward.weight: [1.0, {MJLAB_WEIGHT_ARM}]
seeds: 2
analysis:
  # one iteration of 8 steps ends no episode: rsl_rl logs no Train/mean_reward yet
  metrics: ["Loss/value:last"]
"""
    )
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--records", records, "--workers", "2", "--json", timeout=1800)
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"done"}, summary
    plan = json.loads((records / "mj" / "plan.json").read_text())
    for run in plan["runs"]:
        record = json.loads((records / "mj" / run["run_id"] / "record.json").read_text())
        assert record["kind"] == "mjlab"
        assert record["config"]["env"]["rewards"]["smooth_reward"]["weight"] == run["value"]
        assert record["config"]["agent"]["seed"] == run["seed"]
        assert record["config"]["env"]["scene"]["num_envs"] == 2
    report = ablate("report", "mj", "--records", records, "--json")
    assert report.returncode == 0, report.stderr
    r = json.loads(report.stdout)
    assert r["registered"] == "before the runs" and r["kind"] == "mjlab"
    assert r["varied"] == "env.rewards.smooth_reward.weight"
