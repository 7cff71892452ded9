"""Per-critic GAE: each critic column equals SB3's own GAE on that column's rewards and values."""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer

from ablate.learn.buffer import MultiCriticRolloutBuffer

T, N, C = 12, 3, 2


def test_each_critic_column_is_sb3_gae() -> None:
    rng = np.random.default_rng(0)
    obs_space = spaces.Dict({"loco": spaces.Box(-1, 1, (4,), np.float32)})
    act_space = spaces.Box(-1, 1, (2,), np.float32)
    ours = MultiCriticRolloutBuffer(
        T, obs_space, act_space, gamma=0.97, gae_lambda=0.9, n_envs=N, n_critics=C
    )
    peers = [
        RolloutBuffer(T, obs_space["loco"], act_space, gamma=0.97, gae_lambda=0.9, n_envs=N)
        for _ in range(C)
    ]
    rewards = rng.normal(size=(T, N, C)).astype(np.float32)
    values = rng.normal(size=(T, N, C)).astype(np.float32)
    starts = (rng.uniform(size=(T, N)) < 0.2).astype(np.float32)
    for t in range(T):
        obs = rng.normal(size=(N, 4)).astype(np.float32)
        act = rng.normal(size=(N, 2)).astype(np.float32)
        lp = th.as_tensor(rng.normal(size=(N, 1)).astype(np.float32))
        ours.add({"loco": obs}, act, rewards[t], starts[t], th.as_tensor(values[t]), lp)
        for c, peer in enumerate(peers):
            peer.add(obs, act, rewards[t, :, c], starts[t], th.as_tensor(values[t, :, c]), lp[:, 0])
    last = rng.normal(size=(N, C)).astype(np.float32)
    dones = np.array([True, False, False])
    ours.compute_returns_and_advantage(th.as_tensor(last), dones)
    for c, peer in enumerate(peers):
        peer.compute_returns_and_advantage(th.as_tensor(last[:, c]), dones)
        np.testing.assert_array_equal(ours.advantages[..., c], peer.advantages)
        np.testing.assert_array_equal(ours.returns[..., c], peer.returns)
    ours.normalize_advantages()
    flat = ours.advantages.reshape(-1, C)
    np.testing.assert_allclose(flat.mean(axis=0), 0.0, atol=1e-6)
    np.testing.assert_allclose(flat.std(axis=0, ddof=1), 1.0, atol=1e-5)
