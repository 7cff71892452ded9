"""What a batch step reports besides observations, rewards and dones: one typed definition.

``COUNTERS`` names the env's cumulative counters (``LocoManipBatchEnv.counters``, since
``reset_counters``), once; the learner's telemetry and the evaluation read the same names.
numpy + stdlib only.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np


@dataclass
class StepCounts:
    """One step's increments of the counters, summed over the batch."""

    targets: int = 0  # every ended target: by an outcome, or with its episode
    validated: int = 0
    position_only: int = 0
    timeouts: int = 0
    falls: int = 0
    diverged: int = 0
    env_steps: int = 0


COUNTERS: tuple[str, ...] = tuple(f.name for f in fields(StepCounts))


@dataclass
class StepReport:
    """The extra outputs of one batch step, (n,) or (n, ...) over the envs.

    ``term_matrices`` (branch -> (terms, n)) are the weighted reward terms, 0 where diverged,
    one row per key of ``term_keys`` (branch -> "loco/vx", ...); ``reward_terms`` is the same
    values by key;
    ``terminal_obs`` (branch -> (n, d) float32) is valid where the env ended this step and
    finite there; ``fell``, ``truncated`` and ``diverged`` are disjoint, and an env is done
    this step exactly where one of them is set.
    """

    term_matrices: dict[str, np.ndarray] = field(default_factory=dict)
    term_keys: dict[str, tuple[str, ...]] = field(default_factory=dict)
    fell: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    truncated: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    diverged: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    terminal_obs: dict[str, np.ndarray] = field(default_factory=dict)
    counts: StepCounts = field(default_factory=StepCounts)

    @property
    def reward_terms(self) -> dict[str, np.ndarray]:
        """ "loco/vx" -> (n,): the rows of ``term_matrices`` by key, branch by branch."""
        return {
            key: row
            for branch, matrix in self.term_matrices.items()
            for key, row in zip(self.term_keys[branch], matrix, strict=True)
        }
