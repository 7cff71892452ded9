"""Fixtures of the spec tests: the G1 model (from ../shared, never copied) and small sweeps."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
G1_MJCF = REPO.parent / "shared" / "robots" / "unitree_g1_23dof" / "g1_23dof.xml"
SWEEPS = REPO / "sweeps"


@pytest.fixture
def g1_env(monkeypatch: pytest.MonkeyPatch) -> Path:
    """$ABLATE_G1_MJCF pointing at the shared G1 model."""
    if not G1_MJCF.exists():
        pytest.skip(f"G1 model not found at {G1_MJCF}")
    monkeypatch.setenv("ABLATE_G1_MJCF", str(G1_MJCF))
    return G1_MJCF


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
