"""The batch env contract: determinism across runs and threads, faults, protocol mode, the gym view."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.gym_env import LocoManipEnv
from tests.sim.configs import make_config


def _rollout(config, seed: int, n_threads: int, steps: int = 40, n_envs: int = 4):
    env = LocoManipBatchEnv(config, seed=seed, n_envs=n_envs, n_threads=n_threads)
    obs = env.reset()
    rng = np.random.default_rng(123)
    trace = [obs["loco"].copy(), obs["arm"].copy()]
    for _ in range(steps):
        obs, rewards, dones, _ = env.step(rng.uniform(-1, 1, (n_envs, env.n_actions)))
        trace += [
            obs["loco"].copy(),
            obs["arm"].copy(),
            rewards.copy(),
            dones.copy(),
            env.target_body.copy(),
        ]
    return trace


@pytest.mark.slow
def test_same_record_and_seed_give_bit_identical_rollouts_at_any_thread_count(robot: str) -> None:
    config = make_config(robot, **{"budget.episode_length_s": 0.3})  # resets inside the rollout
    one = _rollout(config, seed=7, n_threads=1)
    again = _rollout(config, seed=7, n_threads=1)
    two = _rollout(config, seed=7, n_threads=2)
    for a, b, c in zip(one, again, two, strict=True):
        assert a.tobytes() == b.tobytes() == c.tobytes()
    other = _rollout(config, seed=8, n_threads=1)
    assert any(a.tobytes() != b.tobytes() for a, b in zip(one, other, strict=True))


def test_the_two_arms_of_a_seed_see_the_same_states_and_targets() -> None:
    per_branch = make_config("humanoid", **{"critic.topology": "per_branch"})
    unified = make_config("humanoid", **{"critic.topology": "unified", "ppo.ratio": "joint"})
    for a, b in zip(
        _rollout(per_branch, 3, 1, steps=10), _rollout(unified, 3, 1, steps=10), strict=True
    ):
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize(
    "bad, message",
    [
        (lambda a: a[:, :-1], "shape"),
        (lambda a: a[:-1], "shape"),
    ],
)
def test_wrong_shape_actions_raise(bad, message) -> None:
    env = LocoManipBatchEnv(make_config("humanoid"), seed=0, n_envs=4, n_threads=1)
    env.reset()
    with pytest.raises(ValueError, match=message):
        env.step(bad(np.zeros((4, env.n_actions))))


def test_non_finite_actions_raise_naming_the_envs() -> None:
    env = LocoManipBatchEnv(make_config("humanoid"), seed=0, n_envs=4, n_threads=1)
    env.reset()
    actions = np.zeros((4, env.n_actions))
    actions[1, 0] = np.nan
    actions[3, 2] = np.inf
    with pytest.raises(ValueError, match=r"envs 1, 3"):
        env.step(actions)


def test_a_diverged_simulation_is_reset_counted_and_reported_without_poisoning_the_batch() -> None:
    config = make_config("humanoid")
    clean = LocoManipBatchEnv(config, seed=0, n_envs=4, n_threads=1)
    faulty = LocoManipBatchEnv(config, seed=0, n_envs=4, n_threads=1)
    zero = np.zeros((4, clean.n_actions))
    for env in (clean, faulty):
        env.reset()
        env.step(zero)
    qvel = faulty.b.qvel[2].copy()
    qvel[:] = np.nan
    faulty.b.qvel[2] = qvel
    obs_c, rew_c, _, _ = clean.step(zero)
    obs_f, rew_f, dones, infos = faulty.step(zero)
    assert faulty.counters["diverged"] == 1 and clean.counters["diverged"] == 0
    assert dones[2] and infos[2].get("diverged") is True
    assert np.isfinite(faulty.b.qpos).all() and np.isfinite(faulty.b.qvel).all()
    for br in ("loco", "arm"):
        assert (
            np.isfinite(obs_f[br]).all() and np.isfinite(infos[2]["terminal_observation"][br]).all()
        )
    assert np.isfinite(rew_f).all() and (rew_f[2] == 0).all()
    others = [0, 1, 3]
    np.testing.assert_array_equal(obs_f["loco"][others], obs_c["loco"][others])
    np.testing.assert_array_equal(rew_f[others], rew_c[others])
    faulty.step(zero)  # and it steps on
    assert faulty.counters["diverged"] == 1


@pytest.mark.parametrize("mode", ["standing", "walking"])
def test_protocol_mode_uses_the_evaluation_task_and_its_own_seed(mode: str) -> None:
    config = make_config("humanoid", **{"evaluation.support": 0.0, "evaluation.n_envs": 3})
    a = LocoManipBatchEnv(config, seed=1, protocol_mode=mode, n_threads=1)
    b = LocoManipBatchEnv(config, seed=99, protocol_mode=mode, n_threads=1)
    assert a.num_envs == 3 and a.level == -1
    a.reset()
    b.reset()
    # the protocol's seed, not the run's
    np.testing.assert_array_equal(a.target_body, b.target_body)
    level = a.task_level
    assert level.pos_threshold == config.evaluation.pos_threshold
    assert level.timeout_steps == config.evaluation.timeout_steps
    assert level.support == 0.0 and level.target.mode == "absolute"
    if mode == "standing":
        assert (a.commands == 0).all()
    else:
        vx = config.evaluation.walking_command.vx
        assert ((a.commands[:, 0] >= vx[0]) & (a.commands[:, 0] <= vx[1])).all()
        assert (a.commands != 0).any()
    r = np.linalg.norm(a.target_body, axis=1)
    near = np.linalg.norm(a.target_body - a.ee_pos_body, axis=1)
    assert ((r >= 0.18 - 1e-9) & (r <= 0.40 + 1e-9) | (near <= 0.12 + 1e-9)).all()
    assert (near >= config.evaluation.min_target_distance - 1e-9).all()


@pytest.mark.slow
def test_gym_view_passes_check_env(robot: str) -> None:
    env = LocoManipEnv(make_config(robot), seed=0)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=5)
    again, _ = env.reset(seed=5)
    np.testing.assert_array_equal(obs, again)


def test_the_mocap_marker_sits_on_the_target_in_the_world() -> None:
    env = LocoManipBatchEnv(make_config("humanoid"), seed=0, n_envs=2, n_threads=1)
    env.reset()
    env.step(np.zeros((2, env.n_actions)))
    env.place_target_markers()
    rot = env.b.xmat[:, env.sim.base_body].reshape(-1, 3, 3)
    shoulder = env.b.xpos[:, env.sim.shoulder_body]
    marker = env.b.mocap_pos[:, env.sim.target_mocap]
    np.testing.assert_allclose(
        np.einsum("nji,nj->ni", rot, marker - shoulder), env.target_body, atol=1e-12
    )


def test_a_persistent_batch_continues_each_step_from_the_stages_of_the_last(robot: str) -> None:
    # the step computes positions and velocities at the new state for the observations; the
    # next step continues from them unless something outside the controls and applied forces
    # (a mocap marker, say) was written in between: decimation position passes per step
    env = LocoManipBatchEnv(make_config(robot), seed=0, n_envs=2, n_threads=1)
    assert env.batch.persistent
    env.reset()

    def position_passes() -> int:
        return int(env.batch.get_data(0).timer[int(mujoco.mjtTimer.mjTIMER_POSITION)].number)

    before = position_passes()
    for _ in range(5):
        env.step(np.zeros((2, env.n_actions)))
    assert position_passes() - before == 5 * env.decimation
    env.place_target_markers()  # a write to the state outside the inputs: the next step redoes them
    before = position_passes()
    env.step(np.zeros((2, env.n_actions)))
    assert position_passes() - before == env.decimation + 1


def test_a_branch_without_reward_terms_earns_zero() -> None:
    env = LocoManipBatchEnv(make_config("humanoid", **{"rewards.arm": {}}), seed=0, n_envs=3)
    env.reset()
    _, rewards, _, _ = env.step(np.zeros((3, env.n_actions)))
    assert (rewards[:, 1] == 0.0).all() and (rewards[:, 0] != 0.0).all()
    assert env.reward_terms and not any(key.startswith("arm/") for key in env.reward_terms)


def test_persistent_and_shared_batches_give_the_same_bytes(monkeypatch: pytest.MonkeyPatch) -> None:
    import ablate.sim.batch_env as batch_env

    config = make_config("humanoid", **{"budget.episode_length_s": 0.3})
    monkeypatch.setattr(batch_env, "PERSISTENT_MEMORY_BYTES", 1 << 40)
    persistent = _rollout(config, seed=2, n_threads=1)
    monkeypatch.setattr(batch_env, "PERSISTENT_MEMORY_BYTES", 0)
    shared = _rollout(config, seed=2, n_threads=1)
    for a, b in zip(persistent, shared, strict=True):
        assert a.tobytes() == b.tobytes()
