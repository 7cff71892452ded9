"""One curriculum level for the whole batch, advanced by the validated reach rate or the fall rate.

The reach rate is measured over the last ``window`` targets of the batch (validated or
not). A level with a ``success_rate`` advances once the rate exceeds it, with at
least ``min_reaches`` validated reaches and ``min_steps`` env steps (summed over
envs) at that level; a level without one is terminal.

A level with ``advance_by: fall_rate`` (a locomotion parent's support fade, whose arm
does not reach) instead advances once the falls per 1k env steps over the last
``fall_window`` env steps at that level are at most its ``max_fall_rate``, with at
least ``min_steps`` env steps (and a full window) at that level.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ablate.spec.schema import CurriculumLevel, CurriculumSpec


class Curriculum:
    def __init__(
        self,
        levels: tuple[CurriculumLevel, ...],
        start_level: int,
        window: int,
        advance: bool = True,
        fall_window: int = 20_000,
    ):
        if not levels:
            raise ValueError("a curriculum needs at least one level")
        self.levels = levels
        self.level = min(start_level, len(levels) - 1)
        self.window = window
        self.fall_window = fall_window
        self.advance_enabled = advance
        self._outcomes = np.zeros(window, dtype=bool)
        self._filled = 0
        self._head = 0
        self._validated = 0  # True entries among the filled ones
        self.reaches_at_level = 0
        self.steps_at_level = 0
        # (env steps, falls) of each recorded step at this level, the oldest dropped once
        # the rest still cover fall_window
        self._fall_log: deque[tuple[int, int]] = deque()
        self._window_steps = 0
        self._window_falls = 0

    @classmethod
    def of(cls, spec: CurriculumSpec) -> Curriculum:
        """The curriculum of a resolved record (``config.curriculum``: its levels are set)."""
        assert spec.levels is not None
        return cls(spec.levels, spec.start_level, spec.window, fall_window=spec.fall_window)

    @property
    def reach_rate(self) -> float:
        """Validated fraction of the last ``window`` targets (0 before any)."""
        if self._filled == 0:
            return 0.0
        # what the window's mean is (an exact count over the count), without a pass over it
        return self._validated / self._filled

    @property
    def fall_rate(self) -> float:
        """Falls per 1k env steps over the last ``fall_window`` env steps at this level (0 before any)."""
        if self._window_steps == 0:
            return 0.0
        return 1000.0 * self._window_falls / self._window_steps

    def record(self, validated: np.ndarray, env_steps: int, falls: int = 0) -> bool:
        """Add one step's finished targets and falls; returns whether the level advanced.

        validated: (k,) bool, one per target that ended this step (True: validated);
        env_steps: envs stepped this step; falls: envs that fell this step.
        """
        self.steps_at_level += env_steps
        self._fall_log.append((env_steps, falls))
        self._window_steps += env_steps
        self._window_falls += falls
        while self._window_steps - self._fall_log[0][0] >= self.fall_window:
            old_steps, old_falls = self._fall_log.popleft()
            self._window_steps -= old_steps
            self._window_falls -= old_falls
        k = validated.shape[0]
        if k:
            self.reaches_at_level += int(validated.sum())
            if k >= self.window:
                self._outcomes[:] = validated[-self.window :]
                self._head, self._filled = 0, self.window
                self._validated = int(np.count_nonzero(self._outcomes))
            else:
                idx = (self._head + np.arange(k)) % self.window
                # the slots overwritten are the oldest; those not yet filled hold False
                self._validated -= int(np.count_nonzero(self._outcomes[idx]))
                self._outcomes[idx] = validated
                self._validated += int(np.count_nonzero(validated))
                self._head = int((self._head + k) % self.window)
                self._filled = min(self._filled + k, self.window)
        return self._maybe_advance()

    def _ready(self, current: CurriculumLevel) -> bool:
        if self.steps_at_level < current.min_steps:
            return False
        if current.advance_by == "fall_rate":
            return (
                self._window_steps >= self.fall_window and self.fall_rate <= current.max_fall_rate
            )
        assert current.success_rate is not None
        return (
            self._filled >= self.window
            and self.reach_rate > current.success_rate
            and self.reaches_at_level >= current.min_reaches
        )

    def _maybe_advance(self) -> bool:
        current = self.levels[self.level]
        if (
            not self.advance_enabled
            or current.success_rate is None
            or self.level + 1 >= len(self.levels)
        ):
            return False
        if self._ready(current):
            self.level += 1
            self._outcomes[:] = False
            self._filled = self._head = self._validated = 0
            self.reaches_at_level = self.steps_at_level = 0
            self._fall_log.clear()
            self._window_steps = self._window_falls = 0
            return True
        return False
