"""Per-joint PD gains (``control.kp_joints``, ``control.kd_joints``): what the record resolves,
what the compiled actuators get, and the one line a wrong joint name gets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ablate.errors import UserError
from ablate.sim.model import build_model
from ablate.spec.record import make_record
from ablate.spec.robots import BUNDLED_G1
from tests import helpers
from tests.helpers import REPO
from tests.sim.configs import make_config

G1 = {"robot.mjcf": str(BUNDLED_G1)}


def _actuator_gains(sim, name: str) -> tuple[float, float]:
    """(kp, kd) of a joint's position actuator: MuJoCo's gainprm[0] and -biasprm[2]."""
    act = sim.model.actuator(f"pd_{name}")
    return float(act.gainprm[0]), float(-act.biasprm[2])


def test_every_joint_resolves_to_its_groups_gain_by_default(robot: str) -> None:
    config = make_config(robot)
    c, r = config.control, config.robot
    assert c.kp is not None and c.kd is not None
    assert c.kp_joints is not None and c.kd_joints is not None
    for group in ("loco", "arm", "held"):
        for name in getattr(r, f"{group}_joints"):
            assert c.kp_joints[name] == getattr(c.kp, group)
            assert c.kd_joints[name] == getattr(c.kd, group)
    joints = {j for g in ("loco", "arm", "held") for j in getattr(r, f"{g}_joints")}
    assert set(c.kp_joints) == set(c.kd_joints) == joints


def test_an_override_reaches_only_that_joints_actuator() -> None:
    base = make_config("unitree_g1_23dof", **G1)
    soft = make_config(
        "unitree_g1_23dof",
        **G1,
        **{
            "control.kp_joints": {"left_ankle_pitch_joint": 40.0},
            "control.kd_joints": {"left_knee_joint": 4.0},
        },
    )
    a, b = build_model(base), build_model(soft)
    assert _actuator_gains(b, "left_ankle_pitch_joint") == (40.0, base.control.kd.loco)  # type: ignore[union-attr]
    assert _actuator_gains(b, "left_knee_joint") == (base.control.kp.loco, 4.0)  # type: ignore[union-attr]
    changed = [
        name
        for name in (soft.control.kp_joints or {})
        if _actuator_gains(a, name) != _actuator_gains(b, name)
    ]
    assert sorted(changed) == ["left_ankle_pitch_joint", "left_knee_joint"]
    assert not np.array_equal(a.model.actuator_gainprm, b.model.actuator_gainprm)
    # a new field changes the record, and the group gain still sets every joint not given
    assert make_record(base).config_hash != make_record(soft).config_hash
    assert soft.control.kp_joints["right_ankle_pitch_joint"] == base.control.kp.loco  # type: ignore[index,union-attr]


def test_a_group_gain_sets_the_joints_it_covers() -> None:
    config = make_config("humanoid", **{"control.kp": {"loco": 250.0, "arm": 40.0, "held": 30.0}})
    sim = build_model(config)
    assert _actuator_gains(sim, "right_knee")[0] == 250.0
    assert _actuator_gains(sim, "left_elbow")[0] == 30.0


@pytest.mark.parametrize("field", ["kp_joints", "kd_joints"])
def test_an_unknown_joint_names_the_field_and_the_allowed_joints(field: str) -> None:
    with pytest.raises(UserError) as err:
        make_config("humanoid", **{f"control.{field}": {"right_ankle": 40.0}})
    assert err.value.field == f"control.{field}.right_ankle"
    assert "'right_ankle' is not a controlled or held joint" in err.value.message
    assert "right_knee" in err.value.message  # the allowed names are listed


@pytest.mark.slow
def test_an_unknown_joint_is_one_line_exit_2_from_the_cli(tmp_path: Path) -> None:
    spec = tmp_path / "run.yaml"
    spec.write_text("seed: 1\nrobot: {name: humanoid}\ncontrol: {kp_joints: {right_ankle: 40.0}}\n")
    result = helpers.ablate("show", str(spec), cwd=REPO)
    assert result.returncode == 2 and "Traceback" not in result.stderr and result.stdout == ""
    assert result.stderr.count("\n") == 1
    assert "control.kp_joints.right_ankle" in result.stderr and "allowed:" in result.stderr


def test_a_non_positive_gain_is_refused() -> None:
    with pytest.raises(Exception, match="greater than 0"):
        make_config("humanoid", **{"control.kd_joints": {"right_knee": 0.0}})


def test_a_hip_joint_that_is_not_a_loco_joint_is_refused() -> None:
    with pytest.raises(UserError) as err:
        make_config("humanoid", **{"robot.hip_joints": ["right_hip_x", "right_elbow"]})
    assert err.value.field == "robot.hip_joints[1]"
    assert "'right_elbow' is not a loco joint; allowed:" in err.value.message
