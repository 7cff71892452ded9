"""Running a plain gymnasium env as one branch, so SB3's own PPO can be the peer.

:class:`SingleBranchVecEnv` wraps a VecEnv with a Box observation space: its
observations become ``{"loco": obs}`` and its rewards (n, 1). Nothing else
changes (same seeding, same resets), so :class:`MultiCriticPPO` with one branch
and one critic sees exactly what SB3's PPO sees.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

BRANCH = "loco"


class SingleBranchVecEnv(VecEnvWrapper):
    def __init__(self, venv: VecEnv, branch: str = BRANCH) -> None:
        assert isinstance(venv.observation_space, spaces.Box)
        self.branch = branch
        super().__init__(venv, observation_space=spaces.Dict({branch: venv.observation_space}))

    def reset(self) -> dict[str, np.ndarray]:
        obs = self.venv.reset()
        assert isinstance(obs, np.ndarray)  # a Box observation space
        return {self.branch: obs}

    def step_wait(self) -> tuple[Any, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        obs, rewards, dones, infos = self.venv.step_wait()
        for info in infos:
            if info.get("terminal_observation") is not None:
                info["terminal_observation"] = {self.branch: info["terminal_observation"]}
        return (
            {self.branch: obs},
            np.asarray(rewards, dtype=np.float32).reshape(-1, 1),
            dones,
            infos,
        )
