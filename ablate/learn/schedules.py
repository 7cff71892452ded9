"""Per-iteration schedules: learning rate (cosine or constant) and scheduled action std."""

from __future__ import annotations

import math


def learning_rate_at(
    iteration: int, iterations: int, lr: float, min_lr: float, schedule: str
) -> float:
    """Cosine from ``lr`` at iteration 0 towards ``min_lr`` at ``iterations`` (the paper's schedule)."""
    if schedule == "constant" or iterations <= 1:
        return lr
    return min_lr + 0.5 * (lr - min_lr) * (1.0 + math.cos(math.pi * iteration / iterations))


def std_at(iteration: int, iterations: int, init: float, final: float) -> float:
    """Linear from ``init`` at iteration 0 to ``final`` at the last iteration."""
    if iterations <= 1:
        return init
    return init + (final - init) * iteration / (iterations - 1)
