"""Level advancement: the validated reach rate over the window, with enough reaches and steps."""

from __future__ import annotations

import numpy as np

from ablate.sim.batch_env import LocoManipBatchEnv
from ablate.sim.curriculum import Curriculum
from ablate.spec.schema import CurriculumLevel
from tests.sim.configs import make_config


def _levels(n: int = 3) -> tuple[CurriculumLevel, ...]:
    body = dict(success_rate=0.5, min_reaches=10, min_steps=100)
    return tuple(CurriculumLevel(**body) for _ in range(n - 1)) + (
        CurriculumLevel(success_rate=None),
    )


def test_advances_only_above_the_rate_with_enough_reaches_and_steps() -> None:
    c = Curriculum(_levels(), start_level=0, window=20)
    # rate 0.5 exactly is not above the threshold
    assert not c.record(np.array([True, False] * 10), env_steps=1000)
    assert c.reach_rate == 0.5 and c.level == 0
    # the window now all validated: rate above the threshold, reaches and steps enough
    assert c.record(np.ones(20, dtype=bool), env_steps=0)
    assert c.level == 1 and c.reach_rate == 0.0  # the window starts afresh at the new level


def test_waits_for_min_steps_and_min_reaches() -> None:
    c = Curriculum(_levels(), start_level=0, window=5)
    assert not c.record(np.ones(5, dtype=bool), env_steps=50)  # 5 reaches, 50 steps
    assert not c.record(np.ones(5, dtype=bool), env_steps=40)  # 10 reaches, 90 steps
    assert c.record(np.zeros(0, dtype=bool), env_steps=10)  # 100 steps
    assert c.level == 1


def test_needs_a_full_window_and_stops_at_the_terminal_level() -> None:
    c = Curriculum(_levels(2), start_level=0, window=50)
    assert not c.record(np.ones(20, dtype=bool), env_steps=1000)  # window not full yet
    assert c.record(np.ones(30, dtype=bool), env_steps=0)
    assert c.level == 1
    assert not c.record(np.ones(100, dtype=bool), env_steps=10**6)  # terminal
    assert c.level == 1


def test_the_window_forgets_old_targets() -> None:
    c = Curriculum(_levels(), start_level=0, window=4)
    c.record(np.array([True, True, True, True]), env_steps=0)
    c.record(np.array([False, False, False]), env_steps=0)
    assert c.reach_rate == 0.25


def test_env_reports_its_level_and_starts_where_the_record_says() -> None:
    config = make_config("humanoid", **{"curriculum.start_level": 5})
    env = LocoManipBatchEnv(config, seed=0, n_envs=4, n_threads=1)
    env.reset()
    assert env.level == 5
    level = config.curriculum.levels[5]  # type: ignore[index]
    lo, hi = level.commands.vx
    assert ((env.commands[:, 0] >= lo) & (env.commands[:, 0] <= hi)).all()
    assert env.task_level.support == level.support


def test_env_advances_when_its_targets_are_validated() -> None:
    levels = [
        dict(success_rate=0.3, min_reaches=4, min_steps=8, pos_threshold=0.06),
        dict(success_rate=None),
    ]
    config = make_config(
        "humanoid",
        **{"curriculum.schedule": "custom", "curriculum.levels": levels, "curriculum.window": 4},
    )
    env = LocoManipBatchEnv(config, seed=0, n_envs=4, n_threads=1)
    env.reset()
    zero = np.zeros((4, env.n_actions))
    for _ in range(3):
        env.step(zero)
        # script a validated reach in every env: target at the hand, spawn far from it
        env.target_body[:] = env.ee_pos_body
        env.ee_at_spawn[:] = env.ee_pos_body + 0.2
    env.step(zero)
    assert env.level == 1


def _fall_levels(max_fall_rate: float) -> tuple[CurriculumLevel, ...]:
    fade = dict(advance_by="fall_rate", max_fall_rate=max_fall_rate, min_steps=100)
    return (CurriculumLevel(**fade), CurriculumLevel(success_rate=None))


def test_fall_rate_levels_advance_on_few_falls_whatever_the_reach_rate() -> None:
    c = Curriculum(_fall_levels(1.0), start_level=0, window=20, fall_window=1000)
    none = np.zeros(0, dtype=bool)
    # 2 falls in 1000 steps: 2 per 1k, above 1.0
    assert not c.record(none, env_steps=500, falls=2)
    assert not c.record(none, env_steps=500, falls=0)
    assert c.fall_rate == 2.0 and c.level == 0
    # the first 500 steps (and their falls) leave the window: 0 falls per 1k, no reach at all
    assert c.record(none, env_steps=500, falls=0)
    assert c.level == 1 and c.fall_rate == 0.0


def test_fall_rate_levels_need_a_full_fall_window() -> None:
    c = Curriculum(_fall_levels(1.0), start_level=0, window=20, fall_window=1000)
    assert not c.record(np.zeros(0, dtype=bool), env_steps=999, falls=0)
    assert c.record(np.zeros(0, dtype=bool), env_steps=1, falls=0)


def test_the_fall_threshold_is_the_level_field() -> None:
    # the same falls advance a lenient level and hold a strict one
    for threshold, advanced in ((3.0, True), (1.0, False)):
        c = Curriculum(_fall_levels(threshold), start_level=0, window=20, fall_window=1000)
        assert c.record(np.zeros(0, dtype=bool), env_steps=1000, falls=2) is advanced


def test_reach_rate_levels_ignore_falls() -> None:
    c = Curriculum(_levels(), start_level=0, window=20)
    assert c.record(np.ones(20, dtype=bool), env_steps=1000, falls=1000)


def test_env_advances_a_fall_rate_level_by_its_falls() -> None:
    # unsupported and unpowered, the humanoid falls within ~2 s: a lenient fall threshold
    # lets the level go, a strict one keeps it
    levels = {}
    for threshold in (1000.0, 0.0):
        fade = dict(support=0.0, advance_by="fall_rate", max_fall_rate=threshold, min_steps=8)
        config = make_config(
            "humanoid",
            **{
                "curriculum.schedule": "custom",
                "curriculum.levels": [fade, dict(success_rate=None)],
                "curriculum.fall_window": 800,
            },
        )
        env = LocoManipBatchEnv(config, seed=0, n_envs=4, n_threads=1)
        env.reset()
        zero = np.zeros((4, env.n_actions))
        falls = 0
        # the window (200 steps of 4 envs) is first full at step 200, its falls at ~110
        for _ in range(210):
            env.step(zero)
            falls = env.counters["falls"]
        levels[threshold] = env.level
    assert falls > 0
    assert levels == {1000.0: 1, 0.0: 0}
