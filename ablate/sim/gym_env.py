"""A single-env ``gymnasium.Env`` view of the task (for tools that want one).

The observation is the flat concatenation ``[loco, arm]`` (float32); rewards are the
sum of both branches, with each branch's in ``info["reward_branches"]``. A step
that ends an episode returns the terminal observation; call ``reset`` next.
"""

from __future__ import annotations

from typing import Any, Literal

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.spec.schema import BRANCHES, RunConfig


class LocoManipEnv(gym.Env[np.ndarray, np.ndarray]):
    metadata = {"render_modes": []}

    def __init__(
        self,
        config: RunConfig,
        *,
        seed: int = 0,
        protocol_mode: Literal["standing", "walking"] | None = None,
    ) -> None:
        self._vec = LocoManipBatchEnv(
            config, seed=seed, n_envs=1, protocol_mode=protocol_mode, n_threads=1
        )
        d = sum(self._vec.obs_dims.values())
        clip = config.observations.clip
        self.observation_space = spaces.Box(-clip, clip, (d,), np.float32)
        self.action_space = self._vec.action_space

    @property
    def batch_env(self) -> LocoManipBatchEnv:
        return self._vec

    @staticmethod
    def _flat(obs: dict[str, np.ndarray]) -> np.ndarray:
        return np.concatenate([obs[br][0] for br in BRANCHES]).astype(np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None:
            self._vec.reseed(seed)
        obs = self._vec.reset()
        return self._flat(obs), {"level": self._vec.level}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, rewards, dones, infos = self._vec.step(np.asarray(action, dtype=np.float64)[None, :])
        info: dict[str, Any] = {"reward_branches": rewards[0].copy(), "level": self._vec.level}
        if dones[0]:
            flat = self._flat(
                {br: v[None, :] for br, v in infos[0]["terminal_observation"].items()}
            )
            truncated = bool(infos[0]["TimeLimit.truncated"])
            info["diverged"] = bool(infos[0].get("diverged", False))
            return flat, float(rewards[0].sum()), not truncated, truncated, info
        return self._flat(obs), float(rewards[0].sum()), False, False, info  # type: ignore[arg-type]
