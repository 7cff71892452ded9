"""The kinematic quantities every term reads, gathered once per step from the batch.

All arrays have a leading dimension of the selected envs (``rows``), float64.
"body frame" is the base body's frame; positions "from the shoulder" are
``R^T (p - p_shoulder)`` so that targets move with the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco.batch
import numpy as np

from ablate.sim.compiled_inputs import joint_quantities
from ablate.sim.model import SimModel


def to_body(rot: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """``R^T v`` for (m, 3, 3) world-from-body rotations and (m, 3) world vectors."""
    return np.matmul(vec[:, None, :], rot)[:, 0, :]


def to_world(rot: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """``R v`` for (m, 3, 3) rotations and (m, 3) body vectors."""
    return np.matmul(rot, vec[:, :, None])[:, :, 0]


class Bindings:
    """The batch fields the task reads and writes, bound once."""

    def __init__(self, batch: mujoco.batch.Batch) -> None:
        self.qpos = batch.bind("qpos")
        self.qvel = batch.bind("qvel")
        self.ctrl = batch.bind("ctrl")
        self.xfrc_applied = batch.bind("xfrc_applied")
        self.mocap_pos = batch.bind("mocap_pos")
        self.xpos = batch.bind("xpos")
        self.xmat = batch.bind("xmat")
        self.site_xpos = batch.bind("site_xpos")
        self.subtree_com = batch.bind("subtree_com")
        self.actuator_force = batch.bind("actuator_force")


@dataclass
class Frame:
    """(m, ...) kinematic state of the selected envs."""

    base_pos: np.ndarray  # (m, 3) world
    base_rot: np.ndarray  # (m, 3, 3) world from body
    lin_vel: np.ndarray  # (m, 3) body frame
    ang_vel: np.ndarray  # (m, 3) body frame
    gravity: np.ndarray  # (m, 3) unit gravity in the body frame
    joint_pos: dict[str, np.ndarray]  # group -> (m, n_joints), relative to nominal
    joint_vel: dict[str, np.ndarray]  # group -> (m, n_joints)
    ee_world: np.ndarray  # (m, 3)
    ee: np.ndarray  # (m, 3) body frame, from the shoulder
    shoulder_world: np.ndarray  # (m, 3)
    palm_dir: np.ndarray  # (m, 3) unit palm axis in the body frame
    feet_world: np.ndarray  # (m, 2, 3)
    com_world: np.ndarray  # (m, 3) centre of mass of the robot
    power: np.ndarray  # (m,) sum |tau * qdot| over the loco joints, W

    @property
    def height(self) -> np.ndarray:
        return self.base_pos[:, 2]


def gather(
    sim: SimModel, b: Bindings, rows: np.ndarray | slice, free_qadr: int, free_dadr: int
) -> Frame:
    """Read the frame of ``rows`` from the bound (current-state) derived fields."""
    qpos, qvel = b.qpos[rows], b.qvel[rows]
    xmat = b.xmat[rows]
    rot = xmat[:, sim.base_body].reshape(-1, 3, 3)
    shoulder = b.xpos[rows, sim.shoulder_body]
    ee_world = b.site_xpos[rows, sim.ee_site]
    ee_rot = xmat[:, sim.ee_body].reshape(-1, 3, 3)
    joint_pos, joint_vel, power = joint_quantities(qpos, qvel, b.actuator_force[rows], sim)
    # three products, not one stacked (m, 3, 3) @ R: on an AVX-512 CPU numpy gives the stacked
    # product's rows to_body's bits, on an AVX2 one (X86_V3) 22% of its elements differ
    return Frame(
        base_pos=qpos[:, free_qadr : free_qadr + 3],
        base_rot=rot,
        lin_vel=to_body(rot, qvel[:, free_dadr : free_dadr + 3]),
        # a free joint's angular velocity is already in the body frame
        ang_vel=qvel[:, free_dadr + 3 : free_dadr + 6],
        gravity=-rot[:, 2, :],
        joint_pos=joint_pos,
        joint_vel=joint_vel,
        ee_world=ee_world,
        ee=to_body(rot, ee_world - shoulder),
        shoulder_world=shoulder,
        palm_dir=to_body(rot, ee_rot @ sim.palm_axis),
        feet_world=b.xpos[rows][:, sim.foot_bodies],
        com_world=b.subtree_com[rows, sim.base_body],
        power=power,
    )
