"""Resolution of both robots: dims from the MJCF, curricula expanded, parameter counts by formula."""

from __future__ import annotations

from pathlib import Path

import pytest

from ablate.errors import UserError
from ablate.spec import curricula
from ablate.spec.resolve import mlp_params, resolve
from ablate.spec.schema import RunConfig, RunSpec


def spec(**data: object) -> RunSpec:
    return RunSpec.model_validate(data)


def test_humanoid_default_resolves_every_none() -> None:
    c = resolve(RunSpec())
    r = c.robot
    assert r.mjcf and Path(r.mjcf).is_absolute() and r.mjcf.endswith("humanoid.xml")
    assert r.mjcf_sha256 and len(r.mjcf_sha256) == 64
    assert len(r.loco_joints or ()) == 11 and r.arm_joints == (
        "right_shoulder1",
        "right_shoulder2",
        "right_elbow",
    )
    assert r.held_joints == ("left_shoulder1", "left_shoulder2", "left_elbow")
    assert c.control.timestep == 0.003 and c.control.decimation == 5 and c.control.kp is not None
    assert c.curriculum.levels is not None and len(c.curriculum.levels) == 13
    assert c.derived.policy_dt == pytest.approx(0.015)
    # everything the schema documents as resolved is filled
    dumped = c.model_dump()
    for section in ("robot", "control"):
        assert all(v is not None for v in dumped[section].values()), section


def test_g1_dims_match_the_paper(g1_env: Path) -> None:
    c = resolve(spec(robot={"name": "unitree_g1_23dof"}))
    d = c.derived
    assert d.loco.action == 12 and d.loco.action_applied == 12
    assert d.arm.action == 5 and d.arm.action_applied == 5
    assert len(c.robot.held_joints or ()) == 6 and "waist_yaw_joint" in (c.robot.held_joints or ())
    # the preset's 5 ms x 4 (50 Hz), not the MJCF's 2 ms (docs/task.md, "Physics")
    assert c.control.timestep == 0.005 and c.control.decimation == 4
    # the G1's loco obs: 3+3+3+3+2 + 12 pos + 12 vel + 12 last action
    assert d.loco.obs == 14 + 36
    assert d.arm.obs_terms["loco_joint_pos"] == 12 and d.arm.obs_terms["last_action"] == 5


def test_g1_unapplied_extras_make_arm_action_12(g1_env: Path) -> None:
    c = resolve(spec(robot={"name": "unitree_g1_23dof"}, actions={"arm": {"extra_unapplied": 7}}))
    assert c.derived.arm.action == 12 and c.derived.arm.action_applied == 5
    assert c.derived.arm.obs_terms["last_action"] == 12


def test_parameter_counts_by_formula() -> None:
    assert mlp_params(3, (4,), 2) == (3 + 1) * 4 + (4 + 1) * 2
    per = resolve(spec(critic={"topology": "per_branch"}))
    uni = resolve(spec(critic={"topology": "unified"}))
    hidden = (256, 256)
    for c in (per, uni):
        for b in (c.derived.loco, c.derived.arm):
            assert b.actor_params == mlp_params(b.obs, hidden, b.action)  # scheduled std: no params
    assert per.derived.n_critics == 2 and per.derived.unified_critic_params == 0
    assert per.derived.loco.critic_params == mlp_params(per.derived.loco.obs, hidden, 1)
    assert uni.derived.n_critics == 1 and uni.derived.loco.critic_params == 0
    assert uni.derived.unified_critic_obs == uni.derived.loco.obs + uni.derived.arm.obs
    assert uni.derived.unified_critic_params == mlp_params(
        uni.derived.unified_critic_obs, hidden, 1
    )
    learned = resolve(spec(actor={"std": {"mode": "learned"}}))
    assert learned.derived.arm.actor_params == per.derived.arm.actor_params + per.derived.arm.action


def test_resolution_is_idempotent() -> None:
    c = resolve(spec(seed=3))
    again = resolve(RunSpec.model_validate(c.model_dump(exclude={"derived"})))
    assert again == c
    assert isinstance(again, RunConfig)


def test_paper_table1_is_the_13_levels_of_notes() -> None:
    levels = curricula.paper_table1()
    assert len(levels) == 13
    assert [lv.pos_threshold for lv in levels[:5]] == [0.12, 0.10, 0.08, 0.07, 0.06]
    assert [lv.success_rate for lv in levels[:5]] == [0.30, 0.32, 0.34, 0.36, 0.38]
    assert all(lv.commands.vx == (0.0, 0.0) for lv in levels[:5])
    assert [lv.commands.vx[1] for lv in levels[5:]] == [0.2, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6]
    assert [lv.orientation_threshold for lv in levels[7:]] == [2.5, 2.0, 1.8, 1.5, 1.2, 1.0]
    assert [lv.orientation_cone for lv in levels[9:]] == [0.35, 0.7, 1.05, 1.4]
    assert [lv.pos_threshold for lv in levels[9:]] == [0.05, 0.05, 0.04, 0.04]
    assert [lv.support for lv in levels[:5]] == [1.0] * 5 and all(
        lv.support == 0 for lv in levels[7:]
    )
    assert levels[12].success_rate is None and all(lv.success_rate for lv in levels[:12])
    assert levels[12].target.radius == (0.18, 0.40)


def test_paper_s6u_40_matches_the_paper_text() -> None:
    levels = curricula.paper_s6u_40()
    assert len(levels) == 40
    ten = levels[10]  # where S6u stopped
    assert ten.commands.vx == (0.0, 0.0) and ten.target.radius == (0.18, 0.28)
    assert ten.pos_threshold == 0.05 and ten.use_orientation and ten.orientation_threshold == 1.5
    assert all(lv.orientation_cone is None for lv in levels)  # never variable orientation
    for boundary in (0, 10, 20, 30):  # velocity reset to zero at each phase boundary, re-ramped
        assert levels[boundary].commands.vx == (0.0, 0.0)
        assert levels[boundary + 9].commands.vx[1] > levels[boundary + 1].commands.vx[1] > 0
    assert not any(lv.gripper for lv in levels[:20]) and all(lv.gripper for lv in levels[20:])
    assert all(lv.payload_kg == 0 for lv in levels[:30]) and all(
        lv.payload_kg > 0 for lv in levels[30:]
    )
    assert levels[39].success_rate is None


@pytest.mark.parametrize(
    ("data", "field", "needle"),
    [
        (
            {"robot": {"arm_joints": ["right_shoulder1", "no_such_joint"]}},
            "robot.arm_joints[1]",
            "not a hinge joint",
        ),
        (
            {"robot": {"loco_joints": ["abdomen_z", "right_elbow"]}},
            "robot.arm_joints[2]",
            "already in",
        ),
        ({"robot": {"held_joints": ["left_elbow"]}}, "robot.held_joints", "in no group"),
        ({"robot": {"end_effector_body": "hand"}}, "robot.end_effector_body", "not a body"),
        ({"robot": {"mjcf": "/nonexistent/model.xml"}}, "robot.mjcf", "does not exist"),
        ({"robot": {"mjcf_sha256": "0" * 64}}, "robot.mjcf_sha256", "changed"),
        (
            {"rewards": {"loco": {"vx": 1.0, "speed": 2.0}}},
            "rewards.loco.speed",
            "unknown loco reward term",
        ),
        (
            {"observations": {"loco": ["base_lin_vel", "lidar"]}},
            "observations.loco[1]",
            "unknown observation term",
        ),
        ({"curriculum": {"schedule": "custom"}}, "curriculum.levels", "custom"),
        ({"curriculum": {"start_level": 13}}, "curriculum.start_level", "0 to 12"),
        ({"ppo": {"minibatch_size": 10**6}}, "ppo.minibatch_size", "exceeds the rollout batch"),
        (
            {"robot": {"nominal_qpos": {"right_knee": 0.1, "right_wrist": 0.2}}},
            "robot.nominal_qpos.right_wrist",
            "not a controlled or held joint",
        ),
    ],
)
def test_resolution_refuses_names_that_do_not_exist(data: dict, field: str, needle: str) -> None:
    with pytest.raises(UserError) as exc:
        resolve(RunSpec.model_validate(data))
    assert exc.value.field == field
    assert needle in str(exc.value) and "\n" not in str(exc.value)


def test_the_schema_refuses_a_non_finite_number_before_resolution() -> None:
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="finite number"):
        RunSpec.model_validate({"robot": {"nominal_qpos": {"right_knee": float("nan")}}})


def test_g1_without_a_model_path_uses_the_bundled_mesh_free_model(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import hashlib

    from ablate.spec.robots import BUNDLED_G1

    monkeypatch.delenv("ABLATE_G1_MJCF", raising=False)
    robot = resolve(spec(robot={"name": "unitree_g1_23dof"})).robot
    assert robot.mjcf == str(BUNDLED_G1)
    assert robot.mjcf_sha256 == hashlib.sha256(BUNDLED_G1.read_bytes()).hexdigest()


def test_g1_without_any_model_is_refused(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from ablate.spec import robots

    monkeypatch.delenv("ABLATE_G1_MJCF", raising=False)
    monkeypatch.setattr(robots, "BUNDLED_G1", tmp_path / "absent.xml")
    with pytest.raises(UserError, match=r"robot\.mjcf: .*ABLATE_G1_MJCF"):
        resolve(spec(robot={"name": "unitree_g1_23dof"}))


def test_g1_unknown_joint_lists_the_real_ones(g1_env: Path) -> None:
    with pytest.raises(
        UserError,
        match=r"robot\.arm_joints\[0\]: 'right_wrist_pitch_joint' .* allowed: .*right_wrist_roll_joint",
    ):
        resolve(spec(robot={"name": "unitree_g1_23dof", "arm_joints": ["right_wrist_pitch_joint"]}))


def test_not_an_mjcf_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "model.xml"
    bad.write_text(
        "<mujoco><worldbody><body><joint name='j' type='bogus'/></body></worldbody></mujoco>"
    )
    with pytest.raises(UserError, match="not a valid MJCF"):
        resolve(spec(robot={"mjcf": str(bad)}))


def test_nominal_pose_lists_every_controlled_and_held_joint() -> None:
    c = resolve(RunSpec())
    r = c.robot
    joints = (*(r.loco_joints or ()), *(r.arm_joints or ()), *(r.held_joints or ()))
    assert r.nominal_qpos == dict.fromkeys(joints, 0.0)  # the humanoid's preset pose is all zero
    bent = resolve(spec(robot={"nominal_qpos": {"right_knee": -0.3}})).robot.nominal_qpos
    assert bent is not None and bent["right_knee"] == -0.3 and bent["left_knee"] == 0.0
    assert list(bent) == list(joints)


def test_g1_nominal_pose_comes_from_the_preset_and_a_given_angle_wins(g1_env: Path) -> None:
    from ablate.spec.robots import G1_23DOF

    c = resolve(spec(robot={"name": "unitree_g1_23dof"}))
    pose = c.robot.nominal_qpos
    assert pose is not None and len(pose) == 12 + 5 + 6
    assert pose["left_knee_joint"] == G1_23DOF.nominal_qpos["left_knee_joint"] == 0.3
    assert pose["waist_yaw_joint"] == 0.0
    given = resolve(
        spec(robot={"name": "unitree_g1_23dof", "nominal_qpos": {"left_knee_joint": 0.5}})
    )
    assert given.robot.nominal_qpos is not None
    assert given.robot.nominal_qpos["left_knee_joint"] == 0.5
    assert given.robot.nominal_qpos["right_knee_joint"] == 0.3
    # a resolved record re-resolves to itself
    assert resolve(RunSpec.model_validate(c.model_dump(exclude={"derived"}))) == c


def test_task_constants_and_level_reach_limits_are_record_fields() -> None:
    c = resolve(RunSpec())
    assert c.task.fall_height_fraction == 0.6 and c.task.integrator == "implicitfast"
    assert c.task.reward_kernels.velocity_sigma == 0.25
    levels = c.curriculum.levels or ()
    # the levels' defaults are the evaluation protocol's, so training and evaluation agree
    assert {lv.displacement_threshold for lv in levels} == {c.evaluation.displacement_threshold}
    assert {lv.timeout_steps for lv in levels} == {c.evaluation.timeout_steps}
    with pytest.raises(ValueError, match="target_azimuth"):
        spec(task={"target_azimuth": [1.0, -1.0]})


def test_a_fine_tuned_branch_cannot_act_on_its_mean(tmp_path: Path) -> None:
    checkpoint = tmp_path / "parent.safetensors"
    checkpoint.write_bytes(b"weights")
    frozen = resolve(spec(transfer=[{"branch": "loco", "checkpoint": str(checkpoint)}]))
    assert frozen.transfer[0].frozen_actions == "sample"  # the default: today's behaviour
    mean = {"branch": "loco", "checkpoint": str(checkpoint), "frozen_actions": "mean"}
    assert resolve(spec(transfer=[mean])).transfer[0].frozen_actions == "mean"
    with pytest.raises(UserError) as err:
        resolve(spec(transfer=[{**mean, "frozen": False}]))
    assert err.value.field == "transfer[0].frozen_actions" and "fine-tuned" in str(err.value)
