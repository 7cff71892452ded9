"""Robot presets: branch split, bodies, nominal pose and default gains per robot.

Resolution reads these to fill the ``None`` fields of a spec (the nominal pose included:
``robot.nominal_qpos`` lists every controlled and held joint); the sim builds its model
from the resolved record, never from here. mujoco + stdlib only (no torch).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from ablate.spec.contacts import ContactMode

G1_MJCF_ENV = "ABLATE_G1_MJCF"
# the mesh-free G1 derived from Unitree's MJCF by scripts/derive_g1.py, shipped with the package
BUNDLED_G1 = (
    Path(__file__).resolve().parents[1] / "robots" / "unitree_g1_23dof" / "g1_23dof_nomesh.xml"
)


@dataclass(frozen=True)
class RobotPreset:
    name: str
    loco_joints: tuple[str, ...]
    arm_joints: tuple[str, ...]
    held_joints: tuple[str, ...]
    base_body: str
    end_effector_body: str
    end_effector_offset: tuple[float, float, float]
    shoulder_body: str
    foot_bodies: tuple[str, str]  # model order
    nominal_height: float
    nominal_qpos: dict[str, float] = field(default_factory=dict)  # joint -> rad; absent joints: 0
    decimation: int = 5
    kp: tuple[float, float, float] = (100.0, 40.0, 40.0)  # loco, arm, held
    kd: tuple[float, float, float] = (5.0, 2.0, 2.0)
    action_scale: float = 0.25
    # the default contact model, chosen by measurement (docs/task.md, "Contact model")
    contacts: ContactMode = "full"


HUMANOID = RobotPreset(
    name="humanoid",
    loco_joints=(
        "abdomen_z",
        "abdomen_y",
        "abdomen_x",
        "right_hip_x",
        "right_hip_z",
        "right_hip_y",
        "right_knee",
        "left_hip_x",
        "left_hip_z",
        "left_hip_y",
        "left_knee",
    ),
    arm_joints=("right_shoulder1", "right_shoulder2", "right_elbow"),
    held_joints=("left_shoulder1", "left_shoulder2", "left_elbow"),
    base_body="torso",
    end_effector_body="right_lower_arm",
    end_effector_offset=(0.18, 0.18, 0.18),
    shoulder_body="right_upper_arm",
    foot_bodies=("right_foot", "left_foot"),
    # torso height with the feet on the floor at the nominal pose (the MJCF spawns it at 1.4, in the air)
    nominal_height=1.29,
    decimation=5,
    kp=(100.0, 40.0, 40.0),
    kd=(5.0, 2.0, 2.0),
    action_scale=0.4,
)

G1_23DOF = RobotPreset(
    name="unitree_g1_23dof",
    loco_joints=(
        "left_hip_pitch_joint",
        "left_hip_roll_joint",
        "left_hip_yaw_joint",
        "left_knee_joint",
        "left_ankle_pitch_joint",
        "left_ankle_roll_joint",
        "right_hip_pitch_joint",
        "right_hip_roll_joint",
        "right_hip_yaw_joint",
        "right_knee_joint",
        "right_ankle_pitch_joint",
        "right_ankle_roll_joint",
    ),
    arm_joints=(
        "right_shoulder_pitch_joint",
        "right_shoulder_roll_joint",
        "right_shoulder_yaw_joint",
        "right_elbow_joint",
        "right_wrist_roll_joint",
    ),
    held_joints=(
        "waist_yaw_joint",
        "left_shoulder_pitch_joint",
        "left_shoulder_roll_joint",
        "left_shoulder_yaw_joint",
        "left_elbow_joint",
        "left_wrist_roll_joint",
    ),
    base_body="pelvis",
    end_effector_body="right_wrist_roll_rubber_hand",
    end_effector_offset=(0.08, 0.0, 0.0),
    shoulder_body="right_shoulder_pitch_link",
    foot_bodies=("left_ankle_roll_link", "right_ankle_roll_link"),
    nominal_height=0.78,
    nominal_qpos={
        "left_hip_pitch_joint": -0.1,
        "right_hip_pitch_joint": -0.1,
        "left_knee_joint": 0.3,
        "right_knee_joint": 0.3,
        "left_ankle_pitch_joint": -0.2,
        "right_ankle_pitch_joint": -0.2,
        "left_shoulder_roll_joint": 0.2,
        "right_shoulder_roll_joint": -0.2,
        "left_elbow_joint": 0.9,
        "right_elbow_joint": 0.9,
    },
    decimation=10,
    kp=(100.0, 40.0, 40.0),
    kd=(2.5, 1.0, 1.0),
    action_scale=0.25,
    contacts="feet_only",
)

PRESETS: dict[str, RobotPreset] = {p.name: p for p in (HUMANOID, G1_23DOF)}


def default_mjcf(name: str) -> Path | None:
    """The MJCF a robot uses when the spec names none; None if it cannot be found."""
    if name == "humanoid":
        import gymnasium  # light: no torch

        return Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets" / "humanoid.xml"
    if name == "unitree_g1_23dof":
        env = os.environ.get(G1_MJCF_ENV)
        if env:
            return Path(env)
        return BUNDLED_G1 if BUNDLED_G1.is_file() else None
    return None
