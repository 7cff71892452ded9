"""Build the task's MuJoCo model from a resolved run record.

The MJCF is loaded into an ``MjSpec`` and edited before compiling: its motors are
replaced by position actuators (MuJoCo does the PD, so a control step is one
``Batch.step(nstep=decimation)``), a floor is added if it has none, an
end-effector site and a mocap target are added. Everything the step path
indexes (joint addresses, actuator order, body ids) is resolved once here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from ablate.errors import UserError
from ablate.spec import contacts, robots
from ablate.spec.schema import RunConfig

EE_SITE = "ablate_end_effector"
TARGET_BODY = "ablate_target"
GROUPS = ("loco", "arm", "held")
# config.task.integrator -> MuJoCo's enum. The default, implicitfast, integrates the
# position actuators' damping implicitly: it is stiff on light links (the G1's wrists,
# ~2e-4 kg m^2) and diverges under explicit euler at the control timestep.
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}


@dataclass(frozen=True)
class SimModel:
    """A compiled task model and the indices the step path uses.

    Actuators are ordered loco joints, then arm joints, then held joints, so
    ``ctrl[:, :n_loco]`` drives the locomotion branch.
    """

    model: mujoco.MjModel
    joints: dict[str, tuple[str, ...]]  # group -> joint names
    qpos_adr: dict[str, np.ndarray]  # group -> (n_joints,) int qpos addresses
    dof_adr: dict[str, np.ndarray]  # group -> (n_joints,) int dof addresses
    actuators: dict[str, np.ndarray]  # group -> (n_joints,) actuator ids
    nominal_joint_pos: dict[str, np.ndarray]  # group -> (n_joints,) rad
    init_qpos: np.ndarray  # (nq,) nominal standing state, feet on the floor
    base_body: int
    ee_site: int
    ee_body: int
    shoulder_body: int
    foot_bodies: np.ndarray  # (2,) body ids, ordered left/right as found
    target_mocap: int
    palm_axis: np.ndarray  # (3,) end-effector body axis that points down at nominal
    total_mass: float
    nominal_height: float
    standing_height: float  # base height with the feet on the floor at the nominal pose


def nominal_pose(config: RunConfig) -> dict[str, float]:
    """Joint -> nominal angle, rad: the record's ``robot.nominal_qpos``, every joint listed."""
    robot = config.robot
    pose = robot.nominal_qpos
    if pose is None:
        raise UserError(
            "the nominal pose is not resolved (a record made before robot.nominal_qpos "
            "existed: plan it again)",
            field="robot.nominal_qpos",
        )
    for group in GROUPS:
        for name in getattr(robot, f"{group}_joints") or ():
            if name not in pose:
                raise UserError(
                    f"joint {name!r} has no nominal angle; a resolved record lists every "
                    "controlled and held joint",
                    field="robot.nominal_qpos",
                )
    return dict(pose)


def _mjcf_path(config: RunConfig) -> Path:
    if config.robot.mjcf is None:
        raise UserError("robot MJCF is not resolved", field="robot.mjcf")
    path = Path(config.robot.mjcf)
    if not path.is_file():
        raise UserError(f"MJCF file {path} does not exist", field="robot.mjcf")
    return path


def _motor_force_limits(spec: mujoco.MjSpec) -> dict[str, float]:
    """Joint -> the torque its original motor could give (|gear * ctrl|), where bounded."""
    limits: dict[str, float] = {}
    for act in spec.actuators:
        if act.trntype != mujoco.mjtTrn.mjTRN_JOINT or not act.target:
            continue
        gear = abs(float(act.gear[0]))
        if act.forcelimited == mujoco.mjtLimited.mjLIMITED_TRUE:
            limits[act.target] = float(max(abs(act.forcerange[0]), abs(act.forcerange[1])))
        elif act.ctrllimited == mujoco.mjtLimited.mjLIMITED_TRUE:
            limits[act.target] = gear * float(max(abs(act.ctrlrange[0]), abs(act.ctrlrange[1])))
    return limits


def _has_floor(spec: mujoco.MjSpec) -> bool:
    return any(g.type == mujoco.mjtGeom.mjGEOM_PLANE for g in spec.worldbody.geoms)


def apply_contacts(spec: mujoco.MjSpec, config: RunConfig) -> None:
    """Set every geom's collision bits as ``robot.contacts`` says (``ablate.spec.contacts``)."""
    robot = config.robot
    if robot.contacts is None or robot.foot_bodies is None:
        raise UserError(
            "the contact model is not resolved (a record made before robot.contacts existed: "
            "plan it again)",
            field="robot.contacts",
        )
    pairs = [(b, g) for b in spec.bodies for g in b.geoms]
    geoms = [
        contacts.GeomBits(body=b.name, contype=int(g.contype), conaffinity=int(g.conaffinity))
        for b, g in pairs
    ]
    parents = {b.name: b.parent.name for b in spec.bodies if b.name != contacts.WORLD}
    lay = contacts.layout(robot.contacts, geoms, parents, robot.foot_bodies)
    for (_, g), (contype, conaffinity) in zip(pairs, lay.bits, strict=True):
        g.contype, g.conaffinity = contype, conaffinity


def apply_physics(spec: mujoco.MjSpec, config: RunConfig) -> None:
    """Set the record's physics options (``control.timestep``, ``.solver``, ``.iterations``,
    ``.ls_iterations``, ``.cone``, ``task.integrator``) on the spec, whatever its MJCF says."""
    control = config.control
    if None in (control.solver, control.iterations, control.ls_iterations, control.cone):
        raise UserError(
            "the physics options are not resolved (a record made before control.solver existed: "
            "plan it again)",
            field="control.solver",
        )
    assert control.timestep is not None and control.solver is not None and control.cone is not None
    spec.option.timestep = control.timestep
    spec.option.integrator = INTEGRATORS[config.task.integrator]
    spec.option.solver = robots.SOLVERS.index(control.solver)
    spec.option.iterations = control.iterations
    spec.option.ls_iterations = control.ls_iterations
    spec.option.cone = robots.CONES.index(control.cone)
    # The task reads no MuJoCo sensor; the G1's IMU accelerometers alone cost a
    # post-constraint pass (mj_rnePostConstraint) in every substep, ~4% of its physics.
    # Sensors never feed back into the dynamics, so every state is bit-identical (tested).
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR


def apply_armature(spec: mujoco.MjSpec, config: RunConfig) -> None:
    """Set each controlled and held joint's armature to ``robot.armature``'s."""
    armature = config.robot.armature
    if armature is None:
        raise UserError(
            "the armature is not resolved (a record made before robot.armature existed: "
            "plan it again)",
            field="robot.armature",
        )
    for name, value in armature.items():
        joint = spec.joint(name)
        if joint is None:
            raise UserError(f"joint {name!r} is not in the MJCF", field=f"robot.armature.{name}")
        joint.armature = value


def build_spec(config: RunConfig) -> mujoco.MjSpec:
    """The edited MjSpec of the task (not compiled)."""
    robot, control = config.robot, config.control
    assert (
        robot.loco_joints is not None
        and robot.arm_joints is not None
        and robot.held_joints is not None
    )
    assert control.kp is not None and control.kd is not None and control.timestep is not None
    spec = mujoco.MjSpec.from_file(str(_mjcf_path(config)))
    apply_contacts(spec, config)
    limits = _motor_force_limits(spec)
    for act in list(spec.actuators):
        spec.delete(act)
    joint_names = {j.name for j in spec.joints}
    apply_armature(spec, config)
    if control.kp_joints is None or control.kd_joints is None:
        raise UserError(
            "the per-joint gains are not resolved (a record made before control.kp_joints "
            "existed: plan it again)",
            field="control.kp_joints",
        )
    groups = {"loco": robot.loco_joints, "arm": robot.arm_joints, "held": robot.held_joints}
    for group, names in groups.items():
        for name in names:
            if name not in joint_names:
                raise UserError(f"joint {name!r} is not in the MJCF", field=f"robot.{group}_joints")
            act = spec.add_actuator(
                name=f"pd_{name}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT
            )
            act.set_to_position(kp=control.kp_joints[name], kv=control.kd_joints[name])
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
            if name in limits:
                act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
                act.forcerange = [-limits[name], limits[name]]
    if not _has_floor(spec):
        spec.worldbody.add_geom(
            name="ablate_floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[50, 50, 0.1],
            rgba=[0.8, 0.9, 0.8, 1],
        )
    ee_body = spec.body(robot.end_effector_body)
    if ee_body is None:
        raise UserError(
            f"body {robot.end_effector_body!r} is not in the MJCF", field="robot.end_effector_body"
        )
    assert robot.end_effector_offset is not None
    ee_body.add_site(name=EE_SITE, pos=list(robot.end_effector_offset), size=[0.01, 0.01, 0.01])
    target = spec.worldbody.add_body(name=TARGET_BODY, mocap=True, pos=[0, 0, -1])
    target.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[0.03, 0, 0],
        contype=0,
        conaffinity=0,
        rgba=[1, 0.2, 0.2, 0.6],
        group=2,
    )
    bodies: tuple[tuple[str | None, str], ...] = (
        (robot.shoulder_body, "robot.shoulder_body"),
        (robot.base_body, "robot.base_body"),
    )
    for body_name, field in bodies:
        if body_name is None or spec.body(body_name) is None:
            raise UserError(f"body {body_name!r} is not in the MJCF", field=field)
    apply_physics(spec, config)
    return spec


def _foot_bodies(model: mujoco.MjModel, names: tuple[str, str]) -> np.ndarray:
    """The record's foot bodies (``robot.foot_bodies``) as (2,) ids; each must have a colliding geom."""
    feet = []
    for name in names:
        body = int(model.body(name).id)
        colliding = [
            g
            for g in range(model.ngeom)
            if _is_descendant(model, int(model.geom_bodyid[g]), body)
            and (model.geom_contype[g] or model.geom_conaffinity[g])
        ]
        if not colliding:
            raise UserError(f"foot body {name!r} has no colliding geom", field="robot.foot_bodies")
        feet.append(body)
    return np.array(feet, dtype=np.int64)


def _is_descendant(model: mujoco.MjModel, child: int, ancestor: int) -> bool:
    b = child
    while b > 0:
        if b == ancestor:
            return True
        b = int(model.body_parentid[b])
    return ancestor == 0


def build_model(config: RunConfig) -> SimModel:
    """Compile the task model of a resolved record and index everything the env needs."""
    robot = config.robot
    assert (
        robot.loco_joints is not None
        and robot.arm_joints is not None
        and robot.held_joints is not None
    )
    assert robot.nominal_height is not None
    model = build_spec(config).compile()
    groups = {"loco": robot.loco_joints, "arm": robot.arm_joints, "held": robot.held_joints}
    pose = nominal_pose(config)
    qpos_adr, dof_adr, acts, nominal = {}, {}, {}, {}
    for group, names in groups.items():
        for name in names:
            if model.joint(name).type[0] != mujoco.mjtJoint.mjJNT_HINGE:
                raise UserError(f"joint {name!r} is not a hinge", field=f"robot.{group}_joints")
        qpos_adr[group] = np.array([model.joint(n).qposadr[0] for n in names], dtype=np.int64)
        dof_adr[group] = np.array([model.joint(n).dofadr[0] for n in names], dtype=np.int64)
        acts[group] = np.array([model.actuator(f"pd_{n}").id for n in names], dtype=np.int64)
        nominal[group] = np.array([pose[n] for n in names], dtype=np.float64)

    base = model.body(robot.base_body).id
    if (
        model.body_jntnum[base] < 1
        or model.jnt_type[model.body_jntadr[base]] != mujoco.mjtJoint.mjJNT_FREE
    ):
        raise UserError(f"base body {robot.base_body!r} has no free joint", field="robot.base_body")
    free_qadr = int(model.jnt_qposadr[model.body_jntadr[base]])

    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    for group in GROUPS:
        qpos[qpos_adr[group]] = nominal[group]
    qpos[free_qadr : free_qadr + 3] = [0.0, 0.0, robot.nominal_height]
    qpos[free_qadr + 3 : free_qadr + 7] = [1.0, 0.0, 0.0, 0.0]
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    assert robot.foot_bodies is not None
    feet = _foot_bodies(model, robot.foot_bodies)
    # lowest point of the feet's collision geoms: shift the base so it touches z = 0
    lowest = np.inf
    for g in range(model.ngeom):
        if _is_descendant(model, int(model.geom_bodyid[g]), int(feet[0])) or _is_descendant(
            model, int(model.geom_bodyid[g]), int(feet[1])
        ):
            if not (model.geom_contype[g] or model.geom_conaffinity[g]):
                continue
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
                low = data.geom_xpos[g, 2] - model.geom_size[g, 0]
            else:
                low = data.geom_xpos[g, 2] - model.geom_rbound[g]
            lowest = min(lowest, float(low))
    standing = robot.nominal_height - lowest
    qpos[free_qadr + 2] = standing
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)

    ee_site = model.site(EE_SITE).id
    ee_body = int(model.site_bodyid[ee_site])
    # the end-effector body axis that points most nearly down at the nominal pose is its palm
    rot = data.xmat[ee_body].reshape(3, 3)
    down_local = rot.T @ np.array([0.0, 0.0, -1.0])
    axis = np.zeros(3)
    k = int(np.argmax(np.abs(down_local)))
    axis[k] = np.sign(down_local[k])
    return SimModel(
        model=model,
        joints={g: tuple(groups[g]) for g in GROUPS},
        qpos_adr=qpos_adr,
        dof_adr=dof_adr,
        actuators=acts,
        nominal_joint_pos=nominal,
        init_qpos=qpos,
        base_body=base,
        ee_site=ee_site,
        ee_body=ee_body,
        shoulder_body=model.body(robot.shoulder_body).id,
        foot_bodies=feet,
        target_mocap=int(model.body_mocapid[model.body(TARGET_BODY).id]),
        palm_axis=axis,
        total_mass=float(model.body_subtreemass[0]),
        nominal_height=float(robot.nominal_height),
        standing_height=float(standing),
    )
