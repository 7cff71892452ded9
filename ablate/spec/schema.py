"""The run-spec schema: one training run described completely.

Every field is declared here, with its default and its allowed range, so that the
YAML a user writes, the record that resolution freezes and the errors a user sees
all come from one place. Dotted field paths (``critic.topology``,
``rewards.loco.vx``, ``curriculum.levels[3].pos_threshold``) are the paths of this
model tree.

Fields that default to ``None`` and are documented as "resolved" are filled in by
:func:`ablate.spec.resolve.resolve` from the robot (joint lists, gains) or from a
named preset (curriculum levels); a resolved record never holds a ``None`` there.

No torch here: this module is imported by plan, diff, lock, check and show.
"""

from __future__ import annotations

import functools
import math
import typing
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

BranchName = Literal["loco", "arm"]
BRANCHES: tuple[BranchName, ...] = ("loco", "arm")

PositiveInt = Annotated[int, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0.0)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
UnitFloat = Annotated[float, Field(ge=0.0, le=1.0)]

# Upper bounds of counts, sizes and durations: far above any real run, low enough that
# nothing downstream overflows (a C int, a float to int) or allocates without end.
MAX_ENVS = 65_536
MAX_ITERATIONS = 10_000_000
MAX_STEPS = 1_000_000
MAX_SECONDS = 86_400.0  # one day of simulated time per episode
MAX_LAYER = 65_536
MAX_LEVELS = 256
MAX_SEED = 2**32 - 1  # numpy's seeding takes 32 bits


@functools.cache
def _numeric_not_bool(annotation: Any) -> bool:
    """Whether ``annotation`` holds int or float somewhere, and bool nowhere."""
    seen: set[Any] = set()
    stack = [annotation]
    while stack:
        t = stack.pop()
        if t is bool:
            return False
        seen.add(t)
        stack.extend(a for a in typing.get_args(t) if not isinstance(a, str | int | float | bool))
    return int in seen or float in seen


def _holds_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return True
    if isinstance(value, list | tuple):
        return any(_holds_bool(v) for v in value)
    if isinstance(value, dict):
        return any(_holds_bool(v) for v in value.values())
    return False


class Frozen(BaseModel):
    """Immutable, strict base: unknown fields are errors, instances are hashable values.

    Every number is finite (NaN, inf and 1e309 are refused, in any field) and a boolean is
    never taken for a number (YAML ``true`` is not the integer 1).
    """

    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_a_number(cls, value: Any, info: ValidationInfo) -> Any:
        if _holds_bool(value) and info.field_name is not None:
            field = cls.model_fields.get(info.field_name)
            if field is not None and _numeric_not_bool(field.annotation):
                raise ValueError(f"must be a number, not a boolean (got {value!r})")
        return value


Range = tuple[float, float]


def _ordered(r: Range) -> Range:
    if r[0] > r[1]:
        raise ValueError(f"must be [low, high] with low <= high, got {list(r)}")
    return r


# --------------------------------------------------------------------------- robot


class RobotSpec(Frozen):
    """The robot and its branch split.

    Joint lists left ``None`` are resolved from the robot's defaults
    (``ablate.spec.robots``); every name must be a hinge joint of the MJCF.
    """

    name: Literal["humanoid", "unitree_g1_23dof"] = Field(
        "humanoid",
        description="humanoid: gymnasium's bundled humanoid.xml; unitree_g1_23dof: the paper's robot",
    )
    mjcf: str | None = Field(
        None,
        description="MJCF path; None: bundled (humanoid) or $ABLATE_G1_MJCF (G1). Resolved to an absolute path.",
    )
    mjcf_sha256: str | None = Field(None, description="resolved: sha256 of the MJCF file's bytes")
    loco_joints: tuple[str, ...] | None = Field(
        None, description="joints the locomotion branch controls (resolved)"
    )
    arm_joints: tuple[str, ...] | None = Field(
        None, description="joints the arm branch controls (resolved)"
    )
    held_joints: tuple[str, ...] | None = Field(
        None, description="joints PD-held at nominal (resolved)"
    )
    end_effector_body: str | None = Field(
        None, description="body carrying the end-effector site (resolved)"
    )
    end_effector_offset: tuple[float, float, float] | None = Field(
        None, description="site position in that body's frame, m (resolved)"
    )
    shoulder_body: str | None = Field(
        None, description="body whose origin centres target sampling (resolved)"
    )
    base_body: str | None = Field(
        None, description="floating base body, frame of body-frame quantities (resolved)"
    )
    nominal_height: PositiveFloat | None = Field(
        None, description="standing base height, m (resolved)"
    )
    nominal_qpos: dict[str, float] | None = Field(
        None,
        description="nominal joint pose, joint -> rad: PD targets are residuals on it, held joints "
        "stay at it (resolved: every controlled and held joint; a joint not given takes the "
        "preset's angle, 0 where the preset has none)",
    )
    armature: dict[str, float] | None = Field(
        None,
        description="reflected rotor inertia per joint, joint -> kg m^2, set on the MjSpec "
        "(resolved: every controlled and held joint; a joint not given takes the preset's value, "
        "else the MJCF's own)",
    )
    hip_joints: tuple[str, ...] | None = Field(
        None,
        description="loco joints the hip_pos term penalises away from nominal (resolved: the "
        "preset's hip roll and yaw joints); each must be a loco joint",
    )
    foot_bodies: tuple[str, str] | None = Field(
        None,
        description="the two foot bodies, in model order (resolved); feet_only keeps their geoms colliding",
    )
    contacts: Literal["full", "floor_only", "feet_only"] | None = Field(
        None,
        description="contact model: full: the MJCF's collision bits; floor_only: every colliding "
        "robot geom touches the floor only; feet_only: only the feet's geoms collide, with the "
        "floor (resolved from the robot's default; what it implies is derived.contacts)",
    )


# --------------------------------------------------------------------------- control


class BranchGains(Frozen):
    loco: PositiveFloat
    arm: PositiveFloat
    held: PositiveFloat


class ControlSpec(Frozen):
    """PD position control around the nominal pose; MuJoCo position actuators do the PD."""

    timestep: PositiveFloat | None = Field(
        None,
        le=1.0,
        description="physics timestep, s (resolved: the robot's preset, else the MJCF's)",
    )
    decimation: PositiveInt | None = Field(
        None, le=1000, description="physics substeps per policy step (resolved)"
    )
    # MuJoCo's constraint solver (mjOption), set on the MjSpec at build time whatever the MJCF says;
    # resolved from the robot's preset where it has one, else from the MJCF's <option>
    solver: Literal["newton", "cg", "pgs"] | None = Field(
        None, description="MuJoCo constraint solver (resolved: the robot's preset, else the MJCF's)"
    )
    iterations: PositiveInt | None = Field(
        None,
        le=10000,
        description="solver iterations per physics step, at most (resolved likewise)",
    )
    ls_iterations: PositiveInt | None = Field(
        None,
        le=10000,
        description="line-search iterations per solver iteration, at most (resolved likewise)",
    )
    cone: Literal["pyramidal", "elliptic"] | None = Field(
        None, description="friction cone of the contacts (resolved likewise)"
    )
    kp: BranchGains | None = Field(
        None, description="position gains per joint group, N m/rad (resolved)"
    )
    kd: BranchGains | None = Field(
        None, description="damping per joint group, N m s/rad (resolved)"
    )
    # Unitree's G1 (unitree_rl_gym) sets its gains per joint (hip 100, knee 150, ankle 40):
    # one value per group cannot express a soft ankle under stiff hips
    kp_joints: dict[str, PositiveFloat] | None = Field(
        None,
        description="position gain per joint, joint -> N m/rad (resolved: every controlled and "
        "held joint; a joint not given takes its group's control.kp)",
    )
    kd_joints: dict[str, PositiveFloat] | None = Field(
        None,
        description="damping per joint, joint -> N m s/rad (resolved: every controlled and held "
        "joint; a joint not given takes its group's control.kd)",
    )
    action_scale: float | None = Field(
        None, gt=0.0, description="rad per unit action, residual on nominal (resolved)"
    )
    action_clip: PositiveFloat = Field(
        10.0, description="actions are clipped to [-clip, clip] before scaling"
    )


class SupportSpec(Frozen):
    """A spring-damper that holds the pelvis up and upright; each level sets its strength."""

    height_stiffness: NonNegFloat = Field(
        2000.0, description="N/m at strength 1 (scaled by robot mass / 50 kg)"
    )
    height_damping: NonNegFloat = Field(200.0, description="N s/m at strength 1 (scaled likewise)")
    upright_stiffness: NonNegFloat = Field(
        400.0, description="N m/rad at strength 1 (scaled likewise)"
    )
    upright_damping: NonNegFloat = Field(
        40.0, description="N m s/rad at strength 1 (scaled likewise)"
    )
    reference_mass: PositiveFloat = Field(
        50.0,
        description="kg: the gains above are for a robot of this mass and scale with mass / it",
    )


# --------------------------------------------------------------------------- curriculum


class TargetSampling(Frozen):
    radius: Range = Field((0.18, 0.28), description="distance from the shoulder, m")
    height: Range = Field((-0.15, 0.15), description="height relative to the shoulder, m")
    mode: Literal["relative", "mixed", "absolute"] = "relative"
    workspace_radius: PositiveFloat = Field(
        0.40, description="targets are kept inside this ball around the shoulder, m"
    )
    min_distance: NonNegFloat | None = Field(
        None,
        description="a new target lies at least this far from the end-effector, m; None: the "
        "level's pos_threshold + displacement_threshold, the nearest distance from which a reach "
        "can still be validated (derived.target_min_distance lists what each level uses)",
    )

    # field validators (not a model validator) so that errors carry the field's own path
    @field_validator("radius", "height")
    @classmethod
    def _ranges(cls, r: Range) -> Range:
        return _ordered(r)


class CommandRanges(Frozen):
    vx: Range = (0.0, 0.0)
    vy: Range = (0.0, 0.0)
    vyaw: Range = (0.0, 0.0)

    @field_validator("vx", "vy", "vyaw")
    @classmethod
    def _ranges(cls, r: Range) -> Range:
        return _ordered(r)


class CurriculumLevel(Frozen):
    """One level of a curriculum, fully explicit."""

    commands: CommandRanges = CommandRanges()
    target: TargetSampling = TargetSampling()
    pos_threshold: PositiveFloat = Field(0.12, description="reach radius, m")
    use_orientation: bool = False
    orientation_threshold: PositiveFloat | None = Field(
        None, description="rad; None: orientation not checked"
    )
    orientation_cone: NonNegFloat | None = Field(
        None,
        description="half-angle (rad) of the commanded palm direction around palm-down; None: fixed",
    )
    gripper: bool = Field(
        False, description="gripper phase (S6u's schedule; the 23-DoF G1 has no fingers)"
    )
    payload_kg: NonNegFloat = 0.0
    support: UnitFloat = Field(1.0, description="strength of the pelvis support, 0 (none) to 1")
    success_rate: UnitFloat | None = Field(
        0.30, description="validated reach rate to advance; None: terminal level"
    )
    min_reaches: int = Field(
        50, ge=0, le=10**9, description="reaches at this level before it may advance"
    )
    min_steps: int = Field(
        2000,
        ge=0,
        le=10**12,
        description="env steps (summed over envs) at this level before it may advance",
    )
    advance_by: Literal["reach_rate", "fall_rate"] = Field(
        "reach_rate",
        description="what advances the level: reach_rate (success_rate and min_reaches), or "
        "fall_rate (max_fall_rate over curriculum.fall_window; a locomotion parent's support "
        "fade, whose arm does not reach); success_rate None keeps a level terminal either way",
    )
    max_fall_rate: float = Field(
        1.0,
        ge=0.0,
        le=1000.0,
        description="falls per 1k env steps over the last curriculum.fall_window env steps at "
        "this level: a fall_rate level advances at or below it",
    )
    # eq. (1)'s other two conditions; the defaults are the evaluation protocol's
    displacement_threshold: NonNegFloat = Field(
        0.10,
        description="m the hand must move from where it was at spawn for a reach to be validated",
    )
    timeout_steps: PositiveInt = Field(
        150,
        le=MAX_STEPS,
        description="policy steps a target stays before it times out; a later reach is position-only",
    )


class CurriculumSpec(Frozen):
    schedule: Literal["paper_table1", "paper_s6u_40", "custom"] = Field(
        "paper_table1", description="named preset; custom: levels given in full"
    )
    levels: tuple[CurriculumLevel, ...] | None = Field(
        None, max_length=MAX_LEVELS, description="resolved from the schedule when None"
    )
    start_level: int = Field(0, ge=0, lt=MAX_LEVELS)
    window: PositiveInt = Field(
        200, le=MAX_STEPS, description="recent targets the reach rate is measured over"
    )
    fall_window: PositiveInt = Field(
        20_000,
        le=10**12,
        description="recent env steps (summed over envs) the fall rate of fall_rate levels is measured over",
    )


# --------------------------------------------------------------------------- observations, rewards, actions


class ObservationSpec(Frozen):
    """Named observation terms per branch; sizes are resolved from the robot (see ``derived``)."""

    loco: tuple[str, ...] = (
        "base_lin_vel",
        "base_ang_vel",
        "projected_gravity",
        "commands",
        "gait_phase",
        "joint_pos",
        "joint_vel",
        "last_action",
    )
    arm: tuple[str, ...] = (
        "base_lin_vel",
        "base_ang_vel",
        "projected_gravity",
        "loco_joint_pos",
        "joint_pos",
        "joint_vel",
        "ee_pos",
        "target_pos",
        "target_delta",
        "target_palm_dir",
        "last_action",
    )
    clip: PositiveFloat = 100.0


LOCO_REWARDS_DEFAULT: dict[str, float] = {
    "vx": 5.0,
    "vy": 1.5,
    "vyaw": 1.5,
    "height": 3.0,
    "orientation": 4.0,
    "gait": 2.0,
    "com_stability": 2.5,
    "leg_posture": 2.5,
    "standing_still": 2.0,
    "foot_stability": 1.5,
    "action_rate": -0.03,
    "jerk": -0.02,
    "energy": -0.0005,
    "alive": 0.5,
}
ARM_REWARDS_DEFAULT: dict[str, float] = {
    "distance": 4.0,
    "reaching": 12.0,
    "final_push": 6.0,
    "smooth": 3.0,
    "palm_orient": 3.0,
    "action_rate": -0.05,
    "jerk": -0.03,
    "workspace_violation": -2.0,
    "alive": 0.3,
}


class RewardSpec(Frozen):
    """Reward terms per branch, ``name: weight``; the dual run's 14 + 9 terms by default."""

    loco: dict[str, float] = Field(default_factory=lambda: dict(LOCO_REWARDS_DEFAULT))
    arm: dict[str, float] = Field(default_factory=lambda: dict(ARM_REWARDS_DEFAULT))
    scale_by_dt: bool = Field(False, description="multiply each reward by the policy dt")


class BranchActions(Frozen):
    extra_unapplied: int = Field(
        0,
        ge=0,
        le=64,
        description="outputs the actor emits that never reach the robot (S6u's 7 finger outputs)",
    )
    zeroed: bool = Field(
        False,
        description="the branch's outputs are replaced by zeros before they reach the robot, so "
        "its joints stay PD-held at nominal (a locomotion parent trained and evaluated with the arm still)",
    )


class ActionSpec(Frozen):
    loco: BranchActions = BranchActions()
    arm: BranchActions = BranchActions()


# --------------------------------------------------------------------------- networks and algorithm


class NetworkSpec(Frozen):
    hidden: tuple[Annotated[int, Field(gt=0, le=MAX_LAYER)], ...] = Field((256, 256), max_length=16)
    activation: Literal["elu", "tanh", "relu"] = "elu"


class LogStdSpec(Frozen):
    mode: Literal["learned", "scheduled"] = Field(
        "scheduled",
        description="scheduled: overwritten each iteration, linear from init to final (the paper)",
    )
    init: float = Field(0.5, gt=0.0, description="action std at the start (std, not log)")
    final: float = Field(0.15, gt=0.0, description="action std at the end of a scheduled run")


class ActorSpec(Frozen):
    network: NetworkSpec = NetworkSpec()
    std: LogStdSpec = LogStdSpec()


class CriticSpec(Frozen):
    topology: Literal["unified", "per_branch", "multi_head"] = Field(
        "per_branch",
        description="which value networks and which credit: unified: one network on the "
        "concatenated observations with one value head, whose one advantage serves every actor "
        "(shared network, summed credit; the paper's S6u); per_branch: one network per branch "
        "on its own observations, each serving its own actor (per-branch networks and credit; "
        "S6s); multi_head: one network on the concatenated observations with one value head per "
        "branch, each serving its own actor (shared network, per-branch credit). "
        "derived.learner shows the network, credit and critic table each value implies",
    )
    reward_routing: Literal["by_branch", "summed"] = Field(
        "by_branch",
        description="by_branch: each value head learns the sum of the rewards of the branches it "
        "covers (a unified head: all; a branch head: its own); summed: every head learns the total",
    )
    network: NetworkSpec = NetworkSpec()


class OptimizerSpec(Frozen):
    name: Literal["adamw", "adam"] = "adamw"
    split: Literal["shared", "per_branch", "per_network"] = Field(
        "per_network",
        description="optimisers, each with its own gradient clipping (ppo.max_grad_norm on its "
        "own norm): shared: one over all parameters; per_branch: one per branch with the critic "
        "modules only that branch uses (so the actor's clip norm includes its critic's gradient "
        "under per_branch critics but not under a unified one; the paper's S6s grouping), plus "
        "one for critic modules that serve several branches; per_network: one per actor and one "
        "per critic network with its heads (an actor's clipping never depends on the critic "
        "topology). derived.learner.optimizer_groups lists the groups",
    )
    learning_rate: PositiveFloat = 3e-4
    weight_decay: NonNegFloat = 1e-5
    schedule: Literal["cosine", "constant"] = "cosine"
    min_learning_rate: NonNegFloat = 0.0
    eps: PositiveFloat = 1e-8


class PPOSpec(Frozen):
    gamma: float = Field(0.99, gt=0.0, le=1.0)
    gae_lambda: float = Field(0.95, ge=0.0, le=1.0)
    clip_range: PositiveFloat = 0.2
    value_clip: PositiveFloat | None = Field(0.2, description="None: no value clipping")
    value_clip_scale: Literal["absolute", "return_std"] = Field(
        "absolute",
        description="absolute: a value may move at most value_clip (reward units, SB3's rule) "
        "from the rollout's value, the same number on a summed target as on a branch's; "
        "return_std: at most value_clip x the std of that value head's returns over the rollout, "
        "so the clip binds alike whatever scale the head's target has",
    )
    max_grad_norm: PositiveFloat | None = Field(0.5, description="None: no gradient clipping")
    epochs: PositiveInt = Field(5, le=1000)
    minibatch_size: PositiveInt = Field(4096, le=MAX_ENVS * 1024)
    vf_coef: NonNegFloat = 0.5
    ent_coef: float = 0.01
    ratio: Literal["joint", "per_branch"] = Field(
        "per_branch",
        description="joint: one ratio from the summed log-probs; per_branch: one ratio and clip per actor",
    )
    advantage_normalization: Literal["per_rollout", "per_minibatch", "none"] = "per_rollout"
    reward_clamp: Range | None = Field(
        None, description="[low, high] applied to each critic's reward; None: none"
    )
    timeouts: Literal["terminal", "bootstrap"] = Field(
        "terminal",
        description="terminal: a timeout ends the return (the paper); bootstrap: V(s_T) is added",
    )
    target_kl: PositiveFloat | None = None

    @field_validator("reward_clamp")
    @classmethod
    def _clamp(cls, r: Range | None) -> Range | None:
        return None if r is None else _ordered(r)


class BudgetSpec(Frozen):
    n_envs: PositiveInt = Field(2048, le=MAX_ENVS)
    iterations: PositiveInt = Field(20000, le=MAX_ITERATIONS)
    rollout_steps: PositiveInt = Field(24, le=MAX_STEPS)
    episode_length_s: PositiveFloat = Field(20.0, le=MAX_SECONDS)
    checkpoint_every: PositiveInt = Field(
        50, le=MAX_ITERATIONS, description="iterations between checkpoints"
    )


class BranchTransfer(Frozen):
    """Initialise one branch from a parent run's checkpoint (the paper's S7).

    Two kinds. A *file* transfer names a checkpoint file; its sha256 is its identity
    (resolved, hashed). A *stage* transfer (a sweep's ``parent:``) names the parent run by
    its config hash (``parent``, hashed); its checkpoint lies in the records dir and its
    sha256 is bound at launch, once the parent has trained (a trained checkpoint's bytes
    are reproducible per machine only, so the sha256 is recorded and verified, not hashed).
    The checkpoint path is a location in both: never hashed (docs/record.md).
    """

    branch: BranchName
    checkpoint: str = Field(
        description="the parent's safetensors checkpoint; a stage transfer's is relative to the records dir"
    )
    checkpoint_sha256: str | None = Field(
        None,
        description="sha256 of the checkpoint's bytes: resolved (file), bound at launch (stage)",
    )
    parent: str | None = Field(
        None, description="stage transfer: config hash of the parent run that trains the checkpoint"
    )
    frozen: bool = True
    frozen_actions: Literal["sample", "mean"] = Field(
        "sample",
        description="how a frozen branch acts while the children train: sample (from its "
        "Gaussian, at the std the parent ended with) or mean (its mean action: no sampling "
        "noise, no log-prob ratio, no entropy); evaluation always acts on the means",
    )


# --------------------------------------------------------------------------- evaluation


# the protocol's targets are always on the shell around the shoulder (the paper's
# Sec. IV-A), never relative to the hand; the report sets the training's modes against it
PROTOCOL_TARGET_MODE: Literal["absolute"] = "absolute"


class EvalProtocol(Frozen):
    """The standardized benchmark of the paper's Sec. IV-A; every number is a field."""

    target_radius: Range = (0.18, 0.40)
    target_height: Range = (-0.15, 0.15)
    min_target_distance: NonNegFloat = 0.12
    pos_threshold: PositiveFloat = 0.06
    displacement_threshold: NonNegFloat = 0.10
    timeout_steps: PositiveInt = Field(150, le=MAX_STEPS)
    n_envs: PositiveInt = Field(1, le=MAX_ENVS)
    deterministic: bool = True
    seed: int = Field(42, ge=0, le=MAX_SEED)
    steps_per_mode: PositiveInt = Field(3000, le=MAX_ITERATIONS)
    modes: tuple[Literal["standing", "walking"], ...] = ("standing", "walking")
    walking_command: CommandRanges = CommandRanges(
        vx=(0.0, 0.6), vy=(-0.07, 0.07), vyaw=(-0.13, 0.13)
    )
    support: UnitFloat = Field(0.0, description="pelvis support during evaluation; 0: unsupported")
    tracking_window_cycles: PositiveInt = Field(
        2,
        le=100,
        description="gait cycles (task.gait_frequency) per window of the cycle-averaged "
        "walking tracking error: |command - base velocity averaged over the window|, over "
        "consecutive windows within an episode (one its end cuts short is not counted); a "
        "walking base sways in yaw within every cycle, which the per-step error counts too",
    )


# --------------------------------------------------------------------------- task constants


class RewardKernels(Frozen):
    """The widths inside the reward terms (docs/task.md gives each term's formula)."""

    velocity_sigma: PositiveFloat = Field(
        0.25,
        description="(m/s)^2 and (rad/s)^2: vx, vy, vyaw = exp(-(v - cmd)^2 / sigma), base frame",
    )
    height_sigma: PositiveFloat = Field(
        0.01, description="m^2: height = exp(-(h - h_nom)^2 / sigma)"
    )
    orientation_sigma: PositiveFloat = Field(
        0.05,
        description="unitless: orientation = exp(-|g_xy|^2 / sigma), g the unit gravity in the base frame",
    )
    com_stability_sigma: PositiveFloat = Field(
        0.01, description="m^2: com_stability = exp(-|com_xy - feet_mid_xy|^2 / sigma)"
    )
    leg_posture_sigma: PositiveFloat = Field(
        1.0,
        description="rad^2: leg_posture = exp(-|q_loco - q_nom|^2 / sigma), summed over the loco joints",
    )
    standing_still_sigma: PositiveFloat = Field(
        0.05, description="(m/s)^2: standing_still = [standing] exp(-|v_xy|^2 / sigma)"
    )
    foot_slip_sigma: PositiveFloat = Field(
        0.05, description="(m/s)^2: foot_stability = exp(-sum contact * foot_speed^2 / sigma)"
    )
    distance_scale: PositiveFloat = Field(0.2, description="m: distance = 1 - tanh(dist / scale)")
    reaching_sharpness: PositiveFloat = Field(
        0.02, description="m: reaching = 1 / (1 + exp((dist - pos_threshold) / sharpness))"
    )
    final_push_radius: PositiveFloat = Field(
        2.0, description="x pos_threshold: final_push pays only within this distance of the target"
    )
    final_push_progress: PositiveFloat = Field(
        0.1,
        description="x pos_threshold: progress in one step that earns the full final_push (clipped to 1)",
    )
    smooth_sigma: PositiveFloat = Field(
        0.5,
        description="(action units)^2: smooth = exp(-|a_t - a_t-1|^2 / sigma) of the arm's outputs",
    )
    palm_orient_sigma: PositiveFloat = Field(
        0.5, description="rad^2: palm_orient = exp(-angle^2 / sigma) on levels that use orientation"
    )
    swing_height: PositiveFloat = Field(
        0.08,
        description="m: swing_height = sum over the feet out of contact of (lift - swing_height)^2, "
        "lift the foot body's height above its standing height (unitree_rl_gym targets the foot "
        "link at 0.08 m above the floor: on the G1, whose standing foot link is at 0.035 m, a lift "
        "of 0.045)",
    )


class TaskSpec(Frozen):
    """The task's own constants: what a fall, a contact, the gait and the target sector are."""

    fall_height_fraction: float = Field(
        0.6,
        gt=0.0,
        le=1.0,
        description="a fall: the base below this fraction of robot.nominal_height",
    )
    fall_tilt: PositiveFloat = Field(
        1.0, description="rad: a fall also when the base tilts past this from upright"
    )
    contact_margin: PositiveFloat = Field(
        0.03,
        description="m: a foot is in contact while its body is within this of its standing height",
    )
    gait_frequency: PositiveFloat = Field(
        1.25, description="Hz of the gait phase clock (observed as sin/cos)"
    )
    standing_command: NonNegFloat = Field(
        0.05,
        description="a |command| (m/s, rad/s) below this is 'stand still': both feet down, standing_still pays",
    )
    init_joint_noise: NonNegFloat = Field(
        0.02,
        description="rad: at reset every controlled and held joint starts at nominal + U(-noise, noise)",
    )
    stagger_episodes: bool = Field(
        True,
        description="training: each env's first episode starts at a random step of its time limit, "
        "so timeouts do not land on one step for every env (as rsl_rl does); protocol mode never does",
    )
    integrator: Literal["implicitfast", "implicit", "euler", "rk4"] = Field(
        "implicitfast",
        description="MuJoCo integrator, whatever the MJCF's own (the actuators' damping on the G1's "
        "light wrist links diverges under explicit euler at 2 ms)",
    )
    target_azimuth: Range = Field(
        (-math.pi / 2, math.pi / 6),
        description="rad, base frame (0 forward, + left): the sector absolute targets are drawn in "
        "(default straight right, -pi/2, to 30 deg left of forward, pi/6)",
    )
    push_interval_s: PositiveFloat | None = Field(
        None,
        description="s, training only: every this long into an episode the env's base is pushed, "
        "a velocity drawn from U(-push_velocity, push_velocity) added to each of its world x and y "
        "velocities (legged_gym's push_robots); None: never; the protocol never pushes",
    )
    push_velocity: NonNegFloat = Field(
        1.0, description="m/s: the largest push along each world axis, x and y"
    )
    reward_kernels: RewardKernels = RewardKernels()

    @field_validator("target_azimuth")
    @classmethod
    def _azimuth(cls, r: Range) -> Range:
        return _ordered(r)


# --------------------------------------------------------------------------- the run spec


class RunSpec(Frozen):
    """One training run, completely. ``seed: null`` is expressible, but cannot launch."""

    robot: RobotSpec = RobotSpec()
    control: ControlSpec = ControlSpec()
    support: SupportSpec = SupportSpec()
    curriculum: CurriculumSpec = CurriculumSpec()
    task: TaskSpec = TaskSpec()
    observations: ObservationSpec = ObservationSpec()
    rewards: RewardSpec = RewardSpec()
    actions: ActionSpec = ActionSpec()
    actor: ActorSpec = ActorSpec()
    critic: CriticSpec = CriticSpec()
    optimizer: OptimizerSpec = OptimizerSpec()
    ppo: PPOSpec = PPOSpec()
    budget: BudgetSpec = BudgetSpec()
    transfer: tuple[BranchTransfer, ...] = ()
    evaluation: EvalProtocol = EvalProtocol()
    seed: int | None = Field(
        None, ge=0, le=MAX_SEED, description="None: unseeded (as the paper's runs); cannot launch"
    )


# --------------------------------------------------------------------------- resolved-only fields


class BranchDims(Frozen):
    joints: tuple[str, ...]
    obs_terms: dict[str, int] = Field(description="observation term -> size, in order")
    obs: int
    action: int = Field(description="actor outputs, unapplied extras included")
    action_applied: int
    actor_params: int
    critic_params: int = Field(
        description="this branch's own critic network; 0 unless topology per_branch"
    )


class CriticHead(Frozen):
    """One value head of the learner: what it sees, learns and serves."""

    name: str = Field(description="the head: unified (one head, summed credit) or a branch name")
    network: str = Field(
        description="the trunk it sits on: unified (all branches' observations) or a branch"
    )
    inputs: tuple[BranchName, ...] = Field(
        description="branches whose observations the trunk reads"
    )
    obs: int = Field(description="the trunk's input size")
    reward: dict[str, float] = Field(
        description="branch -> weight: the head learns sum(weight x branch reward) (ppo.reward_clamp applies to that sum)"
    )
    serves: tuple[BranchName, ...] = Field(
        description="actors whose surrogate uses this head's advantage (under ppo.ratio joint, "
        "the joint ratio multiplies every head's advantage)"
    )
    advantage_normalization: str = Field(
        description="over which samples this head's advantage is normalised (one scope per head)"
    )
    reward_clamp: Range | None = Field(description="[low, high] on this head's reward, or None")
    value_clip: str = Field(description="the value clip on this head: none, or its width and scale")


class OptimizerGroup(Frozen):
    """One optimiser; its parameters' gradients are clipped by their own total norm."""

    name: str
    modules: tuple[str, ...] = Field(
        description="actor.<branch> (trunk, head, log-std), critic.trunk.<network>, critic.head.<head>"
    )


class LearnerStructure(Frozen):
    """The learner's effective structure, as the code builds it from the fields above."""

    network: Literal["shared", "per_branch"] = Field(
        description="shared: one critic network on the concatenated observations; per_branch: one per branch"
    )
    credit: Literal["summed", "per_branch"] = Field(
        description="summed: one advantage (of the summed reward) serves every actor; "
        "per_branch: each actor gets its own head's advantage"
    )
    critics: tuple[CriticHead, ...]
    optimizer_groups: tuple[OptimizerGroup, ...]
    max_grad_norm: float | None = Field(description="applied to each group's own norm")
    init_gains: dict[str, float] = Field(
        description="orthogonal-init gain per layer kind (SB3's): trunks sqrt 2, actor heads 0.01, value heads 1"
    )
    init_seeding: str = Field(
        description="how initial weights are drawn: each module from its own generator, seeded "
        "by the run seed and the module's name, so a module's start never depends on what else is built"
    )
    advantage_eps: float = Field(
        description="added to the std when advantages are normalised (SB3's)"
    )
    target_kl_factor: float = Field(
        description="an update's epochs stop once approx_kl > this x ppo.target_kl (SB3's rule; "
        "only with a target_kl)"
    )


class ContactSummary(Frozen):
    """What ``robot.contacts`` makes of the MJCF's geoms (``ablate.spec.contacts``)."""

    colliding_bodies: tuple[str, ...] = Field(
        description="robot bodies with a geom that can touch something"
    )
    contact_geoms: int = Field(description="robot geoms that can touch something")
    self_collision: bool = Field(description="whether two robot geoms can touch each other")


class Derived(Frozen):
    """What resolution computes; never written by a user."""

    loco: BranchDims
    arm: BranchDims
    unified_critic_obs: int
    unified_critic_params: int = Field(
        description="the network on the concatenated observations with its value heads; 0 under per-branch critics"
    )
    n_critics: int
    policy_dt: float
    episode_steps: int
    total_env_steps: int
    learner: LearnerStructure
    target_min_distance: tuple[float, ...] = Field(
        description="m, per curriculum level: the minimum target distance the level uses "
        "(its target.min_distance, or pos_threshold + displacement_threshold where that is None)"
    )
    contacts: ContactSummary
    tracking_window_steps: int = Field(
        description="policy steps per window of the cycle-averaged tracking error: "
        "round(evaluation.tracking_window_cycles / (task.gait_frequency x policy_dt))"
    )
    push_interval_steps: int | None = Field(
        description="policy steps between pushes: round(task.push_interval_s / policy_dt), at "
        "least 1; None without pushes"
    )


class RunConfig(RunSpec):
    """A resolved run spec: every ``None`` documented as resolved is filled, plus ``derived``."""

    derived: Derived
