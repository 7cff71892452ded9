"""Robot presets: branch split, bodies, nominal pose and default gains per robot.

Resolution reads these to fill the ``None`` fields of a spec (the nominal pose included:
``robot.nominal_qpos`` lists every controlled and held joint); the sim builds its model
from the resolved record, never from here. mujoco + stdlib only (no torch).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from ablate.spec.contacts import ContactMode

G1_MJCF_ENV = "ABLATE_G1_MJCF"
# mjOption's enums in MuJoCo's order (mjtSolver, mjtCone), as the record spells them
SOLVERS = ("pgs", "cg", "newton")
CONES = ("pyramidal", "elliptic")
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
    # the loco joints the hip_pos penalty holds near nominal (hip roll and yaw: a walk needs
    # hip pitch, not these; unitree_rl_gym's hip_pos term)
    hip_joints: tuple[str, ...]
    nominal_height: float
    nominal_qpos: dict[str, float] = field(default_factory=dict)  # joint -> rad; absent joints: 0
    decimation: int = 5
    # joint -> armature (reflected rotor inertia), kg m^2; absent joints keep the MJCF's
    armature: dict[str, float] = field(default_factory=dict)
    # physics (control.timestep, .solver, .iterations, .ls_iterations, .cone): None keeps the
    # MJCF's own <option>; a value is chosen by measurement (docs/task.md, "Physics")
    timestep: float | None = None
    solver: Literal["newton", "cg", "pgs"] | None = None
    iterations: int | None = None
    ls_iterations: int | None = None
    cone: Literal["pyramidal", "elliptic"] | None = None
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
    hip_joints=("right_hip_x", "right_hip_z", "left_hip_x", "left_hip_z"),
    # torso height with the feet on the floor at the nominal pose (the MJCF spawns it at 1.4, in the air)
    nominal_height=1.29,
    decimation=5,
    kp=(100.0, 40.0, 40.0),
    kd=(5.0, 2.0, 2.0),
    action_scale=0.4,
)

# Unitree's G1 motors' reflected rotor inertia, kg m^2: rotor inertias and two-stage planetary
# gears as Unitree gives them (and mjlab's G1 lists them): sum of stage inertia x (gear ratio
# after it)^2. Unitree's g1_23dof.xml has no armature; without it the light ankle and wrist
# links make the PD unstable at a 5 ms timestep (docs/task.md, "Physics").
ARMATURE_5020 = 0.003609725  # shoulders, elbows, wrist roll
ARMATURE_7520_14 = 0.01017752  # hip pitch, hip yaw, waist yaw
ARMATURE_7520_22 = 0.025101925  # hip roll, knee
ARMATURE_ANKLE = 2 * ARMATURE_5020  # each ankle joint: a linkage driven by two 5020s
G1_ARMATURE = {
    **{
        f"{side}_{joint}_joint": value
        for side in ("left", "right")
        for joint, value in (
            ("hip_pitch", ARMATURE_7520_14),
            ("hip_roll", ARMATURE_7520_22),
            ("hip_yaw", ARMATURE_7520_14),
            ("knee", ARMATURE_7520_22),
            ("ankle_pitch", ARMATURE_ANKLE),
            ("ankle_roll", ARMATURE_ANKLE),
            ("shoulder_pitch", ARMATURE_5020),
            ("shoulder_roll", ARMATURE_5020),
            ("shoulder_yaw", ARMATURE_5020),
            ("elbow", ARMATURE_5020),
            ("wrist_roll", ARMATURE_5020),
        )
    },
    "waist_yaw_joint": ARMATURE_7520_14,
}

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
    hip_joints=(
        "left_hip_roll_joint",
        "left_hip_yaw_joint",
        "right_hip_roll_joint",
        "right_hip_yaw_joint",
    ),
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
    # 50 Hz control as 4 substeps of 5 ms, the solver capped at 10 / 20 iterations (as
    # unitree_rl_gym and mjlab train the G1); chosen by measurement, docs/task.md "Physics"
    decimation=4,
    timestep=0.005,
    solver="newton",
    iterations=10,
    ls_iterations=20,
    cone="pyramidal",
    armature=G1_ARMATURE,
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
