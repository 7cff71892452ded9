"""Observation and reward terms: the catalogue and the implementations in step; values on hand-built states."""

from __future__ import annotations

import numpy as np
import pytest

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.frame import Frame, gather
from ablate.sim.observations import OBS_TERMS
from ablate.sim.reaching import TaskLevel
from ablate.sim.rewards import REWARDS
from ablate.sim.step import observe
from ablate.sim.terms import TermInputs
from ablate.spec.schema import CurriculumLevel, TaskSpec
from ablate.spec.terms import OBS_TERM_SIZES, REWARD_TERMS, BranchCounts
from tests.sim.configs import make_config

ALL_OBS = tuple(sorted(OBS_TERM_SIZES))


def test_catalogue_and_implementations_name_the_same_terms() -> None:
    assert set(OBS_TERMS) == set(OBS_TERM_SIZES)
    for branch in ("loco", "arm"):
        assert set(REWARDS[branch]) == set(REWARD_TERMS[branch])


def test_every_observation_term_has_its_catalogue_size(robot: str) -> None:
    config = make_config(
        robot,
        **{
            "observations.loco": list(ALL_OBS),
            "observations.arm": list(ALL_OBS),
            "actions.arm.extra_unapplied": 7,
        },
    )
    env = LocoManipBatchEnv(config, seed=0, n_envs=3, n_threads=1)
    obs = env.reset()
    obs, _, _, _ = env.step(np.zeros((3, env.n_actions)))
    # the env's own term inputs after a step
    frame = gather(env.sim, env.b, slice(None), env.free_qadr, env.free_dadr)
    frame_inputs = observe.term_inputs(env, frame, slice(None), np.zeros(3))
    for branch in ("loco", "arm"):
        dims = getattr(config.derived, branch)
        counts = BranchCounts(
            joints=len(dims.joints),
            action=dims.action,
            loco_joints=len(config.derived.loco.joints),
            arm_joints=len(config.derived.arm.joints),
        )
        for name in ALL_OBS:
            value = OBS_TERMS[name](frame_inputs, branch)
            assert value.shape == (3, OBS_TERM_SIZES[name](counts)), (branch, name)
            assert value.shape[1] == dims.obs_terms[name]
        assert obs[branch].shape == (3, dims.obs)
        assert obs[branch].dtype == np.float32
        assert env.observation_space[branch].shape == (dims.obs,)
    assert env.action_space.shape == (config.derived.loco.action + config.derived.arm.action,)
    assert config.derived.arm.action == config.derived.arm.action_applied + 7


def _inputs(m: int = 2, **changes: object) -> TermInputs:
    """A hand-built state: upright, standing still at nominal height, target 0.1 m from the hand."""
    rot = np.broadcast_to(np.eye(3), (m, 3, 3)).copy()
    frame = Frame(
        base_pos=np.tile([0.0, 0.0, 1.0], (m, 1)),
        base_rot=rot,
        lin_vel=np.zeros((m, 3)),
        ang_vel=np.zeros((m, 3)),
        gravity=np.tile([0.0, 0.0, -1.0], (m, 1)),
        joint_pos={"loco": np.zeros((m, 4)), "arm": np.zeros((m, 2))},
        joint_vel={"loco": np.zeros((m, 4)), "arm": np.zeros((m, 2))},
        ee_world=np.zeros((m, 3)),
        ee=np.tile([0.2, 0.0, 0.0], (m, 1)),
        shoulder_world=np.zeros((m, 3)),
        palm_dir=np.tile([0.0, 0.0, -1.0], (m, 1)),
        feet_world=np.tile([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0]], (m, 1, 1)),
        com_world=np.tile([0.0, 0.0, 0.9], (m, 1)),
        power=np.full(m, 10.0),
    )
    level = TaskLevel.from_level(CurriculumLevel(pos_threshold=0.06), TaskSpec(), 0.16)
    zeros = {"loco": np.zeros((m, 4)), "arm": np.zeros((m, 2))}
    fields: dict[str, object] = dict(
        frame=frame,
        level=level,
        commands=np.zeros((m, 3)),
        gait_phase=np.zeros(m),
        actions=dict(zeros),
        prev_actions=dict(zeros),
        prev2_actions=dict(zeros),
        target=np.tile([0.3, 0.0, 0.0], (m, 1)),
        palm_cmd=np.zeros((m, 3)),
        steps_since_spawn=np.zeros(m, dtype=np.int64),
        dist=np.full(m, 0.1),
        prev_dist=np.full(m, 0.1),
        foot_contact=np.ones((m, 2), dtype=bool),
        foot_speed=np.zeros((m, 2)),
        foot_lift=np.zeros((m, 2)),
        hip_index=np.array([1, 2]),
        contact_margin=TaskSpec().contact_margin,
        nominal_height=1.0,
        workspace_radius=0.4,
        kernels=TaskSpec().reward_kernels,
        standing_command=TaskSpec().standing_command,
        policy_dt=0.02,
    )
    fields.update(changes)
    return TermInputs(**fields)  # type: ignore[arg-type]


def test_tracking_terms_peak_at_perfect_tracking_and_fall_off() -> None:
    perfect = _inputs()
    loco = REWARDS["loco"]
    for name in (
        "vx",
        "vy",
        "vyaw",
        "height",
        "orientation",
        "gait",
        "com_stability",
        "leg_posture",
        "standing_still",
        "foot_stability",
        "alive",
    ):
        np.testing.assert_allclose(loco[name](perfect), 1.0, err_msg=name)
    for name in ("action_rate", "jerk"):
        np.testing.assert_allclose(loco[name](perfect), 0.0, err_msg=name)
    np.testing.assert_allclose(loco["energy"](perfect), 10.0)
    off = _inputs(commands=np.tile([0.5, 0.0, 0.0], (2, 1)))
    np.testing.assert_allclose(loco["vx"](off), np.exp(-0.25 / 0.25))
    assert (loco["standing_still"](off) == 0.0).all()  # walking command: no stand-still reward
    # walking with both feet down: half the feet are where the gait wants them
    np.testing.assert_allclose(loco["gait"](off), 0.5)


def test_action_rate_and_jerk_are_squared_differences() -> None:
    a = {"loco": np.ones((2, 4)), "arm": np.full((2, 2), 2.0)}
    prev = {"loco": np.zeros((2, 4)), "arm": np.ones((2, 2))}
    t = _inputs(actions=a, prev_actions=prev)
    np.testing.assert_allclose(REWARDS["loco"]["action_rate"](t), 4.0)
    np.testing.assert_allclose(REWARDS["arm"]["action_rate"](t), 2.0)
    np.testing.assert_allclose(REWARDS["loco"]["jerk"](t), 4.0)  # 1 - 0 + 0 per joint
    np.testing.assert_allclose(REWARDS["arm"]["jerk"](t), 0.0)  # 2 - 2 + 0


def test_reaching_is_a_smooth_sigmoid_of_distance_at_the_threshold() -> None:
    arm = REWARDS["arm"]
    dist = np.array([0.0, 0.06, 0.3])
    t = _inputs(m=3, dist=dist, prev_dist=dist)
    r = arm["reaching"](t)
    assert r[0] > 0.9 and r[2] < 1e-4
    np.testing.assert_allclose(r[1], 0.5)
    d = arm["distance"](t)
    assert d[0] == 1.0 and d[0] > d[1] > d[2] > 0.0


def test_palm_orient_only_with_orientation_and_gripper_is_zero() -> None:
    arm = REWARDS["arm"]
    off = _inputs(palm_cmd=np.tile([0.0, 0.0, -1.0], (2, 1)))
    assert (arm["palm_orient"](off) == 0.0).all()
    oriented = TaskLevel.from_level(
        CurriculumLevel(use_orientation=True, orientation_threshold=1.0), TaskSpec(), 0.22
    )
    on = _inputs(level=oriented, palm_cmd=np.tile([0.0, 0.0, -1.0], (2, 1)))
    np.testing.assert_allclose(arm["palm_orient"](on), 1.0)
    tilted = _inputs(level=oriented, palm_cmd=np.tile([1.0, 0.0, 0.0], (2, 1)))
    np.testing.assert_allclose(arm["palm_orient"](tilted), np.exp(-((np.pi / 2) ** 2) / 0.5))
    assert (arm["gripper"](on) == 0.0).all()


def test_workspace_violation_and_final_push() -> None:
    arm = REWARDS["arm"]
    outside = _inputs(frame=_inputs().frame)
    outside.frame.ee[:] = [0.5, 0.0, 0.0]
    assert (arm["workspace_violation"](outside) == 1.0).all()
    assert (arm["workspace_violation"](_inputs()) == 0.0).all()
    closing = _inputs(dist=np.array([0.05, 0.5]), prev_dist=np.array([0.06, 0.6]))
    push = arm["final_push"](closing)
    assert push[0] == 1.0 and push[1] == 0.0  # only near the target


@pytest.mark.parametrize("scale_by_dt", [False, True])
def test_env_rewards_are_the_weighted_sums_of_the_record_terms(
    robot: str, scale_by_dt: bool
) -> None:
    weights = {"vx": 2.0, "alive": 0.5, "energy": -0.001}
    config = make_config(
        robot,
        **{
            "rewards.loco": weights,
            "rewards.arm": {"reaching": 3.0, "distance": 1.0},
            "rewards.scale_by_dt": scale_by_dt,
        },
    )
    env = LocoManipBatchEnv(config, seed=1, n_envs=4, n_threads=1)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(5):
        _, rewards, _, _ = env.step(rng.uniform(-1, 1, (4, env.n_actions)))
    assert set(env.reward_terms) == {
        "loco/vx",
        "loco/alive",
        "loco/energy",
        "arm/reaching",
        "arm/distance",
    }
    scale = env.dt if scale_by_dt else 1.0
    np.testing.assert_allclose(env.reward_terms["loco/alive"], 0.5 * scale)
    loco = (
        env.reward_terms["loco/vx"]
        + env.reward_terms["loco/alive"]
        + env.reward_terms["loco/energy"]
    )
    arm = env.reward_terms["arm/reaching"] + env.reward_terms["arm/distance"]
    np.testing.assert_allclose(rewards[:, 0], loco, rtol=1e-6)
    np.testing.assert_allclose(rewards[:, 1], arm, rtol=1e-6)
    assert rewards.dtype == np.float32 and rewards.shape == (4, 2)


def test_base_motion_penalties_are_squared_base_frame_velocities() -> None:
    loco = REWARDS["loco"]
    still = _inputs()
    assert (loco["lin_vel_z"](still) == 0.0).all() and (loco["ang_vel_xy"](still) == 0.0).all()
    moving = _inputs(frame=_inputs().frame)
    moving.frame.lin_vel[:] = [[0.5, 0.2, -0.3], [0.0, 0.0, 2.0]]
    moving.frame.ang_vel[:] = [[0.1, -0.2, 5.0], [3.0, 0.0, 0.0]]
    # only the vertical velocity and the roll/pitch rates count; yaw and forward motion do not
    np.testing.assert_allclose(loco["lin_vel_z"](moving), [0.09, 4.0])
    np.testing.assert_allclose(loco["ang_vel_xy"](moving), [0.05, 9.0])


def test_joint_vel_step_is_the_joint_velocity_times_the_policy_dt() -> None:
    t = _inputs(policy_dt=0.025)
    t.frame.joint_vel["loco"][:] = [[4.0, -2.0, 0.0, 1.0], [0.0, 0.0, 0.0, -8.0]]
    np.testing.assert_allclose(
        OBS_TERMS["joint_vel_step"](t, "loco"), [[0.1, -0.05, 0.0, 0.025], [0.0, 0.0, 0.0, -0.2]]
    )
    assert OBS_TERMS["joint_vel_step"](t, "arm").shape == (2, 2)  # the branch's own joints


def test_swing_lift_ramps_the_swing_foot_up_to_the_contact_margin() -> None:
    walking = np.tile([0.5, 0.0, 0.0], (3, 1))
    # gait phase 0.25: sin > 0, the left foot (0) in stance, the right (1) in swing
    lift = np.array([[0.05, 0.0], [0.0, 0.015], [0.0, 0.2]])
    t = _inputs(
        m=3, commands=walking, gait_phase=np.full(3, 0.25), foot_lift=lift, contact_margin=0.03
    )
    # the stance foot's lift never counts; the swing foot's is lift / margin, capped at 1
    np.testing.assert_allclose(REWARDS["loco"]["swing_lift"](t), [0.0, 0.5, 1.0])
    swapped = _inputs(m=3, commands=walking, gait_phase=np.full(3, 0.75), foot_lift=lift)
    np.testing.assert_allclose(REWARDS["loco"]["swing_lift"](swapped), [1.0, 0.0, 0.0])
    standing = _inputs(m=3, gait_phase=np.full(3, 0.25), foot_lift=lift)
    assert (REWARDS["loco"]["swing_lift"](standing) == 0.0).all()


def test_swing_height_penalises_a_lifted_foot_off_the_swing_height() -> None:
    # foot 0 on the ground (in contact: never counted), foot 1 lifted 0, 0.08 and 0.2 m
    lift = np.array([[0.0, 0.0], [0.0, 0.08], [0.0, 0.2]])
    contact = np.array([[True, True], [True, False], [True, False]])
    t = _inputs(m=3, foot_lift=lift, foot_contact=contact)
    assert t.kernels.swing_height == 0.08
    np.testing.assert_allclose(REWARDS["loco"]["swing_height"](t), [0.0, 0.0, 0.12**2])
    # both feet up at 0.03 m: each 0.05 m below the swing height
    both = _inputs(m=1, foot_lift=np.full((1, 2), 0.03), foot_contact=np.zeros((1, 2), bool))
    np.testing.assert_allclose(REWARDS["loco"]["swing_height"](both), [2 * 0.05**2])
    higher = TaskSpec().reward_kernels.model_copy(update={"swing_height": 0.2})
    np.testing.assert_allclose(
        REWARDS["loco"]["swing_height"](
            _inputs(m=3, foot_lift=lift, foot_contact=contact, kernels=higher)
        ),
        [0.0, 0.12**2, 0.0],
    )


def test_hip_pos_sums_the_squared_hip_joints_only() -> None:
    q = np.array([[0.1, 0.2, -0.3, 0.5], [0.0, 0.0, 0.0, 0.7]])
    frame = _inputs().frame
    bent = Frame(**{**frame.__dict__, "joint_pos": {"loco": q, "arm": np.zeros((2, 2))}})
    t = _inputs(frame=bent, hip_index=np.array([1, 2]))
    np.testing.assert_allclose(REWARDS["loco"]["hip_pos"](t), [0.04 + 0.09, 0.0])
    other = _inputs(frame=bent, hip_index=np.array([3]))
    np.testing.assert_allclose(REWARDS["loco"]["hip_pos"](other), [0.25, 0.49])
    assert (REWARDS["loco"]["hip_pos"](_inputs(frame=bent, hip_index=np.array([], int))) == 0).all()


def test_foot_slip_is_the_squared_speed_of_the_feet_on_the_ground() -> None:
    speed = np.array([[0.5, 0.1], [2.0, 0.3]])
    contact = np.array([[True, True], [False, True]])
    t = _inputs(foot_speed=speed, foot_contact=contact)
    # a foot in the air may move: only the grounded ones count, and nothing saturates
    np.testing.assert_allclose(REWARDS["loco"]["foot_slip"](t), [0.25 + 0.01, 0.09])
    assert (REWARDS["loco"]["foot_slip"](_inputs()) == 0.0).all()


def test_the_env_finds_the_records_hip_joints_among_the_loco_joints(robot: str) -> None:
    config = make_config(robot)
    env = LocoManipBatchEnv(config, seed=0, n_envs=2, n_threads=1)
    loco = config.derived.loco.joints
    assert config.robot.hip_joints and len(config.robot.hip_joints) == 4
    assert [loco[i] for i in env.hip_index] == list(config.robot.hip_joints)
