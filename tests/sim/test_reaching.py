"""Eq. (1) on scripted end-effector paths, target sampling, and the env's outcome accounting."""

from __future__ import annotations

import numpy as np

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.frame import gather
from ablate.sim.reaching import TaskLevel, reach_outcomes, sample_targets
from ablate.spec.schema import EvalProtocol, TargetSampling, TaskSpec
from tests.sim.configs import custom_levels, make_config

PROTOCOL = EvalProtocol()
# threshold 0.06, displacement 0.10, timeout 150
TASK = TaskSpec()
LEVEL = TaskLevel.from_protocol(PROTOCOL, "standing", TASK)


def _run_path(path: np.ndarray, target: np.ndarray) -> tuple[str, int]:
    """Follow an (T, 3) end-effector path from its first point; the first outcome and its step."""
    spawn = path[0]
    for k, ee in enumerate(path[1:], start=1):
        out, _ = reach_outcomes(
            LEVEL,
            ee[None],
            target[None],
            spawn[None],
            np.array([k]),
            np.zeros((1, 3)),
            np.zeros((1, 3)),
        )
        for name in ("validated", "position_only", "timeout"):
            if getattr(out, name)[0]:
                return name, k
    return "none", len(path) - 1


def test_moving_to_the_target_validates() -> None:
    target = np.array([0.3, 0.0, 0.0])
    path = np.linspace([0.1, 0.0, 0.0], target, 40)
    assert _run_path(path, target)[0] == "validated"


def test_a_reach_without_displacement_is_position_only() -> None:
    # the target spawned next to the hand: within the threshold but the hand barely moved
    target = np.array([0.3, 0.0, 0.0])
    path = np.linspace([0.26, 0.0, 0.0], [0.28, 0.0, 0.0], 10)
    assert _run_path(path, target) == ("position_only", 1)


def test_standing_still_away_from_the_target_times_out_at_the_limit() -> None:
    target = np.array([0.3, 0.0, 0.0])
    path = np.tile([0.1, 0.0, 0.0], (200, 1))
    assert _run_path(path, target) == ("timeout", PROTOCOL.timeout_steps)


def test_a_late_reach_is_not_validated() -> None:
    target = np.array([0.3, 0.0, 0.0])
    ee = np.array([[0.3, 0.0, 0.0]])
    spawn = np.array([[0.0, 0.0, 0.0]])
    out, _ = reach_outcomes(
        LEVEL, ee, target[None], spawn, np.array([151]), np.zeros((1, 3)), np.zeros((1, 3))
    )
    assert not out.validated[0] and out.position_only[0]


def test_orientation_gates_a_reach_when_the_level_uses_it() -> None:
    level = TaskLevel(**{**LEVEL.__dict__, "use_orientation": True, "orientation_threshold": 0.5})
    ee, target, spawn = np.array([[0.3, 0, 0]]), np.array([[0.3, 0, 0.01]]), np.zeros((1, 3))
    down = np.array([[0.0, 0.0, -1.0]])
    side = np.array([[1.0, 0.0, 0.0]])
    ok, _ = reach_outcomes(level, ee, target, spawn, np.array([5]), down, down)
    bad, _ = reach_outcomes(level, ee, target, spawn, np.array([5]), side, down)
    assert ok.validated[0] and not bad.validated[0] and not bad.position_only[0]


def test_sampled_targets_keep_their_distance_and_stay_in_the_workspace() -> None:
    rng = np.random.default_rng(0)
    ee = rng.uniform(-0.3, 0.3, (2000, 3))
    for mode in ("relative", "mixed", "absolute"):
        sampling = TargetSampling(
            radius=(0.18, 0.40), mode=mode, workspace_radius=0.40, min_distance=0.12
        )
        targets = sample_targets(rng, ee, sampling, TASK.target_azimuth)
        assert (np.linalg.norm(targets - ee, axis=1) >= 0.12 - 1e-9).all(), mode
        if mode == "absolute":
            r = np.linalg.norm(targets, axis=1)
            pushed = np.linalg.norm(targets - ee, axis=1) <= 0.12 + 1e-9
            assert ((r >= 0.18 - 1e-9) & (r <= 0.40 + 1e-9) | pushed).all()


def _env(robot: str, **overrides: object) -> LocoManipBatchEnv:
    fields = {
        "curriculum.schedule": "custom",
        "curriculum.levels": custom_levels(pos_threshold=0.06),
    }
    fields.update(overrides)  # type: ignore[arg-type]
    env = LocoManipBatchEnv(make_config(robot, **fields), seed=0, n_envs=4, n_threads=1)
    env.reset()
    return env


def test_env_counts_each_outcome_and_resamples_the_target(robot: str) -> None:
    env = _env(robot)
    zero = np.zeros((4, env.n_actions))
    env.step(zero)
    ee = env.ee_pos_body.copy()
    # env 0: target at the hand, hand displaced since spawn -> validated
    # env 1: target at the hand, no displacement -> position-only
    # env 2: far target on its last step -> timeout; env 3: far target, early -> nothing
    env.target_body[:2] = ee[:2]
    env.ee_at_spawn[0] = ee[0] + np.array([0.2, 0.0, 0.0])
    env.ee_at_spawn[1] = ee[1]
    env.target_body[2:] = ee[2:] + np.array([0.0, 0.0, 0.3])
    env.steps_since_spawn[2] = env.config.evaluation.timeout_steps - 1
    env.steps_since_spawn[3] = 0
    before = env.target_body.copy()
    env.reset_counters()
    obs, _, _, _ = env.step(zero)
    c = env.counters
    assert (c["validated"], c["position_only"], c["timeouts"], c["targets"]) == (1, 1, 1, 3)
    assert (env.steps_since_spawn[:3] == 0).all() and env.steps_since_spawn[3] == 1
    assert not np.allclose(env.target_body[:3], before[:3])
    np.testing.assert_array_equal(env.target_body[3], before[3])
    # the next observation already shows the new targets
    terms = env.config.derived.arm.obs_terms
    start = sum(size for name, size in list(terms.items())[: list(terms).index("target_pos")])
    np.testing.assert_allclose(obs["arm"][:, start : start + 3], env.target_body, rtol=1e-6)


def test_a_fall_terminates_and_a_timeout_truncates(robot: str) -> None:
    env = _env(robot, **{"budget.episode_length_s": 0.2})  # 10-13 steps
    zero = np.zeros((4, env.n_actions))
    env.step(zero)
    env.reset_counters()
    qpos = env.b.qpos[1].copy()
    qpos[env.free_qadr + 2] = 0.3  # env 1 drops below the fall height
    env.b.qpos[1] = qpos
    _, _, dones, infos = env.step(zero)
    assert dones[1] and not infos[1]["TimeLimit.truncated"] and not env.truncated[1]
    assert "terminal_observation" in infos[1] and set(infos[1]["terminal_observation"]) == {
        "loco",
        "arm",
    }
    assert env.counters["falls"] == 1 and env.counters["targets"] == 1
    # the hand's logged position is where the step ended (the terminal observation's),
    # not where the reset put it
    terms = env.config.derived.arm.obs_terms
    start = sum(size for name, size in list(terms.items())[: list(terms).index("ee_pos")])
    terminal_ee = infos[1]["terminal_observation"]["arm"][start : start + 3]
    np.testing.assert_allclose(env.ee_pos_body[1], terminal_ee, rtol=1e-6, atol=1e-7)
    reset_ee = gather(env.sim, env.b, np.array([1]), env.free_qadr, env.free_dadr).ee[0]
    assert not np.allclose(reset_ee, terminal_ee, atol=1e-6)
    assert not dones[0] and infos[0] == {}
    for _ in range(20):
        _, _, dones, infos = env.step(zero)
        if dones[0]:
            break
    assert dones[0] and infos[0]["TimeLimit.truncated"] and env.truncated[0]
    assert env.episode_step[0] == 0


def _spawn_distances(min_distance: float | None) -> np.ndarray:
    """(n,) |target - ee| of every env's first target, relative sampling at L0."""
    target: dict[str, object] = {"radius": [0.18, 0.28], "mode": "relative"}
    if min_distance is not None:
        target["min_distance"] = min_distance
    config = make_config(
        **{
            "budget.n_envs": 32,
            "curriculum.schedule": "custom",
            "curriculum.levels": custom_levels(pos_threshold=0.12, target=target),
        }
    )
    env = LocoManipBatchEnv(config, seed=5)
    try:
        env.reset()
        return np.linalg.norm(env.target_body - env.ee_at_spawn, axis=1)
    finally:
        env.close()


def test_min_distance_field_changes_the_sampled_target_distances() -> None:
    # None: the record's derived distance, pos 0.12 + displacement 0.10; no other number applies
    derived = make_config(
        **{"curriculum.schedule": "custom", "curriculum.levels": custom_levels(pos_threshold=0.12)}
    ).derived.target_min_distance
    assert derived == (0.22,)
    default, near, far = _spawn_distances(None), _spawn_distances(0.05), _spawn_distances(0.26)
    assert default.min() >= 0.22 - 1e-9
    # a given 0.05 is used as given: no floor raises it (to 0.22, or to any other number)
    assert 0.05 - 1e-9 <= near.min() < 0.055
    assert far.min() >= 0.26 - 1e-9
    assert not np.allclose(default, near) and not np.allclose(default, far)
