"""Observations: what the terms read, and what an ended episode hands back as its last view."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces

from ablate.sim.compiled_inputs import feet_quantities
from ablate.sim.frame import Frame
from ablate.sim.linalg import norm
from ablate.sim.terms import TermInputs
from ablate.spec.schema import BRANCHES, BranchName

if TYPE_CHECKING:
    from ablate.sim.batch_env import LocoManipBatchEnv


def term_inputs(
    env: LocoManipBatchEnv, frame: Frame, rows: np.ndarray | slice, dist: np.ndarray
) -> TermInputs:
    """The term inputs of the envs ``rows`` at ``frame``; ``dist``: (m,) |ee - target|.

    With ``rows`` a slice the per-env arrays are views of the env's, so what the env changes
    afterwards (a respawned target) is what the observations then read.
    """
    task = env.task
    contact, speed, lift = feet_quantities(
        frame.feet_world, env.feet_prev[rows], env.feet_z0, task.contact_margin, env.dt
    )
    level = env.task_level
    return TermInputs(
        frame=frame,
        level=level,
        commands=env.commands[rows],
        gait_phase=env.gait_phase[rows],
        actions={br: env.actions[br][rows] for br in BRANCHES},
        prev_actions={br: env.prev_actions[br][rows] for br in BRANCHES},
        prev2_actions={br: env.prev2_actions[br][rows] for br in BRANCHES},
        target=env.target_body[rows],
        palm_cmd=env.palm_cmd[rows],
        steps_since_spawn=env.steps_since_spawn[rows],
        dist=dist,
        prev_dist=env.prev_dist[rows],
        foot_contact=contact,
        foot_speed=speed,
        foot_lift=lift,
        hip_index=env.hip_index,
        contact_margin=task.contact_margin,
        nominal_height=env.sim.nominal_height,
        workspace_radius=level.target.workspace_radius,
        kernels=task.reward_kernels,
        standing_command=task.standing_command,
        policy_dt=env.dt,
    )


def observe_rows(env: LocoManipBatchEnv, ids: np.ndarray, frame: Frame) -> None:
    """Write the observations of ``ids`` at their (post-reset) ``frame`` into the env's rows."""
    dist = norm(frame.ee - env.target_body[ids], axis=1)
    inputs = term_inputs(env, frame, ids, dist)
    for br in BRANCHES:
        out = np.empty((ids.size, env.obs_dims[br]), np.float32)
        env._observe(inputs, br, out)
        env._obs[br][ids] = out


def terminal_infos(
    obs: dict[BranchName, np.ndarray],
    terminal_obs: dict[str, np.ndarray],
    done_ids: np.ndarray,
    truncated: np.ndarray,
    diverged: np.ndarray,
) -> list[dict[str, Any]]:
    """SB3's infos, one dict per env; for each of ``done_ids`` its terminal observation.

    ``obs`` (branch -> (n, d) float32) is the post-step view; the done envs' rows, non-finite
    values zeroed, are copied into ``terminal_obs`` and into their infos, with
    ``TimeLimit.truncated`` and, where the simulation diverged, ``diverged``.
    """
    infos: list[dict[str, Any]] = [{} for _ in range(truncated.shape[0])]
    if not done_ids.size:
        return infos
    for br in BRANCHES:
        terminal = np.nan_to_num(obs[br][done_ids], nan=0.0, posinf=0.0, neginf=0.0)
        terminal_obs[br][done_ids] = terminal
    for i in done_ids:
        infos[i] = {
            "terminal_observation": {br: terminal_obs[br][i].copy() for br in BRANCHES},
            "TimeLimit.truncated": bool(truncated[i]),
        }
        if diverged[i]:
            infos[i]["diverged"] = True
    return infos


def observation_space(obs_dims: dict[BranchName, int], clip: float) -> spaces.Dict:
    """branch -> the (d_branch,) float32 box of its observation, ``[-clip, clip]``."""
    return spaces.Dict(
        {br: spaces.Box(-clip, clip, (obs_dims[br],), np.float32) for br in BRANCHES}
    )
