"""What observation and reward terms read: one step's state of the selected envs."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ablate.sim.frame import Frame
from ablate.sim.linalg import norm
from ablate.sim.reaching import TaskLevel
from ablate.spec.schema import RewardKernels


@dataclass
class TermInputs:
    """(m, ...) arrays of the selected envs; ``actions`` are the actor outputs after clipping."""

    # what several terms read, computed once per step on first use
    @cached_property
    def standing(self) -> np.ndarray:
        """(m,) bool: the command is a stand-still one (``|command| < standing_command``)."""
        return norm(self.commands, axis=1) < self.standing_command

    @cached_property
    def gait_sin_cos(self) -> tuple[np.ndarray, np.ndarray]:
        """(m,) each: sin and cos of the gait phase angle, ``2 pi gait_phase``."""
        angle = 2.0 * np.pi * self.gait_phase
        return np.sin(angle), np.cos(angle)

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
    hip_index: np.ndarray  # (k,) int: where robot.hip_joints are among the loco joints
    contact_margin: float  # config.task.contact_margin, m: below this lift a foot is in contact
    nominal_height: float
    workspace_radius: float
    kernels: RewardKernels  # config.task.reward_kernels
    standing_command: float  # config.task.standing_command
    policy_dt: float  # derived.policy_dt, s: one control step


def bind_to_table(
    kind: str, definitions: dict[str, Callable[..., np.ndarray]], names: Iterable[str]
) -> dict[str, Callable[..., np.ndarray]]:
    """``definitions`` in the order of the term table's ``names``; refuses a missing or extra one.

    The table (``ablate.spec.terms``) is what a record may name; a definition it lacks, or a
    name without one, is a programming error, caught when the module is imported.
    """
    names = tuple(names)
    missing = sorted(set(names) - set(definitions))
    extra = sorted(set(definitions) - set(names))
    if missing or extra:
        raise ImportError(
            f"{kind} definitions out of step with ablate.spec.terms: "
            f"missing {missing}, not in the table {extra}"
        )
    return {name: definitions[name] for name in names}
