"""What the step's parts share besides the model: the record's fixed numbers and each env's
episode arrays, as attributes of the env (``LocoManipBatchEnv`` derives from ``EnvState``).

They stay the env's own attributes because the step's parts, the SB3 adapter, the
evaluation and the bench read them by these names.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ablate.sim.model import SimModel
from ablate.sim.step_report import COUNTERS, StepReport
from ablate.spec.schema import BRANCHES, RunConfig


class EnvState:
    """Constants fixed by the record (``init_constants``) and the per-env state of n running
    episodes (``init_episodes``); body-frame positions are from the shoulder."""

    def init_constants(
        self,
        config: RunConfig,
        sim: SimModel,
        protocol_mode: Literal["standing", "walking"] | None,
    ) -> None:
        """The branches' widths, the step's timing and limits, and the reward weights."""
        derived = config.derived
        self.obs_terms = {br: tuple(getattr(derived, br).obs_terms) for br in BRANCHES}
        self.obs_dims = {br: getattr(derived, br).obs for br in BRANCHES}
        self.action_dims = {br: getattr(derived, br).action for br in BRANCHES}
        self.applied_dims = {br: getattr(derived, br).action_applied for br in BRANCHES}
        self.n_actions = self.action_dims["loco"] + self.action_dims["arm"]
        self.dt = float(derived.policy_dt)
        self.decimation = int(config.control.decimation or 1)
        self.episode_steps_limit = int(derived.episode_steps)
        # training only: the protocol measures the undisturbed robot
        self.push_every = None if protocol_mode else derived.push_interval_steps
        self.action_scale = float(config.control.action_scale or 1.0)
        self.weights = {br: dict(getattr(config.rewards, br)) for br in BRANCHES}
        self.reward_scale = self.dt if config.rewards.scale_by_dt else 1.0
        # the fall rule's thresholds: base height, and the body z axis's world z (cos of tilt)
        self._fall_height = config.task.fall_height_fraction * sim.nominal_height
        self._fall_up_z = float(np.cos(config.task.fall_tilt))
        # per branch, in the record's order: the report's keys of the reward terms
        self._reward_keys: dict[str, tuple[str, ...]] = {
            br: tuple(f"{br}/{name}" for name in self.weights[br]) for br in BRANCHES
        }

    def init_episodes(self, n: int) -> None:
        """Zeroed (n, ...) arrays of the episodes, the empty report and counters.

        ``commands`` (vx, vy, vyaw), ``target_body``, ``palm_cmd``, ``ee_at_spawn`` and
        ``ee_pos_body`` (n, 3); ``gait_phase``, ``prev_dist`` (n,); ``episode_step``,
        ``steps_since_spawn`` (n,) int64; ``actions``, ``prev_actions``, ``prev2_actions``
        branch -> (n, a_branch); ``feet_prev`` (n, 2, 3) world; ``last_applied_actions``
        (n, a_loco_applied + a_arm_applied); terminal and current observations branch ->
        (n, d_branch) float32.
        """
        self.commands, self.target_body, self.palm_cmd, self.ee_at_spawn, self.ee_pos_body = (
            np.zeros((n, 3)) for _ in range(5)
        )
        self.gait_phase, self.prev_dist = np.zeros(n), np.zeros(n)
        self.episode_step = np.zeros(n, dtype=np.int64)
        self.steps_since_spawn = np.zeros(n, dtype=np.int64)
        self.actions, self.prev_actions, self.prev2_actions = (
            {br: np.zeros((n, self.action_dims[br])) for br in BRANCHES} for _ in range(3)
        )
        self.feet_prev = np.zeros((n, 2, 3))
        self.last_applied_actions = np.zeros((n, sum(self.applied_dims.values())))
        self._terminal_obs: dict[str, np.ndarray] = {
            br: np.zeros((n, self.obs_dims[br]), np.float32) for br in BRANCHES
        }
        self.report = StepReport(
            fell=np.zeros(n, dtype=bool),
            truncated=np.zeros(n, dtype=bool),
            diverged=np.zeros(n, dtype=bool),
            terminal_obs=self._terminal_obs,
        )
        self.counters = dict.fromkeys(COUNTERS, 0)
        self._obs = {br: np.zeros((n, self.obs_dims[br]), np.float32) for br in BRANCHES}
