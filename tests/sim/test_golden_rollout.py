"""Pinned bytes of a short rollout on each robot: a speed cut must leave every bit as it was.

The digests are recorded per platform (CPU flags, numpy and MuJoCo version): the
determinism guarantee is per machine, and the same rollout on an AVX-512 and an AVX2 CPU
gives other bits. On a platform with no recorded digests the test skips, naming those
that have them.
A digest that changes on the recording platform is a change of what the env computes:
either a bug, or an intended drift that a record field must carry (then re-record here).
"""

from __future__ import annotations

import hashlib
import platform
from typing import Any

import mujoco
import numpy as np
import pytest

from ablate.numerics import cpu_flags_digest
from ablate.sim.batch_env import LocoManipBatchEnv
from tests.helpers import REPO
from tests.sim.configs import custom_levels, make_config

BUNDLED_G1 = REPO / "ablate" / "robots" / "unitree_g1_23dof" / "g1_23dof_nomesh.xml"

# "reaching": an unsupported, walking, oriented level whose wide reach radius and short timeout
# make targets end by every outcome within the rollout (respawns, timeouts), and whose small
# fall tilt makes envs fall
TASKS: dict[str, dict[str, Any]] = {
    "default": {},
    "reaching": {
        "task.fall_tilt": 0.15,
        "curriculum.schedule": "custom",
        "curriculum.levels": custom_levels(
            support=0.0,
            commands={"vx": [0.0, 0.5], "vy": [-0.1, 0.1], "vyaw": [-0.2, 0.2]},
            pos_threshold=0.3,
            displacement_threshold=0.02,
            timeout_steps=6,
            use_orientation=True,
            orientation_threshold=2.0,
            orientation_cone=0.5,
        ),
    },
}


def platform_key() -> str:
    """What the bits of a rollout depend on besides the code: CPU features and the numerics."""
    return (
        f"{platform.machine()} cpu {cpu_flags_digest()} numpy {np.__version__} "
        f"mujoco {mujoco.__version__}"
    )


#: an AVX2 machine's digests (numpy's SIMD X86_V3, MuJoCo 4.2.0), where the code before the
#: step's speed cuts (1bf5b04) and after them give these same digests
AVX2_MUJOCO_42: dict[tuple[str, str], str] = {
    ("humanoid", "default"): "5ffe2e20fc2808c3ca1a2d8783b5a5c2a16527929757da8f140a587d2c19af7b",
    ("unitree_g1_23dof", "default"): (
        "df7fdf41db05b52e70ce7f64f5acce54c09f77a4d693e993b0e505f1fa648f7d"
    ),
    ("humanoid", "reaching"): "e8dd255fcea107b003674e40d7bf0bc0f7b926b454588b9eaac17929f0c87708",
    ("unitree_g1_23dof", "reaching"): (
        "b5e9a36834042d1b335325cf4c9d6edc339d9d8f43d4cbd4cffaac022f9633b2"
    ),
}

# per platform: the first, the project's machine of issue 12 (AVX-512), recorded with the code
# before the step's speed cuts; the second an AVX2 machine; the third another AVX2 CPU (other
# flags) whose rollouts, computed with the code before the env step was split into parts
# (3b2d93f), equal the second's; the fourth an AVX-512 CPU (numpy's X86_V4) with MuJoCo 4.2.0,
# where the code before the env step was split into parts (2b66a73^) gives these same digests
DIGESTS: dict[str, dict[tuple[str, str], str]] = {
    "x86_64 cpu 10925ebed585 numpy 2.4.6 mujoco 4.0.1": {
        ("humanoid", "default"): "11da0278d7f5ca2db056f2996c4d057ad19e315143559f419bd7cf9d5fb95abd",
        ("unitree_g1_23dof", "default"): (
            "ed748568e5203991642dcf6bf11ef37a24778168d378a51902a6a33adbde2742"
        ),
        (
            "humanoid",
            "reaching",
        ): "87d42eb5229adc24d96f8040085c67f07de565c0c4f43d919ac2726c4574d34e",
        ("unitree_g1_23dof", "reaching"): (
            "4a76170ad72bdf4af20f5d2a553c250420b5909b673fc81807a4438662a9995e"
        ),
    },
    "x86_64 cpu 0b055c5f50e5 numpy 2.4.6 mujoco 4.2.0": AVX2_MUJOCO_42,
    "x86_64 cpu 5b91e74f3317 numpy 2.4.6 mujoco 4.2.0": AVX2_MUJOCO_42,
    "x86_64 cpu ba22cdc68803 numpy 2.4.6 mujoco 4.2.0": {
        ("humanoid", "default"): "98ec7e71103645f2fada278e2abf63ae934dde00eac550ce6aff62004f366bf0",
        ("unitree_g1_23dof", "default"): (
            "d5b93db41dfe66cf0232c62ac6ddadada3c082e60dc506677de410bd01793cc9"
        ),
        (
            "humanoid",
            "reaching",
        ): "2d69b2acc3c31604a5f7a1ff905423278b683e2758566456af8ab9291c34a937",
        ("unitree_g1_23dof", "reaching"): (
            "f610c2f300afd47c22a52de08128263c1e9dfb552a79c6a00d2c4f3bb547ef97"
        ),
    },
}
CASES = sorted({case for digests in DIGESTS.values() for case in digests})


def rollout_digest(
    robot: str, task: str = "default", n_threads: int = 2, steps: int = 60, n_envs: int = 8
) -> str:
    """sha256 over everything a step returns or keeps: observations, rewards, dones, infos,
    reward terms, counters, targets, the hand, applied actions and the simulation state."""
    config = make_config(
        robot,
        **{
            # the G1: the bundled mesh-free model, named (not left to $ABLATE_G1_MJCF), so the
            # same model is rolled out on any clone, with or without ../shared
            "robot.mjcf": str(BUNDLED_G1) if robot == "unitree_g1_23dof" else None,
            "budget.episode_length_s": 0.5,  # resets and terminal observations in the rollout
            "task.stagger_episodes": True,
            **TASKS[task],
        },
    )
    env = LocoManipBatchEnv(config, seed=3, n_envs=n_envs, n_threads=n_threads)
    h = hashlib.sha256()
    obs: Any = env.reset()
    rng = np.random.default_rng(11)
    for _ in range(steps):
        for br in ("loco", "arm"):
            h.update(obs[br].tobytes())
        obs, rewards, dones, infos = env.step(rng.uniform(-1.0, 1.0, (n_envs, env.n_actions)))
        h.update(rewards.tobytes() + dones.tobytes())
        for name in sorted(env.reward_terms):
            h.update(name.encode() + np.ascontiguousarray(env.reward_terms[name]).tobytes())
        for i, info in enumerate(infos):
            if "terminal_observation" in info:
                h.update(str((i, info["TimeLimit.truncated"], info.get("diverged"))).encode())
                for br in ("loco", "arm"):
                    h.update(info["terminal_observation"][br].tobytes())
        h.update(str(sorted(env.counters.items())).encode())
        for array in (
            env.target_body,
            env.palm_cmd,
            env.ee_pos_body,
            env.last_applied_actions,
            env.b.qpos,
            env.b.qvel,
            env.b.ctrl,
            env.b.xfrc_applied,
        ):
            h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize("robot, task", CASES)
def test_a_short_rollout_keeps_its_recorded_bytes(robot: str, task: str) -> None:
    digests = DIGESTS.get(platform_key())
    if digests is None:
        pytest.skip(f"digests recorded on {sorted(DIGESTS)}, this is {platform_key()!r}")
    assert rollout_digest(robot, task) == digests[(robot, task)]


def test_the_platforms_give_other_bits() -> None:
    # were the AVX-512 and the AVX2 digests equal, one would pin nothing the other does not
    avx512 = DIGESTS["x86_64 cpu 10925ebed585 numpy 2.4.6 mujoco 4.0.1"]
    assert all(avx512[case] != AVX2_MUJOCO_42[case] for case in CASES)
