"""The compiled task model: what MjSpec editing adds, and what the support holds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.model import EE_SITE, TARGET_BODY, build_model
from tests.sim.configs import custom_levels, make_config


def test_position_actuators_replace_the_motors(robot: str) -> None:
    config = make_config(robot)
    sim = build_model(config)
    m = sim.model
    controlled = sim.joints["loco"] + sim.joints["arm"] + sim.joints["held"]
    assert m.nu == len(controlled)
    assert sorted(controlled) == sorted(
        m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
    )
    assert config.control.kp is not None and config.control.kd is not None
    for group in ("loco", "arm", "held"):
        kp, kd = getattr(config.control.kp, group), getattr(config.control.kd, group)
        for a in sim.actuators[group]:
            assert m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE
            assert m.actuator_gainprm[a, 0] == kp
            assert m.actuator_biasprm[a, 1] == -kp and m.actuator_biasprm[a, 2] == -kd
    assert m.opt.timestep == config.control.timestep
    assert m.site(EE_SITE).bodyid[0] == m.body(config.robot.end_effector_body).id
    assert m.body(TARGET_BODY).mocapid[0] >= 0
    assert any(m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE for g in range(m.ngeom))


def test_nominal_state_stands_on_the_floor(robot: str) -> None:
    sim = build_model(make_config(robot))
    data = mujoco.MjData(sim.model)
    data.qpos[:] = sim.init_qpos
    mujoco.mj_forward(sim.model, data)
    # the feet touch z = 0 (within the contact margin), nothing is below it
    assert abs(sim.standing_height - sim.nominal_height) < 0.05
    for f in sim.foot_bodies:
        assert data.xpos[f, 2] < 0.15


def _hold_still(
    robot: str,
    support: float,
    seconds: float = 5.0,
    contacts: str | None = None,
    mjcf: str | None = None,
) -> tuple[int, float]:
    overrides: dict[str, object] = {
        "curriculum.schedule": "custom",
        "curriculum.levels": custom_levels(support=support),
        "budget.episode_length_s": seconds + 1.0,
    }
    if contacts is not None:
        overrides["robot.contacts"] = contacts
    if mjcf is not None:
        overrides["robot.mjcf"] = mjcf
    config = make_config(robot, **overrides)
    env = LocoManipBatchEnv(config, seed=0, n_envs=2, n_threads=1)
    env.reset()
    zero = np.zeros((2, env.n_actions))
    min_height = np.inf
    for _ in range(int(seconds / env.dt)):
        env.step(zero)
        min_height = min(min_height, float(env.b.qpos[:, env.free_qadr + 2].min()))
    return env.counters["falls"], min_height


@pytest.mark.slow
def test_support_holds_the_robot_up_and_its_absence_lets_it_fall(robot: str) -> None:
    falls, min_height = _hold_still(robot, support=1.0)
    assert falls == 0
    nominal = build_model(make_config(robot)).nominal_height
    # held, not only "not fallen": well above the fall height (0.6 of nominal)
    assert min_height > 0.8 * nominal
    falls, _ = _hold_still(robot, support=0.0)
    assert falls >= 2  # both envs fall, under plain PD at the nominal pose
