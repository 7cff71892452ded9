"""Benchmark accounting on scripted end-effector paths, independent of any env."""

from __future__ import annotations

import numpy as np
import pytest

from ablate.evaluate import metrics as m
from ablate.spec.schema import EvalProtocol

CRIT = m.ReachCriteria.from_protocol(EvalProtocol())


def run_script(ee_paths, targets, falls=()):
    """Drive one env through scripted ee paths, one path per target; returns the accumulator's result.

    Each path is a (k, 3) array of ee positions after each step; the target spawns at the
    step before the path's first point, with the ee at ``path_start``.
    """
    acc = m.ModeAccumulator("standing", CRIT, n_envs=1)
    outcomes = []
    for path, target, start in ee_paths_with_targets(ee_paths, targets):
        acc.spawn(np.array([0]))
        for k, ee in enumerate(path, start=1):
            dist = np.linalg.norm(ee - target)[None]
            disp = np.linalg.norm(ee - start)[None]
            fell = np.array([(len(outcomes), k) in falls])
            out = acc.step(dist, disp, np.array([k]), fell, np.array([[1.0, 2.0, 2.0]]))
            if out[0] != m.NONE:
                outcomes.append(int(out[0]))
                break
    return acc, outcomes


def ee_paths_with_targets(ee_paths, targets):
    for path, target in zip(ee_paths, targets, strict=True):
        yield np.asarray(path[1:], float), np.asarray(target, float), np.asarray(path[0], float)


def line(a, b, n):
    return np.linspace(np.asarray(a, float), np.asarray(b, float), n)


def test_classify_rules():
    d = np.array([0.05, 0.05, 0.07, 0.05, 0.07, 0.01])
    disp = np.array([0.10, 0.09, 0.3, 0.2, 0.0, 0.5])
    steps = np.array([150, 3, 150, 151, 149, 2])
    fell = np.array([False, False, False, False, False, True])
    out = m.classify(d, disp, steps, fell, CRIT)
    assert out.tolist() == [
        m.VALIDATED,
        m.POSITION_ONLY,
        m.TIMEOUT,
        m.POSITION_ONLY,
        m.NONE,
        m.FALL,
    ]


def test_scripted_reaches_timeouts_and_accounting():
    origin = [0.0, 0.0, 0.0]
    paths = [
        line(origin, [0.20, 0, 0], 11),  # 10 steps to a target 0.2 m away: validated at step 8
        line(origin, [0.05, 0, 0], 6),  # a near target reached without 0.10 m of displacement
        [origin] * 200,  # never moves: timeout at step 150
        line(origin, [0.30, 0, 0], 31),  # validated at step 25 (dist < 0.06 from x=0.25)
    ]
    targets = [[0.20, 0, 0], [0.08, 0, 0], [0.3, 0, 0], [0.30, 0, 0]]
    acc, outcomes = run_script(paths, targets)
    assert outcomes == [m.VALIDATED, m.POSITION_ONLY, m.TIMEOUT, m.VALIDATED]
    r = acc.result()
    assert r["targets"] == 4 and r["validated"] == 2 and r["position_reaches"] == 3
    assert r["position_only_unvalidated"] == 1 and r["timeouts"] == 1 and r["falls"] == 0
    assert r["validated_reach_rate"] == 0.5
    assert r["position_only_rate"] == 0.75
    assert r["timeout_rate"] == 0.25
    # dist < 0.06 first at x = 0.16 (step 8 of 0.02 m) and x = 0.25 (step 25 of 0.01 m).
    reach_steps = [8, 25]
    assert r["mean_time_to_reach_steps"] == pytest.approx(np.mean(reach_steps))
    assert r["mean_displacement_m"] == pytest.approx(np.mean([0.16, 0.25]))
    assert r["steps"] == 8 + 3 + 150 + 25
    assert r["validated_per_1k_steps"] == pytest.approx(2 / r["steps"] * 1000)
    assert r["arm_action_magnitude"] == pytest.approx(3.0)
    assert r["targets_open_at_end"] == 0


def test_falls_end_the_target_and_count_as_targets():
    paths = [line([0, 0, 0], [0.2, 0, 0], 11), line([0, 0, 0], [0.2, 0, 0], 11)]
    targets = [[0.2, 0, 0], [0.2, 0, 0]]
    acc, outcomes = run_script(paths, targets, falls={(0, 3)})
    assert outcomes == [m.FALL, m.VALIDATED]
    r = acc.result()
    assert r["falls"] == 1 and r["targets"] == 2 and r["targets_ended_by_fall"] == 1
    assert r["validated_reach_rate"] == 0.5


def test_open_target_at_the_end_is_not_counted():
    acc = m.ModeAccumulator("walking", CRIT, n_envs=2)
    acc.spawn(np.array([0, 1]))
    out = acc.step(
        np.array([0.01, 0.5]),
        np.array([0.2, 0.0]),
        np.array([5, 5]),
        np.array([False, False]),
        np.zeros((2, 5)),
        command=np.array([[0.5, 0.0, 0.1], [0.5, 0.0, 0.1]]),
        base_velocity=np.array([[0.2, 0.4, 0.0], [0.5, 0.0, 0.1]]),
    )
    assert out.tolist() == [m.VALIDATED, m.NONE]
    r = acc.result()
    assert r["targets"] == 1 and r["targets_open_at_end"] == 1 and r["validated_reach_rate"] == 1.0
    assert r["velocity_tracking_error_xy_mps"] == pytest.approx(0.5 / 2)
    assert r["velocity_tracking_error_yaw_radps"] == pytest.approx(0.1 / 2)


def test_the_cycle_averaged_error_sees_through_a_sway_and_not_through_a_drift():
    """A yaw rate swaying +-0.6 about the command within each window scores ~0.38 per step
    and 0 over the window; a constant drift of 0.1 scores 0.1 both ways; a window an episode
    start cuts short is dropped."""
    acc = m.ModeAccumulator("walking", CRIT, n_envs=2, window_steps=4)
    sway = 0.6 * np.sin(2 * np.pi * np.arange(12) / 4 + 0.5)
    for k in range(12):
        base = np.array([[0.3, 0.0, 0.1 + sway[k]], [0.3, 0.0, 0.2]])
        acc.step(
            np.array([0.5, 0.5]),
            np.zeros(2),
            np.array([k + 1, k + 1]),
            np.array([False, False]),
            np.zeros((2, 5)),
            command=np.array([[0.3, 0.0, 0.1], [0.3, 0.0, 0.1]]),
            base_velocity=base,
            # env 1 starts a new episode at step 6: its window 4-7 is cut short and dropped
            episode_started=np.array([False, k == 6]),
        )
    r = acc.result()
    assert r["tracking_window_steps"] == 4
    # env 0: windows 0-3, 4-7, 8-11; env 1: 0-3, then 6-9 (10-11 still open)
    assert r["tracking_windows"] == 5
    assert r["velocity_tracking_error_yaw_radps"] == pytest.approx(
        (np.abs(sway).sum() + 0.1 * 12) / 24
    )
    assert r["velocity_tracking_error_yaw_cycle_radps"] == pytest.approx(0.1 * 2 / 5, abs=1e-12)
    assert r["velocity_tracking_error_xy_cycle_mps"] == pytest.approx(0.0, abs=1e-12)


def test_outcome_without_open_target_is_not_a_target():
    acc = m.ModeAccumulator("standing", CRIT)
    acc.step(np.array([0.01]), np.array([0.2]), np.array([3]), np.array([False]), np.zeros((1, 5)))
    assert acc.result()["targets"] == 0 and acc.result()["validated_reach_rate"] is None


def test_target_sequence_hash_is_exact():
    t = np.array([[0.1, 0.2, 0.3], [0.2, 0.1, 0.0]])
    h = m.target_sequence_sha256(t)
    assert h == m.target_sequence_sha256(t.tolist())
    assert h != m.target_sequence_sha256(t[::-1])
    t2 = t.copy()
    t2[0, 0] = np.nextafter(t2[0, 0], 1.0)
    assert h != m.target_sequence_sha256(t2)
