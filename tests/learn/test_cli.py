"""`ablate train` as a user runs it: a spec trains into --out; bad input is one line, exit 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.helpers import REPO

SMOKE = {
    "budget": {"n_envs": 8, "rollout_steps": 16, "iterations": 2, "checkpoint_every": 2},
    "ppo": {"minibatch_size": 64, "epochs": 1},
}


def ablate(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ablate", *args],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
def test_train_from_spec_on_g1(tmp_path: Path, g1_mjcf: Path) -> None:
    spec = tmp_path / "g1.yaml"
    robot = {"name": "unitree_g1_23dof", "mjcf": str(g1_mjcf)}
    spec.write_text(yaml.safe_dump({**SMOKE, "robot": robot, "seed": 3}))
    out = tmp_path / "run"
    result = ablate("train", str(spec), "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert json.loads((out / "status.json").read_text())["state"] == "done"
    assert json.loads((out / "record.json").read_text())["config"]["seed"] == 3
    assert (out / "checkpoints" / "final.safetensors").is_file()


def test_unseeded_spec_is_one_line_exit_2_nothing_written(tmp_path: Path) -> None:
    spec = tmp_path / "unseeded.yaml"
    spec.write_text(yaml.safe_dump(SMOKE))
    out = tmp_path / "run"
    result = ablate("train", str(spec), "--out", str(out))
    assert result.returncode == 2
    assert result.stderr.startswith("ablate: error: ") and "seed" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_missing_target_is_a_user_error(tmp_path: Path) -> None:
    result = ablate("train", str(tmp_path / "nope"))
    assert result.returncode == 2 and "does not exist" in result.stderr
