"""One curriculum level for the whole batch, advanced by the validated reach rate.

The rate is measured over the last ``window`` targets of the batch (validated or
not). A level with a ``success_rate`` advances once the rate exceeds it, with at
least ``min_reaches`` validated reaches and ``min_steps`` env steps (summed over
envs) at that level; a level without one is terminal.
"""

from __future__ import annotations

import numpy as np

from ablate.spec.schema import CurriculumLevel


class Curriculum:
    def __init__(
        self,
        levels: tuple[CurriculumLevel, ...],
        start_level: int,
        window: int,
        advance: bool = True,
    ):
        if not levels:
            raise ValueError("a curriculum needs at least one level")
        self.levels = levels
        self.level = min(start_level, len(levels) - 1)
        self.window = window
        self.advance_enabled = advance
        self._outcomes = np.zeros(window, dtype=bool)
        self._filled = 0
        self._head = 0
        self.reaches_at_level = 0
        self.steps_at_level = 0

    @property
    def reach_rate(self) -> float:
        """Validated fraction of the last ``window`` targets (0 before any)."""
        if self._filled == 0:
            return 0.0
        return float(self._outcomes[: self._filled].mean())

    def record(self, validated: np.ndarray, env_steps: int) -> bool:
        """Add one step's finished targets; returns whether the level advanced.

        validated: (k,) bool, one per target that ended this step (True: validated);
        env_steps: envs stepped this step.
        """
        self.steps_at_level += env_steps
        k = validated.shape[0]
        if k:
            self.reaches_at_level += int(validated.sum())
            if k >= self.window:
                self._outcomes[:] = validated[-self.window :]
                self._head, self._filled = 0, self.window
            else:
                idx = (self._head + np.arange(k)) % self.window
                self._outcomes[idx] = validated
                self._head = int((self._head + k) % self.window)
                self._filled = min(self._filled + k, self.window)
        return self._maybe_advance()

    def _maybe_advance(self) -> bool:
        current = self.levels[self.level]
        if (
            not self.advance_enabled
            or current.success_rate is None
            or self.level + 1 >= len(self.levels)
        ):
            return False
        if (
            self._filled >= self.window
            and self.reach_rate > current.success_rate
            and self.reaches_at_level >= current.min_reaches
            and self.steps_at_level >= current.min_steps
        ):
            self.level += 1
            self._outcomes[:] = False
            self._filled = self._head = 0
            self.reaches_at_level = self.steps_at_level = 0
            return True
        return False
