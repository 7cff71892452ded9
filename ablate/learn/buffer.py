"""The multi-critic rollout buffer: SB3's DictRolloutBuffer with a critic axis.

Rewards, values, returns and advantages are (T, n_envs, n_critics); log-probs are
(T, n_envs, n_branches), so a per-branch PPO ratio can be formed. GAE runs per
critic, vectorised over the critic axis, with SB3's recursion unchanged (with one
critic it is SB3's arithmetic exactly).
"""

from __future__ import annotations

from collections.abc import Generator
from typing import NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictRolloutBuffer

from ablate.spec.structure import ADVANTAGE_EPS


class MultiCriticSamples(NamedTuple):
    observations: dict[str, th.Tensor]  # each (B, d)
    actions: th.Tensor  # (B, A)
    old_values: th.Tensor  # (B, n_critics)
    old_log_prob: th.Tensor  # (B, n_branches)
    advantages: th.Tensor  # (B, n_critics)
    returns: th.Tensor  # (B, n_critics)


class MultiCriticRolloutBuffer(DictRolloutBuffer):
    """DictRolloutBuffer whose reward-side arrays carry ``n_critics`` columns."""

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Dict,
        action_space: spaces.Space,
        device: th.device | str = "cpu",
        gae_lambda: float = 1.0,
        gamma: float = 0.99,
        n_envs: int = 1,
        *,
        n_critics: int = 1,
        n_branches: int = 1,
    ) -> None:
        self.n_critics = n_critics
        self.n_branches = n_branches
        super().__init__(
            buffer_size, observation_space, action_space, device, gae_lambda, gamma, n_envs
        )

    def reset(self) -> None:
        super().reset()
        shape = (self.buffer_size, self.n_envs, self.n_critics)
        self.rewards = np.zeros(shape, dtype=np.float32)
        self.returns = np.zeros(shape, dtype=np.float32)
        self.values = np.zeros(shape, dtype=np.float32)
        self.advantages = np.zeros(shape, dtype=np.float32)
        self.log_probs = np.zeros(
            (self.buffer_size, self.n_envs, self.n_branches), dtype=np.float32
        )

    def add(  # type: ignore[override]
        self,
        obs: dict[str, np.ndarray],
        action: np.ndarray,
        reward: np.ndarray,
        episode_start: np.ndarray,
        value: th.Tensor,
        log_prob: th.Tensor,
    ) -> None:
        """reward (n, n_critics), value (n, n_critics), log_prob (n, n_branches)."""
        for key in self.observations:
            self.observations[key][self.pos] = np.asarray(obs[key])
        self.actions[self.pos] = np.asarray(action).reshape((self.n_envs, self.action_dim))
        self.rewards[self.pos] = reward
        self.episode_starts[self.pos] = np.asarray(episode_start)
        self.values[self.pos] = value.detach().cpu().numpy().reshape(self.n_envs, self.n_critics)
        self.log_probs[self.pos] = (
            log_prob.detach().cpu().numpy().reshape(self.n_envs, self.n_branches)
        )
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full = True

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        """Per-critic GAE(lambda); ``last_values`` (n, n_critics), ``dones`` (n,)."""
        last = last_values.detach().cpu().numpy().reshape(self.n_envs, self.n_critics)
        last_gae_lam = np.zeros((self.n_envs, self.n_critics), dtype=np.float32)
        for step in reversed(range(self.buffer_size)):
            if step == self.buffer_size - 1:
                next_non_terminal = (1.0 - dones.astype(np.float32))[:, None]
                next_values = last
            else:
                next_non_terminal = (1.0 - self.episode_starts[step + 1])[:, None]
                next_values = self.values[step + 1]
            delta = (
                self.rewards[step]
                + self.gamma * next_values * next_non_terminal
                - self.values[step]
            )
            last_gae_lam = delta + self.gamma * self.gae_lambda * next_non_terminal * last_gae_lam
            self.advantages[step] = last_gae_lam
        self.returns = self.advantages + self.values

    def normalize_advantages(self) -> None:
        """Per critic over the whole rollout (the paper's per-rollout scope)."""
        flat = self.advantages.reshape(-1, self.n_critics)
        mean = flat.mean(axis=0)
        std = flat.std(axis=0, ddof=1) if flat.shape[0] > 1 else np.ones_like(mean)
        self.advantages = ((self.advantages - mean) / (std + ADVANTAGE_EPS)).astype(np.float32)

    def get(self, batch_size: int | None = None) -> Generator[MultiCriticSamples, None, None]:  # type: ignore[override]
        yield from super().get(batch_size)  # type: ignore[misc]

    def _get_samples(self, batch_inds: np.ndarray, env: object = None) -> MultiCriticSamples:  # type: ignore[override]
        return MultiCriticSamples(
            observations={
                key: self.to_torch(obs[batch_inds]) for key, obs in self.observations.items()
            },
            actions=self.to_torch(self.actions[batch_inds].astype(np.float32, copy=False)),
            old_values=self.to_torch(self.values[batch_inds]),
            old_log_prob=self.to_torch(self.log_probs[batch_inds]),
            advantages=self.to_torch(self.advantages[batch_inds]),
            returns=self.to_torch(self.returns[batch_inds]),
        )
