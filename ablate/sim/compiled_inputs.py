"""The joints' and feet's per-step quantities that the terms read, compiled, numpy's bits.

As numpy they are a dozen small calls (slices, a norm, comparisons); here one numba call
writes all three. Each value is formed as numpy formed
it: ``contact`` compares the height with ``z0 + margin``, ``speed`` is ``sqrt(dx^2 + dy^2)``
(a two-element row sum, whose order numpy and this share) over ``dt``, ``lift`` the height
less ``z0``; the joints' positions, velocities and power (``frame.gather``'s) are formed
likewise in one call. The pinned rollouts, which read all of them, hold them to their bits.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numba
import numpy as np

from ablate.sim.compiled_sums import _envs_inner, _row_sum

if TYPE_CHECKING:
    from ablate.sim.model import SimModel


@numba.njit(cache=True)
def _feet(  # pragma: no cover - compiled
    feet, feet_prev, z0, margin, dt, contact, speed, lift
):  # fmt: skip
    m, n_feet = feet.shape[0], feet.shape[1]
    for i in range(m):
        for f in range(n_feet):
            z = feet[i, f, 2]
            contact[i, f] = z < z0[f] + margin
            dx = feet[i, f, 0] - feet_prev[i, f, 0]
            dy = feet[i, f, 1] - feet_prev[i, f, 1]
            speed[i, f] = np.sqrt(dx * dx + dy * dy) / dt
            lift[i, f] = z - z0[f]


def feet_quantities(
    feet: np.ndarray, feet_prev: np.ndarray, z0: np.ndarray, margin: float, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(m, 2) each: in contact (bool), horizontal speed (m/s), lift above ``z0`` (m).

    feet, feet_prev: (m, 2, 3) world positions now and one control step before; z0: (2,)
    the feet's standing heights; margin: config.task.contact_margin; dt: derived.policy_dt.
    """
    m, n_feet = feet.shape[0], feet.shape[1]
    contact = np.empty((m, n_feet), dtype=bool)
    speed = np.empty((m, n_feet))
    lift = np.empty((m, n_feet))
    _feet(feet, feet_prev, z0, float(margin), float(dt), contact, speed, lift)
    return contact, speed, lift


@numba.njit(cache=True)
def _joints(  # pragma: no cover - compiled
    qpos, qvel, force, qadr_loco, qadr_arm, nominal_loco, nominal_arm, dadr_loco, dadr_arm,
    actuators_loco, pos_loco, pos_arm, vel_loco, vel_arm, power,
):  # fmt: skip
    m = qpos.shape[0]
    # numpy's power summed |tau * qdot| of two gathers, laid out as vel_loco is
    sequential = _envs_inner(vel_loco)
    scratch = np.empty(actuators_loco.shape[0])
    for i in range(m):
        for j in range(qadr_loco.shape[0]):
            pos_loco[i, j] = qpos[i, qadr_loco[j]] - nominal_loco[j]
        for j in range(qadr_arm.shape[0]):
            pos_arm[i, j] = qpos[i, qadr_arm[j]] - nominal_arm[j]
        for j in range(dadr_loco.shape[0]):
            vel_loco[i, j] = qvel[i, dadr_loco[j]]
        for j in range(dadr_arm.shape[0]):
            vel_arm[i, j] = qvel[i, dadr_arm[j]]
        for j in range(actuators_loco.shape[0]):
            scratch[j] = abs(force[i, actuators_loco[j]] * vel_loco[i, j])
        power[i] = _row_sum(scratch, sequential)


def _fortran(m: int, k: int) -> np.ndarray:
    """An (m, k) float64 array laid out as numpy lays out a column gather: envs innermost."""
    return np.empty((k, m)).T


def joint_quantities(
    qpos: np.ndarray,
    qvel: np.ndarray,
    force: np.ndarray,
    sim: SimModel,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], np.ndarray]:
    """Per group (loco, arm): (m, k) joint positions relative to nominal and joint velocities;
    and (m,) the loco joints' power, sum |tau * qdot|, W.

    qpos, qvel, force: (m, nq), (m, nv), (m, nu) rows of the batch. The arrays are laid out
    as the gathers ``qpos[:, adr] - nominal`` and ``qvel[:, adr]`` lay theirs out, so that
    numpy sums over their joints (``leg_posture``) in the same order as before.
    """
    m = qpos.shape[0]
    groups = ("loco", "arm")
    pos = {g: _fortran(m, len(sim.qpos_adr[g])) for g in groups}
    vel = {g: _fortran(m, len(sim.dof_adr[g])) for g in groups}
    power = np.empty(m)
    _joints(
        qpos, qvel, force,
        sim.qpos_adr["loco"], sim.qpos_adr["arm"],
        sim.nominal_joint_pos["loco"], sim.nominal_joint_pos["arm"],
        sim.dof_adr["loco"], sim.dof_adr["arm"],
        sim.actuators["loco"],
        pos["loco"], pos["arm"], vel["loco"], vel["arm"], power,
    )  # fmt: skip
    return pos, vel, power
