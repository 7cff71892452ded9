"""The SB3 adapter: the batch env under stable-baselines3's ``VecEnv`` interface."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from ablate.learn.sb3_env import LocoManipVecEnv
from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.step_report import COUNTERS
from tests.sim.configs import make_config


def test_is_an_sb3_vec_env_with_the_record_dims(g1_mjcf: Path) -> None:
    config = make_config("unitree_g1_23dof", **{"actions.arm.extra_unapplied": 7})
    env = LocoManipVecEnv(config, seed=0)
    assert isinstance(env, VecEnv)
    assert env.num_envs == config.budget.n_envs
    assert env.action_space.shape == (12 + 5 + 7,)
    obs = env.reset()
    assert {k: v.shape for k, v in obs.items()} == {
        "loco": (env.num_envs, config.derived.loco.obs),
        "arm": (env.num_envs, config.derived.arm.obs),
    }
    actions = np.zeros((env.num_envs, 24))
    actions[:, 17:] = 5.0  # the unapplied extras never reach the robot
    env.step(actions)
    assert env.last_applied_actions.shape == (env.num_envs, 17)
    assert np.abs(env.last_applied_actions).max() == 0.0
    assert set(env.counters) == set(COUNTERS) and env.counters["env_steps"] == env.num_envs


def test_step_async_and_wait_are_the_batch_envs_step() -> None:
    config = make_config("humanoid", **{"budget.episode_length_s": 0.3})
    sb3 = LocoManipVecEnv(config, seed=5, n_envs=3, n_threads=1)
    plain = LocoManipBatchEnv(config, seed=5, n_envs=3, n_threads=1)
    assert isinstance(sb3, LocoManipBatchEnv) and not isinstance(plain, VecEnv)
    for env in (sb3, plain):
        env.reset()
    rng = np.random.default_rng(0)
    for _ in range(30):
        actions = rng.uniform(-1, 1, (3, plain.n_actions))
        sb3.step_async(actions)
        a_obs, a_rew, a_done, a_info = sb3.step_wait()
        b_obs, b_rew, b_done, b_info = plain.step(actions)
        assert a_rew.tobytes() == b_rew.tobytes() and a_done.tobytes() == b_done.tobytes()
        assert all(a_obs[k].tobytes() == b_obs[k].tobytes() for k in a_obs)
        assert [sorted(i) for i in a_info] == [sorted(i) for i in b_info]
    assert sb3.counters == plain.counters and sb3.counters["env_steps"] == 90
    assert sb3.get_attr("level") == [plain.level] * 3
