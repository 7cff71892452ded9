"""What observation and reward terms read: one step's state of the selected envs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ablate.sim.frame import Frame
from ablate.sim.reaching import TaskLevel
from ablate.spec.schema import RewardKernels


@dataclass
class TermInputs:
    """(m, ...) arrays of the selected envs; ``actions`` are the actor outputs after clipping."""

    frame: Frame
    level: TaskLevel
    commands: np.ndarray  # (m, 3) vx, vy, vyaw
    gait_phase: np.ndarray  # (m,) in [0, 1)
    actions: dict[str, np.ndarray]  # branch -> (m, a_branch), extras included
    prev_actions: dict[str, np.ndarray]
    prev2_actions: dict[str, np.ndarray]
    target: np.ndarray  # (m, 3) body frame, from the shoulder
    palm_cmd: np.ndarray  # (m, 3) commanded palm direction, body frame; zero when unused
    steps_since_spawn: np.ndarray  # (m,) int
    dist: np.ndarray  # (m,) |ee - target|
    prev_dist: np.ndarray  # (m,) the distance one step before
    foot_contact: np.ndarray  # (m, 2) bool
    foot_speed: np.ndarray  # (m, 2) horizontal foot speed, m/s
    foot_lift: np.ndarray  # (m, 2) foot body height above its standing height, m
    contact_margin: float  # config.task.contact_margin, m: below this lift a foot is in contact
    nominal_height: float
    workspace_radius: float
    kernels: RewardKernels  # config.task.reward_kernels
    standing_command: float  # config.task.standing_command
    policy_dt: float  # derived.policy_dt, s: one control step
