"""Resets and respawn: envs back at the nominal standing state, commands and targets drawn.

Each random draw reads its own stream (initial states, commands, targets), so that one
stream's draws do not depend on how many of another's a policy happened to use.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco.batch
import numpy as np

from ablate.sim.frame import Bindings, Frame, gather, to_world
from ablate.sim.linalg import norm
from ablate.sim.model import SimModel
from ablate.sim.reaching import TaskLevel, sample_palm_dirs, sample_targets
from ablate.sim.step.physics import STEP_STAGE, warning_counts
from ablate.spec.schema import BRANCHES

if TYPE_CHECKING:
    from ablate.sim.batch_env import LocoManipBatchEnv


def free_joint_addresses(sim: SimModel) -> tuple[int, int]:
    """Where the base's free joint starts in ``qpos`` and in ``qvel``."""
    free = sim.model.body_jntadr[sim.base_body]
    return int(sim.model.jnt_qposadr[free]), int(sim.model.jnt_dofadr[free])


def nominal_controls(sim: SimModel) -> np.ndarray:
    """(nu,) every actuator's target at its joint's nominal position."""
    ctrl = np.zeros(sim.model.nu)
    for g in ("loco", "arm", "held"):
        ctrl[sim.actuators[g]] = sim.nominal_joint_pos[g]
    return ctrl


def nominal_state(
    batch: mujoco.batch.Batch, b: Bindings, sim: SimModel, nominal_ctrl: np.ndarray
) -> np.ndarray:
    """Put every env at the nominal standing state, stages computed; (nstate,) that state."""
    batch.reset()
    b.qpos[:] = sim.init_qpos
    b.ctrl[:] = nominal_ctrl
    batch.forward(stage=STEP_STAGE)
    return batch.state[0].copy()


def reset_simulations(
    batch: mujoco.batch.Batch,
    b: Bindings,
    ids: np.ndarray,
    init_state: np.ndarray,
    rng_init: np.random.Generator,
    joint_noise: float,
    joint_qadr: np.ndarray,
) -> None:
    """Put ``ids`` at ``init_state`` with U(-noise, noise) on every joint angle, stages computed."""
    m = ids.size
    batch.state[ids] = np.broadcast_to(init_state, (m, init_state.size)).copy()
    noise = rng_init.uniform(-joint_noise, joint_noise, (m, joint_qadr.size))
    qpos = b.qpos[ids]
    qpos[:, joint_qadr] += noise
    b.qpos[ids] = qpos
    batch.forward(ids.astype(np.int32), stage=STEP_STAGE)


def draw_commands(
    rng_command: np.random.Generator,
    level: TaskLevel,
    ids: np.ndarray,
    commands: np.ndarray,
    gait_phase: np.ndarray,
) -> None:
    """New (vx, vy, vyaw) commands, uniform in the level's ranges, and gait phases for ``ids``."""
    m = ids.size
    r = level.commands
    lo = np.array([r.vx[0], r.vy[0], r.vyaw[0]])
    hi = np.array([r.vx[1], r.vy[1], r.vyaw[1]])
    commands[ids] = lo + (hi - lo) * rng_command.uniform(size=(m, 3))
    gait_phase[ids] = rng_command.uniform(size=m)


def draw_targets(
    rng_target: np.random.Generator,
    level: TaskLevel,
    ids: np.ndarray,
    ee: np.ndarray,
    target_body: np.ndarray,
    palm_cmd: np.ndarray,
    ee_at_spawn: np.ndarray,
    steps_since_spawn: np.ndarray,
    prev_dist: np.ndarray,
) -> None:
    """A new target (and palm direction) for each of ``ids``, whose hands are at ``ee`` (m, 3)."""
    target = sample_targets(rng_target, ee, level.target, level.azimuth)
    target_body[ids] = target
    palm_cmd[ids] = sample_palm_dirs(rng_target, ids.size, level)
    ee_at_spawn[ids] = ee
    steps_since_spawn[ids] = 0
    prev_dist[ids] = norm(ee - target, axis=1)


def reset_envs(env: LocoManipBatchEnv, ids: np.ndarray) -> Frame:
    """Put ``ids`` back at the nominal standing state with fresh commands and targets.

    Their actions and warning counts restart; returns their (post-reset) frame.
    """
    reset_simulations(
        env.batch,
        env.b,
        ids,
        env._init_state,
        env._rng_init,
        env.task.init_joint_noise,
        env.joint_qadr,
    )
    env._warnings[ids] = warning_counts(env.batch)[ids]
    draw_commands(env._rng_command, env.task_level, ids, env.commands, env.gait_phase)
    env.episode_step[ids] = 0
    for br in BRANCHES:
        env.actions[br][ids] = 0.0
        env.prev_actions[br][ids] = 0.0
        env.prev2_actions[br][ids] = 0.0
    frame = gather(env.sim, env.b, ids, env.free_qadr, env.free_dadr)
    env.feet_prev[ids] = frame.feet_world
    spawn_targets(env, ids, frame.ee)
    return frame


def spawn_targets(env: LocoManipBatchEnv, ids: np.ndarray, ee: np.ndarray) -> None:
    """A new target for each of ``ids`` at the current level, from the target stream."""
    draw_targets(
        env._rng_target,
        env.task_level,
        ids,
        ee,
        env.target_body,
        env.palm_cmd,
        env.ee_at_spawn,
        env.steps_since_spawn,
        env.prev_dist,
    )


def place_target_markers(env: LocoManipBatchEnv) -> None:
    """Move each env's mocap marker to its target, in the world, for rendering a batch state.

    Not part of the step: the marker has no physics, but a write to ``mocap_pos`` makes
    the persistent batch's next step recompute the position and velocity stages that it
    otherwise continues from; the evaluation's renderer places its own marker in its copy
    of the data.
    """
    rot = env.b.xmat[:, env.sim.base_body].reshape(-1, 3, 3)
    shoulder = env.b.xpos[:, env.sim.shoulder_body]
    env.b.mocap_pos[:, env.sim.target_mocap] = shoulder + to_world(rot, env.target_body)
