"""Support and pushes: the external forces and kicks on the base before the physics."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ablate.sim.frame import Bindings
from ablate.sim.support import PelvisSupport

if TYPE_CHECKING:
    from ablate.sim.batch_env import LocoManipBatchEnv


def apply_forces(env: LocoManipBatchEnv, strength: float) -> None:
    """The support's wrench on the base at ``strength``, then the pushes due this step."""
    apply_support(env.b, env.support, strength, env.sim.base_body, env.free_qadr, env.free_dadr)
    if env.push_every is not None:
        push_due(env)


def push_due(env: LocoManipBatchEnv) -> None:
    """``push`` the env's batch at its interval, from its push stream (training only)."""
    assert env.push_every is not None
    push(
        env._rng_push,
        env.b.qvel,
        env.episode_step,
        env.push_every,
        env.task.push_velocity,
        env.free_dadr,
    )


def apply_support(
    b: Bindings,
    support: PelvisSupport,
    strength: float,
    base_body: int,
    free_qadr: int,
    free_dadr: int,
) -> None:
    """Write the support's wrench on the base body into ``xfrc_applied``; zero at no strength."""
    xfrc = b.xfrc_applied
    if strength <= 0.0:
        xfrc[:, base_body] = 0.0
        return
    qpos, qvel = b.qpos, b.qvel
    rot = b.xmat[:, base_body].reshape(-1, 3, 3)
    support.wrench_into(
        strength,
        qpos[:, free_qadr + 2],
        qvel[:, free_dadr + 2],
        rot,
        qvel[:, free_dadr + 3 : free_dadr + 6],
        xfrc[:, base_body],
    )


def push(
    rng: np.random.Generator,
    qvel: np.ndarray,
    episode_step: np.ndarray,
    push_every: int,
    push_velocity: float,
    free_dadr: int,
) -> None:
    """Kick the base of every env whose episode reaches a multiple of ``push_every`` steps
    with this step: U(-v, v) added to its world x and y velocities (``qvel``, (n, nv))."""
    due = np.flatnonzero((episode_step + 1) % push_every == 0)
    if due.size:
        v = push_velocity
        kick = rng.uniform(-v, v, (due.size, 2))
        qvel[due, free_dadr : free_dadr + 2] += kick
