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
        T, obs_space, act_space, N, n_critics=C, n_branches=1, gamma=0.97, gae_lambda=0.9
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
        lp = rng.normal(size=(N, 1)).astype(np.float32)
        ours.add({"loco": obs}, act, rewards[t], starts[t], values[t], lp)
        for c, peer in enumerate(peers):
            peer.add(
                obs,
                act,
                rewards[t, :, c],
                starts[t],
                th.as_tensor(values[t, :, c]),
                th.as_tensor(lp[:, 0]),
            )
    last = rng.normal(size=(N, C)).astype(np.float32)
    dones = np.array([True, False, False])
    ours.compute_returns_and_advantage(last, dones)
    for c, peer in enumerate(peers):
        peer.compute_returns_and_advantage(th.as_tensor(last[:, c]), dones)
        np.testing.assert_array_equal(ours.advantages[..., c], peer.advantages)
        np.testing.assert_array_equal(ours.returns[..., c], peer.returns)
    ours.normalize_advantages()
    flat = ours.advantages.reshape(-1, C)
    np.testing.assert_allclose(flat.mean(axis=0), 0.0, atol=1e-6)
    np.testing.assert_allclose(flat.std(axis=0, ddof=1), 1.0, atol=1e-5)


def test_minibatches_are_sb3s_draws_and_the_full_buffer_refuses_a_step() -> None:
    """One critic: the same numpy seed gives SB3's DictRolloutBuffer's minibatches, field by field."""
    from stable_baselines3.common.buffers import DictRolloutBuffer

    rng = np.random.default_rng(1)
    obs_space = spaces.Dict(
        {"loco": spaces.Box(-1, 1, (4,), np.float64), "arm": spaces.Box(-1, 1, (3,), np.float32)}
    )
    act_space = spaces.Box(-1, 1, (2,), np.float32)
    ours = MultiCriticRolloutBuffer(
        T, obs_space, act_space, N, n_critics=1, n_branches=1, gamma=0.97, gae_lambda=0.9
    )
    peer = DictRolloutBuffer(T, obs_space, act_space, gamma=0.97, gae_lambda=0.9, n_envs=N)
    for _ in range(T):
        obs = {k: rng.normal(size=(N, *s.shape)).astype(s.dtype) for k, s in obs_space.items()}
        act = rng.normal(size=(N, 2)).astype(np.float32)
        reward = rng.normal(size=(N, 1)).astype(np.float32)
        start = (rng.uniform(size=N) < 0.2).astype(np.float32)
        value = rng.normal(size=(N, 1)).astype(np.float32)
        lp = rng.normal(size=(N, 1)).astype(np.float32)
        ours.add(obs, act, reward, start, value, lp)
        peer.add(obs, act, reward[:, 0], start, th.as_tensor(value), th.as_tensor(lp[:, 0]))
    with np.testing.assert_raises(RuntimeError):
        ours.add(obs, act, reward, start, value, lp)
    last, dones = rng.normal(size=(N, 1)).astype(np.float32), np.array([False, True, False])
    ours.compute_returns_and_advantage(last, dones)
    peer.compute_returns_and_advantage(th.as_tensor(last[:, 0]), dones)
    for epoch in range(2):
        np.random.seed(epoch)
        mine = list(ours.minibatches(8))
        np.random.seed(epoch)
        theirs = list(peer.get(8))
        assert len(mine) == len(theirs) == -(-T * N // 8)
        for a, b in zip(mine, theirs, strict=True):
            for key in obs_space:
                assert a.observations[key].dtype == b.observations[key].dtype
                assert th.equal(a.observations[key], b.observations[key])
            assert th.equal(a.actions, b.actions)
            assert th.equal(a.old_values[:, 0], b.old_values)
            assert th.equal(a.old_log_prob[:, 0], b.old_log_prob)
            assert th.equal(a.advantages[:, 0], b.advantages)
            assert th.equal(a.returns[:, 0], b.returns)
    ours.clear()
    assert not ours.full and ours.pos == 0
