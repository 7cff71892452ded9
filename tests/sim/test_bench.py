"""`ablate bench env`: the three rates and their ratios, measured in one run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ablate.sim.bench import bench_env
from tests.helpers import REPO
from tests.sim.configs import make_config


@pytest.mark.slow
def test_bench_env_measures_env_physics_and_peer_in_one_run() -> None:
    result = bench_env(make_config("humanoid"), n_envs=4, steps=10, rounds=1, n_threads=1)
    out = result.as_dict()
    for key in ("env_steps_per_s", "physics_only_steps_per_s", "peer_steps_per_s"):
        assert out[key] > 0.0
    assert out["env_over_physics"] == out["env_steps_per_s"] / out["physics_only_steps_per_s"]
    assert out["env_over_peer"] == out["env_steps_per_s"] / out["peer_steps_per_s"]
    assert (out["n_envs"], out["n_threads"], out["robot"]) == (4, 1, "humanoid")
    assert (out["contacts"], out["contact_geoms"]) == ("full", 17)


@pytest.mark.slow
def test_bench_env_cli_prints_json_for_either_robot(g1_mjcf: Path) -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "ablate",
            "bench",
            "env",
            "--robot",
            "unitree_g1_23dof",
            "--mjcf",
            str(g1_mjcf),
            "--n-envs",
            "2",
            "--steps",
            "10",
            "--rounds",
            "1",
            "--threads",
            "1",
            "--json",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["robot"] == "unitree_g1_23dof" and out["n_envs"] == 2
    assert out["contacts"] == "feet_only" and out["contact_geoms"] == 8
    assert {
        "env_steps_per_s",
        "physics_only_steps_per_s",
        "peer_steps_per_s",
        "env_over_physics",
        "env_over_peer",
    } <= set(out)


def test_bench_env_cli_refuses_an_unknown_robot_in_one_line() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "ablate", "bench", "env", "--robot", "atlas"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
def test_bench_env_cli_names_a_missing_mjcf_in_one_line(tmp_path) -> None:
    missing = tmp_path / "nope.xml"
    proc = subprocess.run(
        [sys.executable, "-m", "ablate", "bench", "env", "--mjcf", str(missing), "--steps", "10"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"ablate: error: robot.mjcf: MJCF file {missing} does not exist"


def test_bench_env_times_a_baseline_in_the_same_run() -> None:
    from ablate.sim.bench import mjcf_physics, physics_of
    from ablate.spec.resolve import resolve
    from ablate.spec.robots import BUNDLED_G1
    from ablate.spec.schema import RunSpec

    spec = RunSpec.model_validate(
        {
            "robot": {"name": "unitree_g1_23dof", "mjcf": str(BUNDLED_G1)},
            "budget": {"n_envs": 2},
            "ppo": {"minibatch_size": 48},
        }
    )
    config, before = resolve(spec), resolve(mjcf_physics(spec))
    # the MJCF's own physics at the same policy dt: what the G1 preset's fields replace
    assert physics_of(config) == "5ms x4, newton 10/20, pyramidal"
    assert physics_of(before) == "2ms x10, newton 100/50, pyramidal"
    assert before.derived.policy_dt == config.derived.policy_dt
    assert set((before.robot.armature or {}).values()) == {0.0}
    out = bench_env(config, n_envs=2, steps=5, rounds=1, n_threads=1, baseline=before).as_dict()
    assert out["baseline_physics"] == physics_of(before) and out["physics"] == physics_of(config)
    assert out["env_over_baseline"] == out["env_steps_per_s"] / out["baseline_env_steps_per_s"]
    assert (
        "baseline_env_steps_per_s"
        not in bench_env(config, n_envs=2, steps=5, rounds=1, n_threads=1).as_dict()
    )


def test_the_physics_only_replay_makes_the_envs_own_calls() -> None:
    # the floor is honest only if it is the env's physics: the same stages at the new state,
    # continued from as in the env. Five steps of the env make 5 x decimation position passes;
    # the replay of them makes the same, plus one where its first row follows the env's last
    # state rather than its own, plus the restoring forward
    import mujoco

    from ablate.sim.batch_env import LocoManipBatchEnv
    from ablate.sim.bench import _time_env, _time_physics

    env = LocoManipBatchEnv(make_config("humanoid"), seed=0, n_envs=2, n_threads=1)
    assert env.batch.persistent
    env.reset()

    def position_passes() -> int:
        return int(env.batch.get_data(0).timer[int(mujoco.mjtTimer.mjTIMER_POSITION)].number)

    start = position_passes()
    _time_env(env, np.zeros((5, 2, env.n_actions)))
    stepped = position_passes()
    assert stepped - start == 5 * env.decimation
    assert env.physics_log is not None and len(env.physics_log) == 5
    _time_physics(env, env.physics_log)
    assert position_passes() - stepped == 5 * env.decimation + 2
