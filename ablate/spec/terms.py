"""The catalogue of observation and reward terms: names and sizes, no computation.

The sim implements every name listed here (``ablate.sim.observations`` and
``ablate.sim.rewards``); a test holds the two in step. Sizes depend on the branch's
joint and action counts, so resolution can list every term with its size.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class BranchCounts:
    """What a term's size may depend on."""

    joints: int  # joints this branch controls
    action: int  # this branch's actor outputs, extras included
    loco_joints: int
    arm_joints: int


OBS_TERM_SIZES: dict[str, Callable[[BranchCounts], int]] = {
    "base_lin_vel": lambda c: 3,  # body frame, m/s
    "base_ang_vel": lambda c: 3,  # body frame, rad/s
    "projected_gravity": lambda c: 3,
    "base_height": lambda c: 1,
    "commands": lambda c: 3,  # vx, vy, vyaw
    "gait_phase": lambda c: 2,  # sin, cos
    "joint_pos": lambda c: c.joints,  # own branch, relative to nominal
    "joint_vel": lambda c: c.joints,
    "joint_vel_step": lambda c: c.joints,  # joint_vel x derived.policy_dt, rad per control step
    "loco_joint_pos": lambda c: c.loco_joints,
    "loco_joint_vel": lambda c: c.loco_joints,
    "arm_joint_pos": lambda c: c.arm_joints,
    "arm_joint_vel": lambda c: c.arm_joints,
    "last_action": lambda c: c.action,
    "ee_pos": lambda c: 3,  # body frame, relative to the shoulder
    "target_pos": lambda c: 3,
    "target_delta": lambda c: 3,  # target - ee
    "target_palm_dir": lambda c: 3,  # commanded palm direction, body frame
    "reach_time": lambda c: 1,  # steps since the target spawned / timeout
}

LOCO_REWARD_TERMS: frozenset[str] = frozenset(
    {
        "vx",
        "vy",
        "vyaw",
        "height",
        "orientation",
        "gait",
        "com_stability",
        "leg_posture",
        "standing_still",
        "foot_stability",
        "action_rate",
        "jerk",
        "energy",
        "alive",
        "lin_vel_z",
        "ang_vel_xy",
        "swing_lift",
        "swing_height",
        "hip_pos",
        "foot_slip",
    }
)
ARM_REWARD_TERMS: frozenset[str] = frozenset(
    {
        "distance",
        "reaching",
        "final_push",
        "smooth",
        "palm_orient",
        "action_rate",
        "jerk",
        "workspace_violation",
        "alive",
        "gripper",
    }
)
REWARD_TERMS: dict[str, frozenset[str]] = {"loco": LOCO_REWARD_TERMS, "arm": ARM_REWARD_TERMS}
