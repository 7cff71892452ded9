"""The multi-critic rollout buffer: SB3's DictRolloutBuffer arithmetic with a critic axis.

Rewards, values, returns and advantages are (T, n_envs, n_critics); log-probs are
(T, n_envs, n_branches), so a per-branch PPO ratio can be formed. GAE runs per critic,
vectorised over the critic axis, with SB3's recursion unchanged, and minibatches are drawn
as SB3 draws them (one ``np.random.permutation`` of the env-major flattened rollout per
epoch, from numpy's global stream), so with one critic it is SB3's arithmetic exactly and
the parity test can compare bit for bit.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np
import torch as th
from gymnasium import spaces

from ablate.spec.structure import ADVANTAGE_EPS


@dataclass(frozen=True)
class MultiCriticSamples:
    """One minibatch of B samples."""

    observations: dict[str, th.Tensor]  # each (B, d)
    actions: th.Tensor  # (B, A)
    old_values: th.Tensor  # (B, n_critics)
    old_log_prob: th.Tensor  # (B, n_branches)
    advantages: th.Tensor  # (B, n_critics)
    returns: th.Tensor  # (B, n_critics)


@dataclass(frozen=True)
class FlatRollout:
    """The rollout env-major, (n_envs * T, ...): env 0's steps, then env 1's (SB3's order)."""

    observations: dict[str, np.ndarray]
    actions: np.ndarray
    values: np.ndarray
    log_probs: np.ndarray
    advantages: np.ndarray
    returns: np.ndarray


def _env_major(arr: np.ndarray) -> np.ndarray:
    """(T, n, ...) -> (n * T, ...), a copy."""
    return arr.swapaxes(0, 1).reshape(arr.shape[0] * arr.shape[1], *arr.shape[2:])


class MultiCriticRolloutBuffer:
    """One rollout of ``rollout_steps`` steps of ``n_envs`` envs, per-critic returns."""

    def __init__(
        self,
        rollout_steps: int,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        n_envs: int,
        *,
        n_critics: int,
        n_branches: int,
        gamma: float,
        gae_lambda: float,
        device: th.device | str = "cpu",
    ) -> None:
        self.rollout_steps = rollout_steps
        self.n_envs = n_envs
        self.n_critics = n_critics
        self.gamma = gamma
        self.gae_lambda = gae_lambda
        self.device = th.device(device)
        shape = (rollout_steps, n_envs)
        # each observation keeps its space's dtype (gymnasium's MuJoCo envs: float64), as SB3's
        self.observations: dict[str, np.ndarray] = {}
        for key, space in observation_space.spaces.items():
            assert space.shape is not None, f"observation {key} has no fixed shape"
            self.observations[key] = np.zeros((*shape, *space.shape), dtype=space.dtype)
        self.actions = np.zeros((*shape, action_space.shape[0]), dtype=action_space.dtype)
        self.episode_starts = np.zeros(shape, dtype=np.float32)
        self.rewards = np.zeros((*shape, n_critics), dtype=np.float32)
        self.values = np.zeros((*shape, n_critics), dtype=np.float32)
        self.log_probs = np.zeros((*shape, n_branches), dtype=np.float32)
        self.advantages = np.zeros((*shape, n_critics), dtype=np.float32)
        self.returns = np.zeros((*shape, n_critics), dtype=np.float32)
        self.pos = 0
        self._flat: FlatRollout | None = None

    @property
    def full(self) -> bool:
        return self.pos == self.rollout_steps

    @property
    def size(self) -> int:
        """Samples in a full rollout: rollout_steps x n_envs."""
        return self.rollout_steps * self.n_envs

    def clear(self) -> None:
        """Start the next rollout; every array is overwritten before it is read again."""
        self.pos = 0
        self._flat = None

    def add(
        self,
        obs: Mapping[str, np.ndarray],
        actions: np.ndarray,
        rewards: np.ndarray,
        episode_starts: np.ndarray,
        values: np.ndarray,
        log_probs: np.ndarray,
    ) -> None:
        """One step: obs {key: (n, d)}, actions (n, A) as sampled, rewards (n, n_critics),
        episode_starts (n,) (the previous step's dones), values (n, n_critics), log_probs
        (n, n_branches)."""
        if self.full:
            raise RuntimeError("the rollout buffer is full: update (which clears it) first")
        for key, stored in self.observations.items():
            stored[self.pos] = np.asarray(obs[key])
        self.actions[self.pos] = np.asarray(actions).reshape(self.actions.shape[1:])
        self.rewards[self.pos] = rewards
        self.episode_starts[self.pos] = np.asarray(episode_starts)
        self.values[self.pos] = values.reshape(self.n_envs, self.n_critics)
        self.log_probs[self.pos] = log_probs.reshape(self.log_probs.shape[1:])
        self.pos += 1

    def compute_returns_and_advantage(self, last_values: np.ndarray, dones: np.ndarray) -> None:
        """Per-critic GAE(lambda); ``last_values`` (n, n_critics), ``dones`` (n,)."""
        last = last_values.reshape(self.n_envs, self.n_critics)
        last_gae_lam = np.zeros((self.n_envs, self.n_critics), dtype=np.float32)
        for step in reversed(range(self.rollout_steps)):
            if step == self.rollout_steps - 1:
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

    def flattened(self) -> FlatRollout:
        """The full rollout env-major (made once per rollout, after its returns)."""
        if not self.full:
            raise RuntimeError(f"the rollout holds {self.pos} of {self.rollout_steps} steps")
        if self._flat is None:
            self._flat = FlatRollout(
                observations={k: _env_major(v) for k, v in self.observations.items()},
                actions=_env_major(self.actions),
                values=_env_major(self.values),
                log_probs=_env_major(self.log_probs),
                advantages=_env_major(self.advantages),
                returns=_env_major(self.returns),
            )
        return self._flat

    def minibatches(self, batch_size: int) -> Iterator[MultiCriticSamples]:
        """One epoch: the rollout shuffled (numpy's global stream) in minibatches of ``batch_size``."""
        indices = np.random.permutation(self.size)
        flat = self.flattened()
        for start in range(0, self.size, batch_size):
            yield self._samples(flat, indices[start : start + batch_size])

    def _samples(self, flat: FlatRollout, idx: np.ndarray) -> MultiCriticSamples:
        def tensor(array: np.ndarray) -> th.Tensor:
            return th.as_tensor(array, device=self.device)

        return MultiCriticSamples(
            observations={key: tensor(obs[idx]) for key, obs in flat.observations.items()},
            actions=tensor(flat.actions[idx].astype(np.float32, copy=False)),
            old_values=tensor(flat.values[idx]),
            old_log_prob=tensor(flat.log_probs[idx]),
            advantages=tensor(flat.advantages[idx]),
            returns=tensor(flat.returns[idx]),
        )
