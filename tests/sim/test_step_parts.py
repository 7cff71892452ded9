"""The step's parts on their own: infos of ended envs, the step's counts, action checks."""

from __future__ import annotations

import numpy as np
import pytest

from ablate.sim.reaching import Outcomes
from ablate.sim.step import actions, observe, terminations
from ablate.sim.step_report import COUNTERS


def test_terminal_infos_carry_finite_terminal_observations_of_the_done_envs_only() -> None:
    obs = {"loco": np.array([[1.0, np.nan], [2.0, 3.0], [np.inf, 4.0]], np.float32)}
    obs["arm"] = np.zeros((3, 1), np.float32)
    terminal = {br: np.full_like(v, -7.0) for br, v in obs.items()}
    infos = observe.terminal_infos(
        obs,
        terminal,
        np.array([0, 2]),
        truncated=np.array([True, False, False]),
        diverged=np.array([False, False, True]),
    )
    assert infos[1] == {}
    assert infos[0]["TimeLimit.truncated"] is True and "diverged" not in infos[0]
    assert infos[2]["diverged"] is True and infos[2]["TimeLimit.truncated"] is False
    np.testing.assert_array_equal(infos[0]["terminal_observation"]["loco"], [1.0, 0.0])
    np.testing.assert_array_equal(infos[2]["terminal_observation"]["loco"], [0.0, 4.0])
    np.testing.assert_array_equal(terminal["loco"][1], [-7.0, -7.0])  # not done: untouched


def test_the_step_counts_add_to_the_counters() -> None:
    outcomes = Outcomes(
        validated=np.array([True, False, False, False]),
        position_only=np.array([False, True, False, False]),
        timeout=np.array([False, False, False, False]),
    )
    ended = outcomes.any | np.array([False, False, True, False])
    counters = dict.fromkeys(COUNTERS, 1)
    counts = terminations.count_step(
        outcomes, ended, np.array([False, False, True, False]), np.zeros(4, bool), counters
    )
    assert (counts.targets, counts.validated, counts.position_only, counts.falls) == (3, 1, 1, 1)
    assert counters["targets"] == 4 and counters["env_steps"] == 5 and counters["diverged"] == 1


def test_a_non_finite_action_names_its_env() -> None:
    a = np.zeros((3, 2))
    a[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"non-finite \(NaN or inf\) actions in envs 1$"):
        actions.validate_actions(a, (3, 2))
    with pytest.raises(ValueError, match=r"must have shape \(3, 2\)"):
        actions.validate_actions(np.zeros((2, 2)), (3, 2))
