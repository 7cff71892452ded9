"""Actions: check the policy's outputs, clip them and write the controls they command."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from gymnasium import spaces

from ablate.errors import UserError
from ablate.sim.compiled_controls import write_controls
from ablate.sim.model import SimModel
from ablate.spec.schema import BRANCHES, BranchName, RunConfig

if TYPE_CHECKING:
    from ablate.sim.batch_env import LocoManipBatchEnv


def validate_actions(actions: np.ndarray, expected: tuple[int, int]) -> np.ndarray:
    """(n, a_loco + a_arm) float64 of ``actions``; refuses another shape, dtype or a non-finite."""
    actions = np.asarray(actions)
    if actions.shape != expected:
        raise ValueError(f"actions must have shape {expected} (loco then arm), got {actions.shape}")
    if actions.dtype.kind not in "iufc":  # np.number
        raise ValueError(f"actions must be numeric, got {actions.dtype}")
    actions = actions.astype(np.float64)
    # a finite sum proves every action finite; only a non-finite one (or an overflow)
    # needs the per-env look
    if not np.isfinite(np.add.reduce(actions, axis=None)):
        bad = ~np.isfinite(actions).all(axis=1)
        if not bad.any():
            return actions
        envs = np.flatnonzero(bad)
        shown = ", ".join(map(str, envs[:10])) + (", ..." if len(envs) > 10 else "")
        raise ValueError(f"non-finite (NaN or inf) actions in envs {shown}")
    return actions


def write_actions(
    actions: np.ndarray,
    config: RunConfig,
    sim: SimModel,
    action_dims: dict[BranchName, int],
    applied_dims: dict[BranchName, int],
    action_scale: float,
    ctrl: np.ndarray,
) -> tuple[dict[BranchName, np.ndarray], np.ndarray]:
    """Clip ``actions`` and write the controls into ``ctrl`` (n, nu).

    Returns branch -> (n, a_branch) clipped actor outputs (extras included) and the
    (n, a_loco_applied + a_arm_applied) actions applied to the joints.
    """
    n = actions.shape[0]
    clipped = np.empty_like(actions)
    applied = np.empty((n, applied_dims["loco"] + applied_dims["arm"]))
    write_controls(
        actions,
        float(config.control.action_clip),
        action_dims["loco"],
        applied_dims["loco"],
        applied_dims["arm"],
        bool(config.actions.loco.zeroed),  # a zeroed branch's joints stay at nominal
        bool(config.actions.arm.zeroed),
        sim.actuators["loco"],
        sim.actuators["arm"],
        sim.nominal_joint_pos["loco"],
        sim.nominal_joint_pos["arm"],
        action_scale,
        ctrl,
        clipped,
        applied,
    )
    split = action_dims["loco"]
    return {"loco": clipped[:, :split], "arm": clipped[:, split:]}, applied


def apply_actions(env: LocoManipBatchEnv, actions: np.ndarray) -> None:
    """Write the controls of ``actions`` (n, a) and shift the env's action history by one.

    ``env.actions`` becomes the clipped outputs, ``prev_actions`` and ``prev2_actions`` the
    two before (what the rate and jerk terms read); ``last_applied_actions`` the applied ones.
    """
    blocks, env.last_applied_actions = write_actions(
        actions,
        env.config,
        env.sim,
        env.action_dims,
        env.applied_dims,
        env.action_scale,
        env.b.ctrl,
    )
    for br in BRANCHES:
        env.prev2_actions[br], env.prev_actions[br] = env.prev_actions[br], env.actions[br]
        env.actions[br] = blocks[br]


def check_applied_dims(applied_dims: dict[BranchName, int], sim: SimModel) -> None:
    """Refuse a record whose applied actions per branch are not its joints in the model."""
    for br, applied in applied_dims.items():
        if applied != len(sim.joints[br]):
            raise UserError(
                f"{applied} applied actions for {len(sim.joints[br])} joints",
                field=f"derived.{br}.action_applied",
            )


def action_space(n_actions: int, clip: float) -> spaces.Box:
    """The (a_loco + a_arm,) float32 box of the actor outputs, ``[-clip, clip]``."""
    return spaces.Box(-clip, clip, (n_actions,), np.float32)
