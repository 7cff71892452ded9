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

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

BranchName = Literal["loco", "arm"]
BRANCHES: tuple[BranchName, ...] = ("loco", "arm")

PositiveInt = Annotated[int, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0.0)]
PositiveFloat = Annotated[float, Field(gt=0.0)]
UnitFloat = Annotated[float, Field(ge=0.0, le=1.0)]


class Frozen(BaseModel):
    """Immutable, strict base: unknown fields are errors, instances are hashable values."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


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
        "humanoid", description="humanoid: gymnasium's bundled humanoid.xml; unitree_g1_23dof: the paper's robot"
    )
    mjcf: str | None = Field(
        None, description="MJCF path; None: bundled (humanoid) or $ABLATE_G1_MJCF (G1). Resolved to an absolute path."
    )
    mjcf_sha256: str | None = Field(None, description="resolved: sha256 of the MJCF file's bytes")
    loco_joints: tuple[str, ...] | None = Field(None, description="joints the locomotion branch controls (resolved)")
    arm_joints: tuple[str, ...] | None = Field(None, description="joints the arm branch controls (resolved)")
    held_joints: tuple[str, ...] | None = Field(None, description="joints PD-held at nominal (resolved)")
    end_effector_body: str | None = Field(None, description="body carrying the end-effector site (resolved)")
    end_effector_offset: tuple[float, float, float] | None = Field(
        None, description="site position in that body's frame, m (resolved)"
    )
    shoulder_body: str | None = Field(None, description="body whose origin centres target sampling (resolved)")
    base_body: str | None = Field(None, description="floating base body, frame of body-frame quantities (resolved)")
    nominal_height: PositiveFloat | None = Field(None, description="standing base height, m (resolved)")
    nominal_qpos: dict[str, float] | None = Field(
        None,
        description="nominal joint pose, joint -> rad: PD targets are residuals on it, held joints "
        "stay at it (resolved: every controlled and held joint; a joint not given takes the "
        "preset's angle, 0 where the preset has none)",
    )
    foot_bodies: tuple[str, str] | None = Field(
        None, description="the two foot bodies, in model order (resolved); feet_only keeps their geoms colliding"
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

    timestep: PositiveFloat | None = Field(None, description="physics timestep, s (resolved from the MJCF)")
    decimation: PositiveInt | None = Field(None, description="physics substeps per policy step (resolved)")
    kp: BranchGains | None = Field(None, description="position gains per joint group, N m/rad (resolved)")
    kd: BranchGains | None = Field(None, description="damping per joint group, N m s/rad (resolved)")
    action_scale: float | None = Field(None, gt=0.0, description="rad per unit action, residual on nominal (resolved)")
    action_clip: PositiveFloat = Field(10.0, description="actions are clipped to [-clip, clip] before scaling")


class SupportSpec(Frozen):
    """A spring-damper that holds the pelvis up and upright; each level sets its strength."""

    height_stiffness: NonNegFloat = Field(2000.0, description="N/m at strength 1 (scaled by robot mass / 50 kg)")
    height_damping: NonNegFloat = Field(200.0, description="N s/m at strength 1 (scaled likewise)")
    upright_stiffness: NonNegFloat = Field(400.0, description="N m/rad at strength 1 (scaled likewise)")
    upright_damping: NonNegFloat = Field(40.0, description="N m s/rad at strength 1 (scaled likewise)")
    reference_mass: PositiveFloat = Field(
        50.0,
        description="kg: the gains above are for a robot of this mass and scale with mass / it",
    )


# --------------------------------------------------------------------------- curriculum


class TargetSampling(Frozen):
    radius: Range = Field((0.18, 0.28), description="distance from the shoulder, m")
    height: Range = Field((-0.15, 0.15), description="height relative to the shoulder, m")
    mode: Literal["relative", "mixed", "absolute"] = "relative"
    workspace_radius: PositiveFloat = Field(0.40, description="targets are kept inside this ball around the shoulder, m")
    min_distance: NonNegFloat = Field(0.12, description="a new target lies at least this far from the end-effector, m")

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
    orientation_threshold: PositiveFloat | None = Field(None, description="rad; None: orientation not checked")
    orientation_cone: NonNegFloat | None = Field(
        None, description="half-angle (rad) of the commanded palm direction around palm-down; None: fixed"
    )
    gripper: bool = Field(False, description="gripper phase (S6u's schedule; the 23-DoF G1 has no fingers)")
    payload_kg: NonNegFloat = 0.0
    support: UnitFloat = Field(1.0, description="strength of the pelvis support, 0 (none) to 1")
    success_rate: UnitFloat | None = Field(0.30, description="validated reach rate to advance; None: terminal level")
    min_reaches: int = Field(50, ge=0, description="reaches at this level before it may advance")
    min_steps: int = Field(2000, ge=0, description="env steps (summed over envs) at this level before it may advance")
    advance_by: Literal["reach_rate", "fall_rate"] = Field(
        "reach_rate",
        description="what advances the level: reach_rate (success_rate and min_reaches), or "
        "fall_rate (max_fall_rate over curriculum.fall_window; a locomotion parent's support "
        "fade, whose arm does not reach); success_rate None keeps a level terminal either way",
    )
    max_fall_rate: NonNegFloat = Field(
        1.0,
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
        description="policy steps a target stays before it times out; a later reach is position-only",
    )


class CurriculumSpec(Frozen):
    schedule: Literal["paper_table1", "paper_s6u_40", "custom"] = Field(
        "paper_table1", description="named preset; custom: levels given in full"
    )
    levels: tuple[CurriculumLevel, ...] | None = Field(None, description="resolved from the schedule when None")
    start_level: int = Field(0, ge=0)
    window: PositiveInt = Field(200, description="recent targets the reach rate is measured over")
    fall_window: PositiveInt = Field(
        20_000,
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
        0, ge=0, description="outputs the actor emits that never reach the robot (S6u's 7 finger outputs)"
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
    hidden: tuple[PositiveInt, ...] = (256, 256)
    activation: Literal["elu", "tanh", "relu"] = "elu"


class LogStdSpec(Frozen):
    mode: Literal["learned", "scheduled"] = Field(
        "scheduled", description="scheduled: overwritten each iteration, linear from init to final (the paper)"
    )
    init: float = Field(0.5, gt=0.0, description="action std at the start (std, not log)")
    final: float = Field(0.15, gt=0.0, description="action std at the end of a scheduled run")


class ActorSpec(Frozen):
    network: NetworkSpec = NetworkSpec()
    std: LogStdSpec = LogStdSpec()


class CriticSpec(Frozen):
    topology: Literal["unified", "per_branch"] = Field(
        "per_branch", description="unified: one critic on the concatenated observations; per_branch: one per branch"
    )
    reward_routing: Literal["by_branch", "summed"] = Field(
        "by_branch",
        description="by_branch: each critic learns the sum of the rewards of the branches it covers "
        "(a unified critic: all; a branch critic: its own); summed: every critic learns the total",
    )
    network: NetworkSpec = NetworkSpec()


class OptimizerSpec(Frozen):
    name: Literal["adamw", "adam"] = "adamw"
    split: Literal["shared", "per_branch"] = Field(
        "per_branch", description="shared: one optimiser over all parameters; per_branch: one per branch"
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
    max_grad_norm: PositiveFloat | None = Field(0.5, description="None: no gradient clipping")
    epochs: PositiveInt = 5
    minibatch_size: PositiveInt = 4096
    vf_coef: NonNegFloat = 0.5
    ent_coef: float = 0.01
    ratio: Literal["joint", "per_branch"] = Field(
        "per_branch", description="joint: one ratio from the summed log-probs; per_branch: one ratio and clip per actor"
    )
    advantage_normalization: Literal["per_rollout", "per_minibatch", "none"] = "per_rollout"
    reward_clamp: Range | None = Field(None, description="[low, high] applied to each critic's reward; None: none")
    timeouts: Literal["terminal", "bootstrap"] = Field(
        "terminal", description="terminal: a timeout ends the return (the paper); bootstrap: V(s_T) is added"
    )
    target_kl: PositiveFloat | None = None

    @field_validator("reward_clamp")
    @classmethod
    def _clamp(cls, r: Range | None) -> Range | None:
        return None if r is None else _ordered(r)


class BudgetSpec(Frozen):
    n_envs: PositiveInt = 2048
    iterations: PositiveInt = 20000
    rollout_steps: PositiveInt = 24
    episode_length_s: PositiveFloat = 20.0
    checkpoint_every: PositiveInt = Field(50, description="iterations between checkpoints")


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


# --------------------------------------------------------------------------- evaluation


class EvalProtocol(Frozen):
    """The standardized benchmark of the paper's Sec. IV-A; every number is a field."""

    target_radius: Range = (0.18, 0.40)
    target_height: Range = (-0.15, 0.15)
    min_target_distance: NonNegFloat = 0.12
    pos_threshold: PositiveFloat = 0.06
    displacement_threshold: NonNegFloat = 0.10
    timeout_steps: PositiveInt = 150
    n_envs: PositiveInt = 1
    deterministic: bool = True
    seed: int = 42
    steps_per_mode: PositiveInt = 3000
    modes: tuple[Literal["standing", "walking"], ...] = ("standing", "walking")
    walking_command: CommandRanges = CommandRanges(vx=(0.0, 0.6), vy=(-0.07, 0.07), vyaw=(-0.13, 0.13))
    support: UnitFloat = Field(0.0, description="pelvis support during evaluation; 0: unsupported")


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
    seed: int | None = Field(None, ge=0, description="None: unseeded (as the paper's runs); cannot launch")


# --------------------------------------------------------------------------- resolved-only fields


class BranchDims(Frozen):
    joints: tuple[str, ...]
    obs_terms: dict[str, int] = Field(description="observation term -> size, in order")
    obs: int
    action: int = Field(description="actor outputs, unapplied extras included")
    action_applied: int
    actor_params: int
    critic_params: int = Field(description="this branch's critic; 0 under a unified critic")


class ContactSummary(Frozen):
    """What ``robot.contacts`` makes of the MJCF's geoms (``ablate.spec.contacts``)."""

    colliding_bodies: tuple[str, ...] = Field(description="robot bodies with a geom that can touch something")
    contact_geoms: int = Field(description="robot geoms that can touch something")
    self_collision: bool = Field(description="whether two robot geoms can touch each other")


class Derived(Frozen):
    """What resolution computes; never written by a user."""

    loco: BranchDims
    arm: BranchDims
    unified_critic_obs: int
    unified_critic_params: int = Field(description="0 under per-branch critics")
    n_critics: int
    policy_dt: float
    episode_steps: int
    total_env_steps: int
    contacts: ContactSummary


class RunConfig(RunSpec):
    """A resolved run spec: every ``None`` documented as resolved is filled, plus ``derived``."""

    derived: Derived
