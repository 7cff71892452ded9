"""Reward terms per branch, vectorised: the numpy definition of each row of ``ablate.spec.terms.REWARD_TERM_TABLE``.

Each term maps ``TermInputs`` to an (m,) unweighted value; the env multiplies by
the record's weight (``config.rewards.<branch>.<term>``). Tracking terms are
``exp(-error^2 / sigma)`` kernels in [0, 1]; penalties are non-negative and carry
negative weights in the record. The kernel widths are record fields
(``config.task.reward_kernels``, as ``TermInputs.kernels``), part of each
term's definition (docs/task.md lists them).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ablate.sim.linalg import norm
from ablate.sim.reaching import palm_angle
from ablate.sim.terms import TermInputs, bind_to_table
from ablate.spec.terms import REWARD_TERM_ROWS

RewardTerm = Callable[[TermInputs], np.ndarray]


def _standing(t: TermInputs) -> np.ndarray:
    return t.standing  # |command| < standing_command, shared by the terms that read it


def _stance_wanted(t: TermInputs) -> np.ndarray:
    """(m, 2) whether each foot should be on the ground: both when standing, alternating when walking."""
    left_stance = t.gait_sin_cos[0] >= 0.0  # sin(2 pi phase)
    wanted = np.empty((left_stance.size, 2), dtype=bool)
    wanted[:, 0], wanted[:, 1] = left_stance, ~left_stance
    wanted[_standing(t)] = True
    return wanted


def _rate(t: TermInputs, b: str) -> np.ndarray:
    return np.square(t.actions[b] - t.prev_actions[b]).sum(axis=1)


def _jerk(t: TermInputs, b: str) -> np.ndarray:
    return np.square(t.actions[b] - 2.0 * t.prev_actions[b] + t.prev2_actions[b]).sum(axis=1)


def _slip(t: TermInputs) -> np.ndarray:
    """(m,) squared horizontal speed of the feet in contact, summed over the feet."""
    return (t.foot_contact * np.square(t.foot_speed)).sum(axis=1)


def _com_stability(t: TermInputs) -> np.ndarray:
    support_centre = t.frame.feet_world[:, :, :2].mean(axis=1)
    return np.exp(
        -np.square(t.frame.com_world[:, :2] - support_centre).sum(axis=1)
        / t.kernels.com_stability_sigma
    )


_LOCO_DEFINITIONS: dict[str, RewardTerm] = {
    "vx": lambda t: np.exp(
        -np.square(t.frame.lin_vel[:, 0] - t.commands[:, 0]) / t.kernels.velocity_sigma
    ),
    "vy": lambda t: np.exp(
        -np.square(t.frame.lin_vel[:, 1] - t.commands[:, 1]) / t.kernels.velocity_sigma
    ),
    "vyaw": lambda t: np.exp(
        -np.square(t.frame.ang_vel[:, 2] - t.commands[:, 2]) / t.kernels.velocity_sigma
    ),
    "height": lambda t: np.exp(
        -np.square(t.frame.height - t.nominal_height) / t.kernels.height_sigma
    ),
    "orientation": lambda t: np.exp(
        -np.square(t.frame.gravity[:, :2]).sum(axis=1) / t.kernels.orientation_sigma
    ),
    # the mean over the feet, as sum / count (what ndarray.mean computes, without its overhead)
    "gait": lambda t: (
        (t.foot_contact == _stance_wanted(t)).sum(axis=1, dtype=np.float64)
        / t.foot_contact.shape[1]
    ),
    "com_stability": _com_stability,
    "leg_posture": lambda t: np.exp(
        -np.square(t.frame.joint_pos["loco"]).sum(axis=1) / t.kernels.leg_posture_sigma
    ),
    "standing_still": lambda t: (
        _standing(t)
        * np.exp(-np.square(t.frame.lin_vel[:, :2]).sum(axis=1) / t.kernels.standing_still_sigma)
    ),
    "foot_stability": lambda t: np.exp(-_slip(t) / t.kernels.foot_slip_sigma),
    "action_rate": lambda t: _rate(t, "loco"),
    "jerk": lambda t: _jerk(t, "loco"),
    "energy": lambda t: t.frame.power,
    "alive": lambda t: np.ones(t.dist.shape[0]),
    # penalties of legged_gym's locomotion set (negative weights): the base bouncing and
    # rocking that tracking alone leaves free; no width, so nothing to make a field
    "lin_vel_z": lambda t: np.square(t.frame.lin_vel[:, 2]),
    "ang_vel_xy": lambda t: np.square(t.frame.ang_vel[:, :2]).sum(axis=1),
    # the swing foot's lift towards contact_margin, in [0, 1]: gait pays only once the foot is
    # off the ground, this ramp gives the way there a slope; 0 when standing (no swing foot)
    "swing_lift": lambda t: (
        ~_stance_wanted(t) * np.clip(t.foot_lift / t.contact_margin, 0.0, 1.0)
    ).sum(axis=1),
    # unitree_rl_gym's hip_pos and contact_no_vel (penalties): hip roll and yaw held near
    # nominal (a yawing hip turns the base), and a foot on the ground held still; quadratic,
    # so neither saturates as the foot_stability kernel does
    "hip_pos": lambda t: np.square(t.frame.joint_pos["loco"][:, t.hip_index]).sum(axis=1),
    "foot_slip": _slip,
    # unitree_rl_gym's feet_swing_height (a penalty): a foot off the ground should be at the
    # swing height, not skimming it; 0 for a foot in contact, so it shapes the swing, not its start
    "swing_height": lambda t: (
        ~t.foot_contact * np.square(t.foot_lift - t.kernels.swing_height)
    ).sum(axis=1),
}

_ARM_DEFINITIONS: dict[str, RewardTerm] = {
    "distance": lambda t: 1.0 - np.tanh(t.dist / t.kernels.distance_scale),
    # a smooth step at the position threshold: ~1 inside, ~0 well outside
    "reaching": lambda t: (
        1.0 / (1.0 + np.exp((t.dist - t.level.pos_threshold) / t.kernels.reaching_sharpness))
    ),
    # progress towards the target within twice the threshold, where shaping is flattest
    "final_push": lambda t: (
        (t.dist < t.kernels.final_push_radius * t.level.pos_threshold)
        * np.clip(
            (t.prev_dist - t.dist) / (t.level.pos_threshold * t.kernels.final_push_progress),
            0.0,
            1.0,
        )
    ),
    "smooth": lambda t: np.exp(-_rate(t, "arm") / t.kernels.smooth_sigma),
    "palm_orient": lambda t: (
        np.exp(-np.square(palm_angle(t.frame.palm_dir, t.palm_cmd)) / t.kernels.palm_orient_sigma)
        if t.level.use_orientation
        else np.zeros(t.dist.shape[0])
    ),
    "action_rate": lambda t: _rate(t, "arm"),
    "jerk": lambda t: _jerk(t, "arm"),
    "workspace_violation": lambda t: (norm(t.frame.ee, axis=1) > t.workspace_radius).astype(
        np.float64
    ),
    "alive": lambda t: np.ones(t.dist.shape[0]),
    # neither robot has fingers: the term exists so that S6u's reward set is expressible
    "gripper": lambda t: np.zeros(t.dist.shape[0]),
}

LOCO_REWARDS = bind_to_table("loco reward", _LOCO_DEFINITIONS, REWARD_TERM_ROWS["loco"])
ARM_REWARDS = bind_to_table("arm reward", _ARM_DEFINITIONS, REWARD_TERM_ROWS["arm"])
REWARDS: dict[str, dict[str, RewardTerm]] = {"loco": LOCO_REWARDS, "arm": ARM_REWARDS}
