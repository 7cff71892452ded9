"""The compiled step gives the bits of the terms' numpy definitions: the reward passes
those of ``rewards.py``, the observation pass those of ``observations.observe``."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
import pytest

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.compiled_observations import CODES as OBS_CODES
from ablate.sim.compiled_rewards import CODES
from ablate.sim.compiled_sums import _row_sum
from ablate.sim.observations import OBS_TERMS, observe
from ablate.sim.rewards import REWARDS
from ablate.sim.terms import TermInputs
from tests.sim.configs import custom_levels, make_config

BUNDLED_G1 = {"robot.mjcf": None}  # the mesh-free model shipped in the package: never skips

EVERY_TERM = {
    "rewards.loco": {name: 0.5 + 0.1 * k for k, name in enumerate(REWARDS["loco"])},
    "rewards.arm": {name: 0.3 - 0.1 * k for k, name in enumerate(REWARDS["arm"])},
    "actions.arm.zeroed": False,
    # every observation term, each in both branches (the branch-relative ones differ)
    "observations.loco": tuple(OBS_TERMS),
    "observations.arm": tuple(reversed(OBS_TERMS)),
    # small enough that some values clip
    "observations.clip": 0.5,
}

CASES: dict[str, tuple[str, dict[str, Any]]] = {
    "humanoid-default": ("humanoid", {}),
    "g1-default": ("unitree_g1_23dof", BUNDLED_G1),
    "g1-every-term": (
        "unitree_g1_23dof",
        {
            **BUNDLED_G1,
            **EVERY_TERM,
            "curriculum.schedule": "custom",
            "curriculum.levels": custom_levels(
                support=0.0,
                use_orientation=True,
                orientation_threshold=0.5,
                commands={"vx": [0.0, 0.6], "vy": [-0.1, 0.1], "vyaw": [-0.2, 0.2]},
            ),
        },
    ),
    "humanoid-every-term": ("humanoid", {k: v for k, v in EVERY_TERM.items()}),
}


def _definition(env: LocoManipBatchEnv, t: TermInputs) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The rewards as the terms define them: each term's numpy value times its weight x scale,
    summed in the record's order from zero."""
    n = t.dist.shape[0]
    rewards = np.zeros((n, 2))
    weighted = {}
    for col, br in enumerate(("loco", "arm")):
        rows = []
        for name, weight in env.weights[br].items():
            row = REWARDS[br][name](t) * (weight * env.reward_scale)
            rewards[:, col] = rewards[:, col] + row
            rows.append(row)
        weighted[br] = np.array(rows)
    return rewards, weighted


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    as_int = f"i{a.itemsize}"
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return bool((a.view(as_int) == b.view(as_int)).all())


@pytest.mark.parametrize("n_envs", [1, 16])
@pytest.mark.parametrize("case", sorted(CASES))
def test_compiled_rewards_and_observations_have_the_bits_of_the_definitions(
    case: str, n_envs: int
) -> None:
    robot, overrides = CASES[case]
    config = make_config(robot, **overrides)
    env = LocoManipBatchEnv(config, seed=3, n_envs=n_envs)
    compiled = env._rewards
    checked: dict[str, Any] = {"steps": 0, "terms": set(), "obs": 0}

    def both(t: TermInputs) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        rewards, weighted = compiled(t)
        expected_rewards, expected = _definition(env, t)
        for br, names in env.weights.items():
            for k, name in enumerate(names):
                assert _same_bits(weighted[br][k], expected[br][k]), (case, br, name)
                checked["terms"].add(f"{br}/{name}")
        assert _same_bits(rewards, expected_rewards), case
        checked["steps"] += 1
        return rewards, weighted

    compiled_obs = env._observe

    def both_obs(t: TermInputs, branch: str, out: np.ndarray) -> None:
        compiled_obs(t, branch, out)
        expected = np.empty_like(out)
        observe(t, branch, env.obs_terms[branch], config.observations.clip, expected)
        assert _same_bits(out, expected), (case, branch)
        checked["obs"] += 1

    env._rewards = both  # type: ignore[assignment]
    env._observe = both_obs  # type: ignore[assignment]
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(60):
        env.step(rng.uniform(-1.0, 1.0, (n_envs, env.n_actions)))
    assert checked["steps"] == 60
    assert checked["obs"] >= 2 * 60  # every step's, and the resets'
    assert len(checked["terms"]) == sum(len(w) for w in env.weights.values())


def test_every_defined_term_has_a_compiled_code() -> None:
    for br in ("loco", "arm"):
        assert set(CODES[br]) == set(REWARDS[br])
    assert set(OBS_CODES) == set(OBS_TERMS)


@pytest.mark.parametrize("width", [1, 2, 3, 5, 8, 12, 17, 40])
@pytest.mark.parametrize("envs_inner", [False, True])
@pytest.mark.slow
def test_row_sums_follow_numpys_summation_order(width: int, envs_inner: bool) -> None:
    # 12 and more elements: numpy sums a contiguous row pairwise, a strided one left to right;
    # the two orders give different bits on most rows, so a wrong order fails here
    rng = np.random.default_rng(width)
    x = np.square(rng.normal(size=(64, width)))
    if envs_inner:
        x = np.asfortranarray(x)
    expected = x.sum(axis=1)
    sequential = x.shape[0] > 1 and x.strides[0] < x.strides[1]
    got = np.array([_row_sum(np.ascontiguousarray(x[i]), sequential) for i in range(64)])
    assert _same_bits(got, expected)


@pytest.mark.parametrize("m", [1, 64])
@pytest.mark.parametrize("use_orientation", [False, True])
def test_compiled_reach_outcomes_are_the_definitions(m: int, use_orientation: bool) -> None:
    from dataclasses import replace

    from ablate.sim.reaching import reach_outcomes, reach_outcomes_reference

    env = LocoManipBatchEnv(make_config("unitree_g1_23dof", **BUNDLED_G1), seed=0, n_envs=2)
    level = replace(env.task_level, use_orientation=use_orientation, orientation_threshold=0.4)
    rng = np.random.default_rng(m)
    for _ in range(20):
        ee, target, spawn = (rng.normal(0.0, 0.08, (m, 3)) for _ in range(3))
        steps = rng.integers(0, 2 * level.timeout_steps, m)
        palm, cmd = rng.normal(size=(m, 3)), rng.normal(size=(m, 3))
        palm /= np.linalg.norm(palm, axis=1, keepdims=True)
        cmd /= np.linalg.norm(cmd, axis=1, keepdims=True)
        got, dist = reach_outcomes(level, ee, target, spawn, steps, palm, cmd)
        want, want_dist = reach_outcomes_reference(level, ee, target, spawn, steps, palm, cmd)
        assert _same_bits(dist, want_dist)
        for name in ("validated", "position_only", "timeout"):
            assert (getattr(got, name) == getattr(want, name)).all(), name


def test_compiled_support_wrench_is_the_definition() -> None:
    env = LocoManipBatchEnv(make_config("unitree_g1_23dof", **BUNDLED_G1), seed=0, n_envs=2)
    support = env.support
    rng = np.random.default_rng(5)
    m = 64
    for strength in (0.3, 1.0):
        height = support.nominal_height + rng.normal(0.0, 0.1, m)
        vz, omega = rng.normal(size=m), rng.normal(size=(m, 3))
        q = rng.normal(size=(m, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        rot = np.empty((m, 9))
        for i in range(m):
            mujoco.mju_quat2Mat(rot[i], q[i])
        rot = rot.reshape(m, 3, 3)
        out = np.full((m, 6), np.nan)
        support.wrench_into(strength, height, vz, rot, omega, out)
        assert _same_bits(out, support.wrench(strength, height, vz, rot, omega))


def test_the_frames_body_vectors_are_to_bodys_products() -> None:
    # each of the frame's three body-frame vectors must be the bits of to_body's product of
    # that vector (a stacked matmul of the three was on AVX-512 and was not on AVX2)
    from ablate.sim.frame import gather, to_body

    env = LocoManipBatchEnv(make_config("unitree_g1_23dof", **BUNDLED_G1), seed=1, n_envs=16)
    env.reset()
    rng = np.random.default_rng(2)
    b, sim = env.b, env.sim
    for _ in range(30):
        env.step(rng.uniform(-1.0, 1.0, (16, env.n_actions)))
        frame = gather(sim, b, slice(None), env.free_qadr, env.free_dadr)
        rot = b.xmat[:, sim.base_body].reshape(-1, 3, 3)
        ee_rot = b.xmat[:, sim.ee_body].reshape(-1, 3, 3)
        lin = b.qvel[:, env.free_dadr : env.free_dadr + 3]
        arm = b.site_xpos[:, sim.ee_site] - b.xpos[:, sim.shoulder_body]
        assert _same_bits(frame.lin_vel, to_body(rot, lin))
        assert _same_bits(frame.ee, to_body(rot, arm))
        assert _same_bits(frame.palm_dir, to_body(rot, ee_rot @ sim.palm_axis))
