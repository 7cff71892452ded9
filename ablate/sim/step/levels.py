"""The task level the batch runs at: the curriculum's current level, or the protocol's task."""

from __future__ import annotations

from typing import Literal

from ablate.sim.curriculum import Curriculum
from ablate.sim.reaching import TaskLevel
from ablate.spec.schema import RunConfig


class TaskLevels:
    """``curriculum`` (None in protocol mode) and ``current()``, the level the next step runs.

    A curriculum level's ``TaskLevel`` is built once, when the batch first reaches it.
    """

    def __init__(
        self, config: RunConfig, protocol_mode: Literal["standing", "walking"] | None
    ) -> None:
        self._config = config
        self._built: dict[int, TaskLevel] = {}
        self.curriculum: Curriculum | None = None
        self._protocol: TaskLevel | None = None
        if protocol_mode is None:
            self.curriculum = Curriculum.of(config.curriculum)
        elif protocol_mode in ("standing", "walking"):
            self._protocol = TaskLevel.from_protocol(config.evaluation, protocol_mode, config.task)
        else:
            raise ValueError(
                f"protocol_mode must be 'standing' or 'walking', got {protocol_mode!r}"
            )

    def current(self) -> TaskLevel:
        if self._protocol is not None:
            return self._protocol
        assert self.curriculum is not None
        index = self.curriculum.level
        if index not in self._built:
            self._built[index] = TaskLevel.from_level(
                self.curriculum.levels[index],
                self._config.task,
                self._config.derived.target_min_distance[index],
            )
        return self._built[index]
