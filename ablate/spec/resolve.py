"""Resolution: a run spec becomes a run config with nothing left implicit.

``resolve(spec)`` fills every robot-dependent ``None`` from ``ablate.spec.robots`` and the
robot's MJCF, expands the curriculum schedule into explicit levels, lists every
observation term with its size, counts obs and action dims per branch from the MJCF's
joints and the MLPs' parameter counts by formula. Names that do not exist (joints, bodies,
observation and reward terms) are refused with the dotted field path.

mujoco is imported inside the function that reads the MJCF (``MjSpec`` parses without
compiling meshes, a few ms); never torch.
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ablate.errors import UserError
from ablate.io import BrokenFile, read_bounded, sha256_file
from ablate.spec import contacts, curricula, robots, structure, terms
from ablate.spec.schema import (
    BRANCHES,
    BranchDims,
    BranchGains,
    BranchTransfer,
    ContactSummary,
    ControlSpec,
    CurriculumLevel,
    CurriculumSpec,
    Derived,
    RobotSpec,
    RunConfig,
    RunSpec,
)


@dataclass(frozen=True)
class MjcfInfo:
    """What resolution needs from an MJCF: hinge joints (model order), bodies, timestep, geoms."""

    path: Path
    sha256: str
    hinge_joints: tuple[str, ...]
    bodies: tuple[str, ...]
    timestep: float
    solver: str  # the MJCF's <option>: "newton" | "cg" | "pgs"
    iterations: int
    ls_iterations: int
    cone: str  # "pyramidal" | "elliptic"
    armature: dict[str, float]  # hinge joint -> the MJCF's armature, kg m^2
    geoms: tuple[contacts.GeomBits, ...]  # every geom, body by body in model order
    parents: dict[str, str]  # body -> parent body

    def contact_summary(self, robot: RobotSpec) -> ContactSummary:
        """What ``robot.contacts`` makes of these geoms (the sim applies the same rule)."""
        assert robot.contacts is not None and robot.foot_bodies is not None
        lay = contacts.layout(robot.contacts, self.geoms, self.parents, robot.foot_bodies)
        return ContactSummary(
            colliding_bodies=lay.colliding_bodies,
            contact_geoms=lay.contact_geoms,
            self_collision=lay.self_collision,
        )


#: An MJCF is read whole before MuJoCo parses it (its sha256 is the record's): a robot's
#: model is tens to hundreds of KB; anything past this bound is not one.
MAX_MJCF_BYTES = 16 << 20


def read_mjcf(path: Path, *, field: str = "robot.mjcf") -> MjcfInfo:
    """Parse an MJCF (no mesh compilation) and list its hinge joints and bodies."""
    try:
        data = read_bounded(path, limit=MAX_MJCF_BYTES, what="robot model (MJCF)")
    except FileNotFoundError:
        raise UserError(f"MJCF file {path} does not exist", field=field) from None
    except BrokenFile as err:  # a FIFO, a device, a directory, too big: never read on
        raise UserError(f"{path}: {err.message}", field=field) from None
    except OSError as exc:
        raise UserError(f"cannot read MJCF file {path}: {exc.strerror}", field=field) from None
    import mujoco  # heavy-ish; only resolution needs it

    try:
        mj = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UserError(f"{path} is not a valid MJCF: {first}", field=field) from None
    hinges = tuple(j.name for j in mj.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE)
    bodies = tuple(b.name for b in mj.bodies)
    geoms = tuple(
        contacts.GeomBits(body=b.name, contype=int(g.contype), conaffinity=int(g.conaffinity))
        for b in mj.bodies
        for g in b.geoms
    )
    parents = {b.name: b.parent.name for b in mj.bodies if b.name != contacts.WORLD}
    return MjcfInfo(
        path=path,
        sha256=hashlib.sha256(data).hexdigest(),
        hinge_joints=hinges,
        bodies=bodies,
        timestep=float(mj.option.timestep),
        solver=robots.SOLVERS[int(mj.option.solver)],
        iterations=int(mj.option.iterations),
        ls_iterations=int(mj.option.ls_iterations),
        cone=robots.CONES[int(mj.option.cone)],
        armature={
            j.name: float(j.armature) for j in mj.joints if j.type == mujoco.mjtJoint.mjJNT_HINGE
        },
        geoms=geoms,
        parents=parents,
    )


def _locate(path_text: str, base_dir: Path | None) -> Path:
    p = Path(os.path.expandvars(os.path.expanduser(path_text)))
    if not p.is_absolute():
        p = (base_dir or Path.cwd()) / p
    return p.resolve()


def _allowed(names: Sequence[str]) -> str:
    return ", ".join(names)


def _check_joints(field: str, names: Sequence[str], mjcf: MjcfInfo, seen: dict[str, str]) -> None:
    for i, name in enumerate(names):
        if name not in mjcf.hinge_joints:
            raise UserError(
                f"'{name}' is not a hinge joint of {mjcf.path.name}; allowed: {_allowed(mjcf.hinge_joints)}",
                field=f"{field}[{i}]",
            )
        if name in seen:
            raise UserError(
                f"joint '{name}' is already in {seen[name]}; a joint belongs to one group only",
                field=f"{field}[{i}]",
            )
        seen[name] = field


def _resolve_nominal_qpos(
    given: dict[str, float] | None,
    preset_pose: dict[str, float],
    joints: Sequence[str],
    mjcf: MjcfInfo,
) -> dict[str, float]:
    """Every controlled and held joint's nominal angle: given, else the preset's, else 0."""
    given = given or {}
    for name, angle in given.items():
        if name not in joints:
            raise UserError(
                f"'{name}' is not a controlled or held joint of {mjcf.path.name}; "
                f"allowed: {_allowed(joints)}",
                field=f"robot.nominal_qpos.{name}",
            )
        if not math.isfinite(angle):
            raise UserError(
                f"nominal angle {angle} is not finite; give an angle in rad",
                field=f"robot.nominal_qpos.{name}",
            )
    return {name: float(given.get(name, preset_pose.get(name, 0.0))) for name in joints}


def _resolve_armature(
    given: dict[str, float] | None,
    preset_armature: dict[str, float],
    joints: Sequence[str],
    mjcf: MjcfInfo,
) -> dict[str, float]:
    """Every controlled and held joint's armature: given, else the preset's, else the MJCF's."""
    given = given or {}
    for name, value in given.items():
        if name not in joints:
            raise UserError(
                f"'{name}' is not a controlled or held joint of {mjcf.path.name}; "
                f"allowed: {_allowed(joints)}",
                field=f"robot.armature.{name}",
            )
        if not (math.isfinite(value) and value >= 0.0):
            raise UserError(
                f"armature {value} is not a finite value >= 0; give kg m^2",
                field=f"robot.armature.{name}",
            )
    return {
        name: float(given.get(name, preset_armature.get(name, mjcf.armature[name])))
        for name in joints
    }


def _resolve_robot(spec: RobotSpec, base_dir: Path | None) -> tuple[RobotSpec, MjcfInfo]:
    preset = robots.PRESETS[spec.name]
    if spec.mjcf is not None:
        mjcf_path = _locate(spec.mjcf, base_dir)
    else:
        default = robots.default_mjcf(spec.name)
        if default is None:
            raise UserError(
                f"robot '{spec.name}' has no bundled model; set robot.mjcf or ${robots.G1_MJCF_ENV} "
                "to the path of its MJCF",
                field="robot.mjcf",
            )
        mjcf_path = default.resolve()
    mjcf = read_mjcf(mjcf_path)
    if spec.mjcf_sha256 is not None and spec.mjcf_sha256 != mjcf.sha256:
        raise UserError(
            f"{mjcf_path} has sha256 {mjcf.sha256}, the spec pins {spec.mjcf_sha256}; "
            "the model file changed (remove the pin or point at the pinned file)",
            field="robot.mjcf_sha256",
        )

    seen: dict[str, str] = {}
    loco = spec.loco_joints if spec.loco_joints is not None else preset.loco_joints
    arm = spec.arm_joints if spec.arm_joints is not None else preset.arm_joints
    _check_joints("robot.loco_joints", loco, mjcf, seen)
    _check_joints("robot.arm_joints", arm, mjcf, seen)
    if not loco:
        raise UserError(
            "the locomotion branch controls no joint; give at least one", field="robot.loco_joints"
        )
    if not arm:
        raise UserError(
            "the arm branch controls no joint; give at least one", field="robot.arm_joints"
        )
    if spec.held_joints is None:
        # Everything no branch controls is held at nominal; in MJCF order, like the presets.
        held = tuple(j for j in mjcf.hinge_joints if j not in seen)
    else:
        held = spec.held_joints
    _check_joints("robot.held_joints", held, mjcf, seen)
    missing = [j for j in mjcf.hinge_joints if j not in seen]
    if missing:
        raise UserError(
            f"joints {', '.join(missing)} are in no group; add them to robot.held_joints "
            "(every hinge joint is controlled by a branch or held)",
            field="robot.held_joints",
        )

    nominal = _resolve_nominal_qpos(
        spec.nominal_qpos, preset.nominal_qpos, (*loco, *arm, *held), mjcf
    )

    resolved: dict[str, object] = {}
    for field, given, default_body in (
        ("end_effector_body", spec.end_effector_body, preset.end_effector_body),
        ("shoulder_body", spec.shoulder_body, preset.shoulder_body),
        ("base_body", spec.base_body, preset.base_body),
    ):
        body = given if given is not None else default_body
        if body not in mjcf.bodies:
            raise UserError(
                f"'{body}' is not a body of {mjcf.path.name}; allowed: {_allowed(mjcf.bodies[1:])}",
                field=f"robot.{field}",
            )
        resolved[field] = body
    feet = spec.foot_bodies if spec.foot_bodies is not None else preset.foot_bodies
    for i, body in enumerate(feet):
        if body not in mjcf.bodies:
            raise UserError(
                f"'{body}' is not a body of {mjcf.path.name}; allowed: {_allowed(mjcf.bodies[1:])}",
                field=f"robot.foot_bodies[{i}]",
            )
    if feet[0] == feet[1]:
        raise UserError("the two feet are one body; give two", field="robot.foot_bodies")
    resolved["foot_bodies"] = tuple(feet)
    hips = spec.hip_joints if spec.hip_joints is not None else preset.hip_joints
    for i, name in enumerate(hips):
        if name not in loco:
            raise UserError(
                f"'{name}' is not a loco joint; allowed: {_allowed(loco)}",
                field=f"robot.hip_joints[{i}]",
            )
    resolved["hip_joints"] = tuple(hips)
    resolved["contacts"] = spec.contacts if spec.contacts is not None else preset.contacts

    robot = spec.model_copy(
        update={
            "mjcf": str(mjcf_path),
            "mjcf_sha256": mjcf.sha256,
            "loco_joints": tuple(loco),
            "arm_joints": tuple(arm),
            "held_joints": tuple(held),
            "end_effector_offset": spec.end_effector_offset
            if spec.end_effector_offset is not None
            else preset.end_effector_offset,
            "nominal_height": spec.nominal_height
            if spec.nominal_height is not None
            else preset.nominal_height,
            "nominal_qpos": nominal,
            "armature": _resolve_armature(
                spec.armature, preset.armature, (*loco, *arm, *held), mjcf
            ),
            **resolved,
        }
    )
    return robot, mjcf


def _first_given(*values: object) -> object:
    return next(v for v in values if v is not None)


def _resolve_joint_gains(
    field: str, given: dict[str, float] | None, groups: BranchGains, robot: RobotSpec
) -> dict[str, float]:
    """Every controlled and held joint's gain: given, else its group's (``control.kp``/``kd``)."""
    assert robot.loco_joints is not None and robot.arm_joints is not None
    assert robot.held_joints is not None
    by_group = {"loco": robot.loco_joints, "arm": robot.arm_joints, "held": robot.held_joints}
    joints = [j for names in by_group.values() for j in names]
    given = given or {}
    for name in given:
        if name not in joints:
            raise UserError(
                f"'{name}' is not a controlled or held joint; allowed: {_allowed(joints)}",
                field=f"{field}.{name}",
            )
    return {
        name: float(given.get(name, getattr(groups, group)))
        for group, names in by_group.items()
        for name in names
    }


def _resolve_control(spec: ControlSpec, robot: RobotSpec, mjcf: MjcfInfo) -> ControlSpec:
    preset = robots.PRESETS[robot.name]
    kp = (
        spec.kp
        if spec.kp is not None
        else BranchGains(loco=preset.kp[0], arm=preset.kp[1], held=preset.kp[2])
    )
    kd = (
        spec.kd
        if spec.kd is not None
        else BranchGains(loco=preset.kd[0], arm=preset.kd[1], held=preset.kd[2])
    )
    return spec.model_copy(
        update={
            # each physics field: the spec's, else the preset's, else the MJCF's own
            **{
                name: _first_given(getattr(spec, name), getattr(preset, name), getattr(mjcf, name))
                for name in ("timestep", "solver", "iterations", "ls_iterations", "cone")
            },
            "decimation": spec.decimation if spec.decimation is not None else preset.decimation,
            "kp": kp,
            "kd": kd,
            "kp_joints": _resolve_joint_gains("control.kp_joints", spec.kp_joints, kp, robot),
            "kd_joints": _resolve_joint_gains("control.kd_joints", spec.kd_joints, kd, robot),
            "action_scale": spec.action_scale
            if spec.action_scale is not None
            else preset.action_scale,
        }
    )


def level_min_distance(level: CurriculumLevel) -> float:
    """The minimum target distance a level uses, m: ``target.min_distance`` where given, else
    ``pos_threshold + displacement_threshold``, the nearest distance from which a reach can
    still be validated (a nearer target is within the threshold before the hand has moved
    ``displacement_threshold``, so it can only be reached position-only)."""
    if level.target.min_distance is not None:
        return level.target.min_distance
    return round(level.pos_threshold + level.displacement_threshold, 12)


def _resolve_curriculum(spec: CurriculumSpec) -> CurriculumSpec:
    if spec.schedule == "custom":
        if not spec.levels:
            raise UserError(
                "schedule 'custom' needs its levels given in full; or pick schedule paper_table1 or paper_s6u_40",
                field="curriculum.levels",
            )
        levels = spec.levels
    else:
        levels = curricula.SCHEDULES[spec.schedule]()
        # A resolved config re-resolves to itself; other levels beside a named schedule are ambiguous.
        if spec.levels is not None and spec.levels != levels:
            raise UserError(
                f"levels are given but schedule is '{spec.schedule}'; set schedule: custom to give "
                "levels, or drop levels to use the named schedule",
                field="curriculum.levels",
            )
    if spec.start_level >= len(levels):
        raise UserError(
            f"start level {spec.start_level} does not exist; allowed: 0 to {len(levels) - 1}",
            field="curriculum.start_level",
        )
    for i, level in enumerate(levels):
        if level.use_orientation and level.orientation_threshold is None:
            raise UserError(
                "use_orientation is true but orientation_threshold is null; give a threshold in rad",
                field=f"curriculum.levels[{i}].orientation_threshold",
            )
    return spec.model_copy(update={"levels": tuple(levels)})


def mlp_params(n_in: int, hidden: Sequence[int], n_out: int) -> int:
    """Weights + biases of a fully connected net n_in -> hidden... -> n_out."""
    sizes = [n_in, *hidden, n_out]
    return sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:], strict=False))


def _check_terms(spec: RunSpec) -> None:
    for branch in BRANCHES:
        names = getattr(spec.observations, branch)
        for i, name in enumerate(names):
            terms.check_observation_term(branch, i, name)
            if name in names[:i]:
                raise UserError(
                    f"observation term '{name}' is listed twice",
                    field=f"observations.{branch}[{i}]",
                )
        if not names:
            raise UserError(
                "a branch needs at least one observation term", field=f"observations.{branch}"
            )
        for name in getattr(spec.rewards, branch):
            terms.check_reward_term(branch, name)


def _resolve_transfer(spec: RunSpec, base_dir: Path | None) -> tuple[BranchTransfer, ...]:
    out = []
    for i, t in enumerate(spec.transfer):
        if t.frozen_actions == "mean" and not t.frozen:
            raise UserError(
                "is mean, but the branch is fine-tuned (frozen: false), and a branch that "
                "trains samples its actions; allowed: frozen: true, or frozen_actions: sample",
                field=f"transfer[{i}].frozen_actions",
            )
        if t.parent is not None:
            # a stage transfer: the parent may not have trained yet; launch binds the sha256
            out.append(t)
            continue
        path = _locate(t.checkpoint, base_dir)
        try:
            digest = sha256_file(path)  # streamed, a regular file only
        except BrokenFile as err:
            raise UserError(f"{path}: {err.message}", field=f"transfer[{i}].checkpoint") from None
        except OSError:
            raise UserError(
                f"checkpoint {path} cannot be read", field=f"transfer[{i}].checkpoint"
            ) from None
        if t.checkpoint_sha256 is not None and t.checkpoint_sha256 != digest:
            raise UserError(
                f"{path} has sha256 {digest}, the spec pins {t.checkpoint_sha256}",
                field=f"transfer[{i}].checkpoint_sha256",
            )
        out.append(t.model_copy(update={"checkpoint": str(path), "checkpoint_sha256": digest}))
    branches = [t.branch for t in out]
    if len(set(branches)) != len(branches):
        raise UserError("a branch is transferred twice; give each branch once", field="transfer")
    return tuple(out)


def resolve(spec: RunSpec, *, base_dir: Path | None = None) -> RunConfig:
    """Resolve ``spec`` completely. ``base_dir``: where relative paths (MJCF, checkpoints) start.

    Raises ``UserError`` (with ``field`` set, ``file`` not) for names that do not exist
    and for values that are valid alone but not together.
    """
    robot, mjcf = _resolve_robot(spec.robot, base_dir)
    control = _resolve_control(spec.control, robot, mjcf)
    curriculum = _resolve_curriculum(spec.curriculum)
    _check_terms(spec)
    transfer = _resolve_transfer(spec, base_dir)

    batch = spec.budget.n_envs * spec.budget.rollout_steps
    if spec.ppo.minibatch_size > batch:
        raise UserError(
            f"minibatch of {spec.ppo.minibatch_size} exceeds the rollout batch of {batch} samples "
            f"(budget.n_envs {spec.budget.n_envs} x budget.rollout_steps {spec.budget.rollout_steps}); "
            f"allowed: 1 to {batch}",
            field="ppo.minibatch_size",
        )
    joints = {"loco": robot.loco_joints or (), "arm": robot.arm_joints or ()}
    per_branch_critics = spec.critic.topology == "per_branch"
    dims: dict[str, BranchDims] = {}
    for branch in BRANCHES:
        n_joints = len(joints[branch])
        n_action = n_joints + getattr(spec.actions, branch).extra_unapplied
        counts = terms.BranchCounts(
            joints=n_joints,
            action=n_action,
            loco_joints=len(joints["loco"]),
            arm_joints=len(joints["arm"]),
        )
        obs_terms = {
            name: terms.OBS_TERM_SIZES[name](counts) for name in getattr(spec.observations, branch)
        }
        n_obs = sum(obs_terms.values())
        actor_params = mlp_params(n_obs, spec.actor.network.hidden, n_action)
        if spec.actor.std.mode == "learned":
            actor_params += n_action  # one log-std per action
        dims[branch] = BranchDims(
            joints=tuple(joints[branch]),
            obs_terms=obs_terms,
            obs=n_obs,
            action=n_action,
            action_applied=n_joints,
            actor_params=actor_params,
            critic_params=mlp_params(n_obs, spec.critic.network.hidden, 1)
            if per_branch_critics
            else 0,
        )
    unified_obs = dims["loco"].obs + dims["arm"].obs
    assert control.timestep is not None and control.decimation is not None
    policy_dt = round(control.timestep * control.decimation, 12)
    learner = structure.learner_structure(
        branches=BRANCHES,
        obs_dims={b: dims[b].obs for b in BRANCHES},
        topology=spec.critic.topology,
        reward_routing=spec.critic.reward_routing,
        split=spec.optimizer.split,
        advantage_normalization=spec.ppo.advantage_normalization,
        reward_clamp=spec.ppo.reward_clamp,
        value_clip=spec.ppo.value_clip,
        value_clip_scale=spec.ppo.value_clip_scale,
        max_grad_norm=spec.ppo.max_grad_norm,
    )
    n_heads = len(learner.critics)
    derived = Derived(
        loco=dims["loco"],
        arm=dims["arm"],
        unified_critic_obs=unified_obs,
        # one trunk on the concatenation with a value head per output (multi_head: two)
        unified_critic_params=0
        if per_branch_critics
        else mlp_params(unified_obs, spec.critic.network.hidden, n_heads),
        n_critics=n_heads,
        policy_dt=policy_dt,
        episode_steps=max(1, round(spec.budget.episode_length_s / policy_dt)),
        total_env_steps=batch * spec.budget.iterations,
        learner=learner,
        target_min_distance=tuple(level_min_distance(lv) for lv in curriculum.levels or ()),
        contacts=mjcf.contact_summary(robot),
        tracking_window_steps=max(
            1,
            round(spec.evaluation.tracking_window_cycles / (spec.task.gait_frequency * policy_dt)),
        ),
        push_interval_steps=(
            None
            if spec.task.push_interval_s is None
            else max(1, round(spec.task.push_interval_s / policy_dt))
        ),
    )
    data = spec.model_dump()
    data.update(
        robot=robot.model_dump(),
        control=control.model_dump(),
        curriculum=curriculum.model_dump(),
        transfer=[t.model_dump() for t in transfer],
        derived=derived.model_dump(),
    )
    return RunConfig.model_validate(data)
