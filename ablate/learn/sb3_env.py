"""The task as a stable-baselines3 ``VecEnv``: the torch-free batch env under SB3's interface.

``LocoManipVecEnv`` is ``ablate.sim.batch_env.LocoManipBatchEnv`` (everything the task
does, and every attribute it has) plus SB3's ``VecEnv`` methods; SB3 imports torch, so this
lives with the learner and ``ablate.sim`` stays mujoco + numpy.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvStepReturn

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.spec.schema import RunConfig


class LocoManipVecEnv(LocoManipBatchEnv, VecEnv):
    """``LocoManipBatchEnv`` as an SB3 ``VecEnv`` (same arguments, same step and reset)."""

    render_mode = None

    def __init__(
        self,
        config: RunConfig,
        *,
        seed: int,
        n_envs: int | None = None,
        protocol_mode: Literal["standing", "walking"] | None = None,
        n_threads: int | None = None,
    ) -> None:
        LocoManipBatchEnv.__init__(
            self,
            config,
            seed=seed,
            n_envs=n_envs,
            protocol_mode=protocol_mode,
            n_threads=n_threads,
        )
        VecEnv.__init__(self, self.num_envs, self.observation_space, self.action_space)
        self._pending: np.ndarray | None = None

    def step_async(self, actions: np.ndarray) -> None:
        self._pending = self._validate_actions(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._pending is None:
            raise RuntimeError("step_wait called without step_async")
        actions, self._pending = self._pending, None
        return self._step(actions)  # type: ignore[return-value]

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [getattr(self, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self, attr_name, value)

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        result = getattr(self, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [False for _ in self._indices(indices)]

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        # all randomness is fixed by the constructor's seed (or the protocol's)
        return [None] * self.num_envs

    def _indices(self, indices: VecEnvIndices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, int):
            return [indices]
        return list(indices)
