"""Every task constant is a record field the sim reads: changing one changes the rollout."""

from __future__ import annotations

import hashlib
from typing import Any

import mujoco
import numpy as np
import pytest

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.model import build_model
from ablate.sim.step import forces
from ablate.spec.schema import RewardKernels, TaskSpec
from tests.sim.configs import custom_levels, make_config

# One changed value per field, chosen so that a 40-step random rollout on an unsupported,
# walking, oriented level shows it (a sector that excludes the default one, widths that
# move every kernel, a radius so large that final_push always applies).
TASK_CHANGES: dict[str, Any] = {
    "task.fall_height_fraction": 1.0,
    "task.fall_tilt": 0.2,
    "task.contact_margin": 1e-4,
    "task.gait_frequency": 2.0,
    "task.standing_command": 10.0,
    "task.init_joint_noise": 0.05,
    "task.stagger_episodes": True,  # the sim tests default to False (configs.py)
    "task.integrator": "euler",
    "task.target_azimuth": [0.6, 1.2],
    "task.push_interval_s": 0.06,  # every 4 steps of the humanoid's 15 ms
    "task.push_velocity": 3.0,
}
KERNEL_CHANGES: dict[str, Any] = {
    "task.reward_kernels.final_push_radius": 100.0,
    "task.reward_kernels.final_push_progress": 0.01,
}
KERNEL_CHANGES.update(
    {
        f"task.reward_kernels.{name}": 3.0 * value
        for name, value in RewardKernels().model_dump().items()
        if f"task.reward_kernels.{name}" not in KERNEL_CHANGES
    }
)
LEVEL = {
    "success_rate": None,
    "support": 0.0,
    "commands": {"vx": [0.0, 0.5], "vy": [-0.1, 0.1], "vyaw": [-0.2, 0.2]},
    "target": {"radius": [0.18, 0.40], "mode": "absolute"},
    "use_orientation": True,
    "orientation_threshold": 1.0,
    "orientation_cone": 0.5,
}


# held in both rollouts of a field's comparison: what makes its term pay at all
CONTEXT: dict[str, dict[str, Any]] = {
    # standing_still pays only under a stand-still command
    "task.reward_kernels.standing_still_sigma": {"task.standing_command": 10.0},
    # swing_height is in no default set: the rollouts compare it weighted, with a contact margin
    # that 40 steps of the humanoid's shuffling lift a foot past
    "task.reward_kernels.swing_height": {
        "rewards.loco": {"swing_height": -1.0},
        "task.contact_margin": 1e-4,
    },
    # the first episodes must end within the rollout for their start steps to show
    "task.stagger_episodes": {"budget.episode_length_s": 0.3},
    # a push's size matters only where there are pushes
    "task.push_velocity": {"task.push_interval_s": 0.06},
}


def _rollout(overrides: dict[str, Any], steps: int = 40) -> str:
    fields = {"curriculum.schedule": "custom", "curriculum.levels": custom_levels(**LEVEL)}
    config = make_config("humanoid", **{**fields, **overrides})
    env = LocoManipBatchEnv(config, seed=0, n_envs=4, n_threads=1)
    h = hashlib.sha256()
    obs: Any = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(steps):
        for br in ("loco", "arm"):
            h.update(obs[br].tobytes())
        obs, rewards, dones, _ = env.step(rng.uniform(-1.0, 1.0, (4, env.n_actions)))
        h.update(rewards.tobytes() + dones.tobytes())
        for name in sorted(env.reward_terms):
            h.update(name.encode() + np.ascontiguousarray(env.reward_terms[name]).tobytes())
    return h.hexdigest()


def test_the_changes_cover_every_task_field() -> None:
    fields = {f"task.{n}" for n in TaskSpec.model_fields if n != "reward_kernels"}
    assert set(TASK_CHANGES) == fields
    kernels = {f"task.reward_kernels.{n}" for n in RewardKernels.model_fields}
    assert set(KERNEL_CHANGES) == kernels


@pytest.fixture(scope="module")
def default_rollout() -> str:
    return _rollout({})


@pytest.mark.parametrize("path", [*TASK_CHANGES, *KERNEL_CHANGES])
def test_each_task_field_changes_the_rollout(path: str, default_rollout: str) -> None:
    value = {**TASK_CHANGES, **KERNEL_CHANGES}[path]
    context = CONTEXT.get(path, {})
    base = _rollout(context) if context else default_rollout
    assert _rollout({**context, path: value}) != base, f"{path} does not reach the sim"


@pytest.mark.parametrize(
    "path, value",
    [
        ("curriculum.levels", custom_levels(**{**LEVEL, "timeout_steps": 3})),
        ("curriculum.levels", custom_levels(**{**LEVEL, "displacement_threshold": 0.3})),
        ("support.reference_mass", 20.0),
        ("robot.nominal_qpos", {"right_elbow": -0.5}),
    ],
)
def test_level_reach_limits_support_mass_and_nominal_pose_reach_the_sim(
    path: str, value: Any, default_rollout: str
) -> None:
    overrides: dict[str, Any] = {path: value}
    if path != "curriculum.levels":
        # the support acts only with strength > 0
        overrides["curriculum.levels"] = custom_levels(**{**LEVEL, "support": 1.0})
        base = _rollout({"curriculum.levels": overrides["curriculum.levels"]})
    else:
        base = default_rollout
    assert _rollout(overrides) != base


def _timeouts(**level: Any) -> int:
    config = make_config(
        "humanoid",
        **{"curriculum.schedule": "custom", "curriculum.levels": custom_levels(**level)},
    )
    env = LocoManipBatchEnv(config, seed=0, n_envs=2, n_threads=1)
    for name, value in level.items():
        assert getattr(env.task_level, name) == value
    env.reset()
    for _ in range(12):
        env.step(np.zeros((2, env.n_actions)))
    return int(env.counters["timeouts"])


def test_the_level_timeout_ends_targets_in_training() -> None:
    # under the default 150 steps nothing times out in 12; under 5, targets do
    assert _timeouts() == 0
    assert _timeouts(timeout_steps=5, displacement_threshold=0.0) >= 2


def test_integrator_and_nominal_pose_come_from_the_record() -> None:
    config = make_config("humanoid", **{"task.integrator": "rk4"})
    assert build_model(config).model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    bent = make_config("humanoid", **{"robot.nominal_qpos": {"right_elbow": -0.5}})
    sim = build_model(bent)
    elbow = bent.robot.arm_joints.index("right_elbow")  # type: ignore[union-attr]
    assert sim.nominal_joint_pos["arm"][elbow] == -0.5
    assert sim.init_qpos[sim.qpos_adr["arm"][elbow]] == -0.5


def test_a_record_without_a_nominal_pose_is_refused_not_guessed() -> None:
    from ablate.errors import UserError

    config = make_config("humanoid")
    old = config.model_copy(
        update={"robot": config.robot.model_copy(update={"nominal_qpos": None})}
    )
    with pytest.raises(UserError, match=r"robot\.nominal_qpos: .*plan it again"):
        build_model(old)


@pytest.mark.parametrize("stagger", [True, False])
def test_staggered_episodes_spread_the_first_timeouts(stagger: bool) -> None:
    # 20-step episodes, support on so nothing falls: only time limits end episodes
    config = make_config(
        "humanoid",
        **{"budget.episode_length_s": 0.3, "task.stagger_episodes": stagger},
    )
    env = LocoManipBatchEnv(config, seed=0, n_envs=16, n_threads=1)
    env.reset()
    first_end = np.full(16, -1)
    for t in range(env.episode_steps_limit):
        _, _, dones, _ = env.step(np.zeros((16, env.n_actions), np.float32))
        first_end[(first_end < 0) & env.truncated] = t
    assert (first_end >= 0).all()
    if stagger:
        assert np.unique(first_end).size > 4
    else:
        assert (first_end == env.episode_steps_limit - 1).all()


def test_protocol_mode_never_staggers() -> None:
    config = make_config("humanoid", **{"task.stagger_episodes": True})
    env = LocoManipBatchEnv(config, seed=0, protocol_mode="standing", n_threads=1)
    env.reset()
    assert (env.episode_step == 0).all()


def test_a_zeroed_arm_holds_its_joints_whatever_its_actor_says() -> None:
    def arm_joints_after(zeroed: bool, arm_action: float) -> np.ndarray:
        config = make_config("humanoid", **{"actions.arm.zeroed": zeroed})
        env = LocoManipBatchEnv(config, seed=0, n_envs=2, n_threads=1)
        env.reset()
        actions = np.zeros((2, env.n_actions))
        actions[:, env.action_dims["loco"] :] = arm_action
        for _ in range(20):
            env.step(actions)
        assert not env.last_applied_actions[:, env.applied_dims["loco"] :].any() or not zeroed
        return env.b.qpos[:, env.sim.qpos_adr["arm"]].copy()

    held = arm_joints_after(True, 0.0)
    np.testing.assert_array_equal(arm_joints_after(True, 1.0), held)
    assert not np.allclose(arm_joints_after(False, 1.0), held)


def _states(config: Any, steps: int, protocol_mode: Any = None) -> list[bytes]:
    env = LocoManipBatchEnv(config, seed=0, n_envs=3, n_threads=1, protocol_mode=protocol_mode)
    env.reset()
    out = []
    for _ in range(steps):
        env.step(np.zeros((3, env.n_actions)))
        out.append(env.batch.state.tobytes())
    return out


def test_pushes_kick_the_base_at_their_interval_in_training_only() -> None:
    plain = make_config("humanoid")
    pushed = make_config("humanoid", **{"task.push_interval_s": 0.03, "task.push_velocity": 0.5})
    assert pushed.derived.push_interval_steps == 2 and plain.derived.push_interval_steps is None
    a, b = _states(plain, 3), _states(pushed, 3)
    assert a[0] == b[0]  # no push in an episode's first step
    assert a[1] != b[1]  # every env's second step is pushed
    # the protocol measures the undisturbed robot, whatever the training's pushes
    assert _states(plain, 3, "standing") == _states(pushed, 3, "standing")


def test_a_push_adds_a_bounded_horizontal_velocity_to_the_base_only() -> None:
    config = make_config("humanoid", **{"task.push_interval_s": 0.015, "task.push_velocity": 0.5})
    env = LocoManipBatchEnv(config, seed=0, n_envs=64, n_threads=1)
    env.reset()
    assert env.push_every == 1
    before = env.b.qvel.copy()
    forces.push_due(env)
    delta = env.b.qvel - before
    kick = delta[:, env.free_dadr : env.free_dadr + 2]
    assert (np.abs(kick) <= 0.5).all() and (np.abs(kick) > 0.0).all()
    assert kick.std() > 0.2  # drawn, not a constant
    rest = np.delete(delta, [env.free_dadr, env.free_dadr + 1], axis=1)
    assert (rest == 0.0).all()
