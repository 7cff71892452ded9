"""The physics fields (``control.timestep``, ``.solver``, ``.iterations``, ``.ls_iterations``,
``.cone``, ``robot.armature``): what compiles, what the record and the diff say, and what the
G1's defaults keep (it stands at the locomotion parent's gains, nothing diverges)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from ablate.errors import UserError
from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.model import build_model
from ablate.spec.diff import diff_records
from ablate.spec.record import make_record
from ablate.spec.resolve import read_mjcf
from ablate.spec.robots import BUNDLED_G1, CONES, SOLVERS
from tests.sim.configs import make_config


def test_the_compiled_model_has_the_records_physics(robot: str) -> None:
    config = make_config(robot)
    sim = build_model(config)
    m, control = sim.model, config.control
    assert m.opt.timestep == control.timestep
    assert SOLVERS[int(m.opt.solver)] == control.solver
    assert m.opt.iterations == control.iterations
    assert m.opt.ls_iterations == control.ls_iterations
    assert CONES[int(m.opt.cone)] == control.cone
    armature = config.robot.armature
    assert armature is not None and set(armature) == {
        j for g in ("loco", "arm", "held") for j in sim.joints[g]
    }
    for name, value in armature.items():
        assert m.dof_armature[m.joint(name).dofadr[0]] == value


def test_the_humanoid_keeps_its_mjcfs_own_physics() -> None:
    config = make_config("humanoid")
    assert config.robot.mjcf is not None
    mjcf = read_mjcf(Path(config.robot.mjcf))
    c = config.control
    assert (
        (c.timestep, c.solver, c.iterations, c.ls_iterations, c.cone)
        == (
            mjcf.timestep,
            mjcf.solver,
            mjcf.iterations,
            mjcf.ls_iterations,
            mjcf.cone,
        )
        == (0.003, "pgs", 50, 50, "pyramidal")
    )
    assert config.robot.armature == {k: mjcf.armature[k] for k in config.robot.armature or {}}


def test_the_g1_preset_runs_50_hz_as_4_substeps_of_5_ms() -> None:
    config = make_config("unitree_g1_23dof", **{"robot.mjcf": str(BUNDLED_G1)})
    c = config.control
    assert (c.timestep, c.decimation, c.solver, c.iterations, c.ls_iterations, c.cone) == (
        0.005,
        4,
        "newton",
        10,
        20,
        "pyramidal",
    )
    assert config.derived.policy_dt == pytest.approx(0.02)
    armature = config.robot.armature or {}
    assert armature["left_ankle_roll_joint"] > 0.0 and armature["right_wrist_roll_joint"] > 0.0


def test_the_diff_names_changed_physics() -> None:
    base = make_record(make_config("humanoid"))
    for path, value in (
        ("control.iterations", 10),
        ("control.solver", "newton"),
        ("control.cone", "elliptic"),
        ("robot.armature", {"right_knee": 0.05}),
    ):
        changed = make_record(make_config("humanoid", **{path: value}))
        paths = [d.path for d in diff_records(base, changed).differences]
        assert paths and all(p.startswith(path) for p in paths), (path, paths)


@pytest.mark.parametrize(
    ("armature", "message"),
    [({"nope": 0.1}, "not a controlled or held joint"), ({"right_knee": -1.0}, ">= 0")],
)
def test_a_bad_armature_is_one_clear_error(armature: dict, message: str) -> None:
    with pytest.raises(UserError, match=message) as exc:
        make_config("humanoid", **{"robot.armature": armature})
    assert exc.value.field is not None and exc.value.field.startswith("robot.armature.")


def test_a_record_without_physics_fields_is_refused_not_guessed() -> None:
    config = make_config("humanoid")
    old = config.model_copy(
        update={"control": config.control.model_copy(update={"iterations": None})}
    )
    with pytest.raises(UserError, match=r"control\.solver: .*plan it again"):
        build_model(old)


@pytest.mark.slow
def test_the_g1_stands_unsupported_at_the_parents_gains_under_its_defaults() -> None:
    # sweeps/parents/loco_g1.yaml: kp.loco 300, arm zeroed, support 0; the protocol's standing
    # mode with zero actions. Without the armature, 5 ms falls ~38 times in these 3,000 steps.
    config = make_config(
        "unitree_g1_23dof",
        **{
            "robot.mjcf": str(BUNDLED_G1),
            "control.kp": {"loco": 300.0, "arm": 40.0, "held": 40.0},
            "actions.arm.zeroed": True,
        },
    )
    env = LocoManipBatchEnv(config, seed=config.evaluation.seed, protocol_mode="standing", n_envs=1)
    env.reset()
    env.reset_counters()
    zero = np.zeros((1, env.n_actions))
    for _ in range(config.evaluation.steps_per_mode):
        env.step(zero)
    assert env.counters["falls"] <= 1 and env.counters["diverged"] == 0


def test_random_actions_do_not_diverge_under_the_g1_defaults() -> None:
    config = make_config("unitree_g1_23dof", **{"robot.mjcf": str(BUNDLED_G1)})
    env = LocoManipBatchEnv(config, seed=0, n_envs=8, n_threads=1)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(250):
        env.step(rng.uniform(-1.0, 1.0, (8, env.n_actions)))
        assert np.isfinite(env.batch.state).all()
    assert env.counters["diverged"] == 0
    assert env.sim.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


# each physics field, changed, with what it needs to act (ls_iterations: a line-search solver)
PHYSICS_CHANGES: dict[str, tuple[Any, dict[str, Any]]] = {
    "control.timestep": (0.002, {}),
    "control.solver": ("newton", {}),
    "control.iterations": (3, {}),
    "control.ls_iterations": (1, {"control.solver": "newton"}),
    "control.cone": ("elliptic", {}),
    "robot.armature": ({"right_knee": 0.05}, {}),
}


def test_the_changes_cover_every_physics_field() -> None:
    from ablate.spec.schema import ControlSpec

    physics = {"timestep", "solver", "iterations", "ls_iterations", "cone"}
    assert physics <= set(ControlSpec.model_fields)
    assert {p for p in PHYSICS_CHANGES if p.startswith("control.")} == {
        f"control.{n}" for n in physics
    }


@pytest.mark.parametrize("path", PHYSICS_CHANGES)
def test_each_physics_field_changes_the_rollout(path: str) -> None:
    from tests.sim.test_task_fields import _rollout

    value, context = PHYSICS_CHANGES[path]
    assert _rollout({**context, path: value}) != _rollout(context), f"{path} does not reach the sim"


def test_sensors_are_off_and_that_changes_no_state(robot: str) -> None:
    # the task reads no MuJoCo sensor; disabling them (the G1's IMUs) must leave every state as is
    sim = build_model(make_config(robot))
    off = sim.model
    assert off.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR
    on = build_model(make_config(robot)).model
    on.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    states = []
    for m in (off, on):
        d = mujoco.MjData(m)
        d.qpos[:] = sim.init_qpos
        rng = np.random.default_rng(0)
        for _ in range(200):
            d.ctrl[:] = rng.uniform(-0.3, 0.3, m.nu)
            mujoco.mj_step(m, d)
        states.append(d.qpos.tobytes() + d.qvel.tobytes())
    assert states[0] == states[1]
