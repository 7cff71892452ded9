"""Observation terms: every name of ``ablate.spec.terms.OBS_TERM_SIZES``, vectorised.

Each term maps (``TermInputs``, branch) to an (m, size) array; sizes equal the
catalogue's for the branch's counts (a test holds the two in step).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ablate.sim.terms import TermInputs, bind_to_table
from ablate.spec.terms import OBS_TERM_SIZES

ObsTerm = Callable[[TermInputs, str], np.ndarray]


def _gait(t: TermInputs, b: str) -> np.ndarray:
    sin, cos = t.gait_sin_cos  # of 2 pi gait_phase
    out = np.empty((sin.shape[0], 2))
    out[:, 0], out[:, 1] = sin, cos
    return out


_DEFINITIONS: dict[str, ObsTerm] = {
    "base_lin_vel": lambda t, b: t.frame.lin_vel,
    "base_ang_vel": lambda t, b: t.frame.ang_vel,
    "projected_gravity": lambda t, b: t.frame.gravity,
    "base_height": lambda t, b: t.frame.height[:, None],
    "commands": lambda t, b: t.commands,
    "gait_phase": _gait,
    "joint_pos": lambda t, b: t.frame.joint_pos[b],
    "joint_vel": lambda t, b: t.frame.joint_vel[b],
    # the joint velocity as the angle moved in one control step (rad, qdot x policy dt): the
    # same unit and scale as joint_pos, where raw rad/s inputs are ~40x larger on the G1
    "joint_vel_step": lambda t, b: t.frame.joint_vel[b] * t.policy_dt,
    "loco_joint_pos": lambda t, b: t.frame.joint_pos["loco"],
    "loco_joint_vel": lambda t, b: t.frame.joint_vel["loco"],
    "arm_joint_pos": lambda t, b: t.frame.joint_pos["arm"],
    "arm_joint_vel": lambda t, b: t.frame.joint_vel["arm"],
    "last_action": lambda t, b: t.actions[b],
    "ee_pos": lambda t, b: t.frame.ee,
    "target_pos": lambda t, b: t.target,
    "target_delta": lambda t, b: t.target - t.frame.ee,
    "target_palm_dir": lambda t, b: t.palm_cmd,
    "reach_time": lambda t, b: (t.steps_since_spawn / t.level.timeout_steps)[:, None],
}

OBS_TERMS: dict[str, ObsTerm] = bind_to_table("observation", _DEFINITIONS, OBS_TERM_SIZES)


def observe(
    t: TermInputs, branch: str, terms: tuple[str, ...], clip: float, out: np.ndarray
) -> None:
    """Write the branch's (m, d) observation, terms in order, clipped, into ``out`` (float32)."""
    col = 0
    for name in terms:
        value = OBS_TERMS[name](t, branch)
        width = value.shape[1]
        out[:, col : col + width] = value
        col += width
    out.clip(-clip, clip, out=out)  # np.clip's ufunc, without its dispatch
