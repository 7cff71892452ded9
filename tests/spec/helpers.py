"""Helpers of the spec tests: the shipped sweeps' folder, a small sweep, a file writer."""

from __future__ import annotations

from pathlib import Path

from tests.helpers import REPO

SWEEPS = REPO / "sweeps"


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


SMALL_SWEEP = """\
name: tiny
base:
  budget: {n_envs: 4, rollout_steps: 8, iterations: 2}
  ppo: {minibatch_size: 16}
vary:
  critic.topology: [unified, per_branch]
seeds: 2
budgets:
  smoke: {budget.iterations: 1}
"""
