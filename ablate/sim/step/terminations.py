"""Terminations and counters: which episodes end this step, and what the step counts."""

from __future__ import annotations

import numpy as np

from ablate.sim.frame import Frame
from ablate.sim.reaching import Outcomes
from ablate.sim.step_report import COUNTERS, StepCounts


def terminations(
    frame: Frame,
    fall_height: float,
    fall_up_z: float,
    episode_step: np.ndarray,
    episode_steps_limit: int,
    diverged: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(n,) bool each: fell, truncated (hit the time limit) and done (either, or diverged).

    A fall is the base under ``fall_height`` or the body z axis's world z under
    ``fall_up_z`` (the cosine of the tilt limit); a diverged env neither falls nor truncates.
    """
    up_z = -frame.gravity[:, 2]
    fell = (frame.height < fall_height) | (up_z < fall_up_z)
    fell &= ~diverged
    truncated = (episode_step >= episode_steps_limit) & ~fell & ~diverged
    dones = fell | truncated | diverged
    return fell, truncated, dones


def drop_outcomes(outcomes: Outcomes, diverged: np.ndarray) -> None:
    """A diverged simulation's hand is wherever MuJoCo's reset left it: no outcome there."""
    for name in ("validated", "position_only", "timeout"):
        getattr(outcomes, name)[diverged] = False


def zero_rewards(
    rewards: np.ndarray, term_values: dict[str, np.ndarray], diverged: np.ndarray
) -> None:
    """Zero the (n, 2) rewards and every (terms, n) weighted term of the diverged envs."""
    rewards[diverged] = 0.0
    for values in term_values.values():
        values[:, diverged] = 0.0


def count_step(
    outcomes: Outcomes,
    ended: np.ndarray,
    fell: np.ndarray,
    diverged: np.ndarray,
    counters: dict[str, int],
) -> StepCounts:
    """The step's counts (``ended``: (n,) the targets that end this step), added to ``counters``."""
    counts = StepCounts(
        targets=int(np.count_nonzero(ended)),
        validated=int(np.count_nonzero(outcomes.validated)),
        position_only=int(np.count_nonzero(outcomes.position_only)),
        timeouts=int(np.count_nonzero(outcomes.timeout)),
        falls=int(np.count_nonzero(fell)),
        diverged=int(np.count_nonzero(diverged)),
        env_steps=ended.shape[0],
    )
    for name in COUNTERS:
        counters[name] += getattr(counts, name)
    return counts
