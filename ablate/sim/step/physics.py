"""Physics: one control step of every simulation, and which of them diverged."""

from __future__ import annotations

import mujoco
import mujoco.batch
import numpy as np

from ablate.sim.frame import Bindings

# the stages each step computes at its new state (positions and velocities: what the
# observations read); a persistent batch's next step continues from them
STEP_STAGE = int(mujoco.mjtStage.mjSTAGE_VEL)


def warning_counts(batch: mujoco.batch.Batch) -> np.ndarray:
    """(n,) every env's MuJoCo warnings so far, all kinds summed."""
    return batch.warning[:, :, 1].sum(axis=1)


def advance(
    batch: mujoco.batch.Batch,
    b: Bindings,
    decimation: int,
    warnings_before: np.ndarray,
    physics_log: list[np.ndarray] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Advance every env ``decimation`` physics steps.

    Returns (n,) bool of the envs that diverged (a simulation error, a new warning or a
    non-finite state) and the (n,) warning counts after the step. ``physics_log``, when a
    list, gets the (n, nstate) state the step starts from (benchmarks replay it).
    """
    failed = np.zeros(batch.state.shape[0], dtype=bool)
    if physics_log is not None:
        physics_log.append(batch.state.copy())
    try:
        batch.step(nstep=decimation, stage=STEP_STAGE)
    except mujoco.batch.SimulationError as err:
        failed[err.ids] = True
    warnings = warning_counts(batch)
    diverged = failed | (warnings > warnings_before)
    qpos, qvel = b.qpos, b.qvel
    # a finite sum proves the whole state finite; only otherwise look env by env
    if not np.isfinite(np.add.reduce(qpos, axis=None) + np.add.reduce(qvel, axis=None)):
        diverged |= ~np.isfinite(qpos).all(axis=1) | ~np.isfinite(qvel).all(axis=1)
    return diverged, warnings
