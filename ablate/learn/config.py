"""What the learner reads: the record's learning sections and the branch layout they act on.

:class:`LearnerConfig` declares no hyperparameter of its own. It carries the record's
``actor``, ``critic``, ``optimizer`` and ``ppo`` sections as they are (the pydantic models of
``ablate.spec.schema``, whose defaults and bounds are declared there once), the branch layout
resolution derived (``derived.loco`` / ``derived.arm``: observation and action sizes), the
rollout length and iteration count of ``budget``, the branches a transfer froze, and which
of them act on their mean (``transfer[i].frozen_actions``).
:func:`learner_config_from_run` builds it from a resolved record; the SB3 parity test builds
one with a single branch from the same schema sections.

What the critic and optimiser fields imply (value heads, credit, routing, optimiser groups)
comes from ``ablate.spec.structure``, the functions resolution writes ``derived.learner`` with.
"""

from __future__ import annotations

from dataclasses import dataclass

from ablate.spec import structure
from ablate.spec.schema import (
    BRANCHES,
    ActorSpec,
    CriticSpec,
    OptimizerSpec,
    PPOSpec,
    RunConfig,
)


@dataclass(frozen=True)
class LearnerConfig:
    branches: tuple[str, ...]  # in action order (loco first)
    obs_dims: dict[str, int]  # branch -> observation width
    action_dims: dict[str, int]  # branch -> actor outputs (unapplied extras included)
    actor: ActorSpec
    critic: CriticSpec
    optimizer: OptimizerSpec
    ppo: PPOSpec
    rollout_steps: int  # budget.rollout_steps: env steps per env per rollout
    iterations: int  # budget.iterations: the schedules' horizon
    frozen_branches: tuple[str, ...] = ()  # transferred actors kept out of training
    # frozen actors that act on their mean while the others train (frozen_actions: mean):
    # no sample, no log-prob ratio, no entropy
    mean_action_branches: tuple[str, ...] = ()

    @property
    def critics(self) -> tuple[str, ...]:
        """Value heads (the buffer's critic axis): ``("unified",)`` or one per branch."""
        return structure.critic_heads(self.critic.topology, self.branches)

    @property
    def critic_networks(self) -> tuple[str, ...]:
        """Critic trunks: ``("unified",)`` on the concatenated observations, or one per branch."""
        return structure.critic_networks(self.critic.topology, self.branches)

    @property
    def n_critics(self) -> int:
        return len(self.critics)

    def head_network(self, head: str) -> str:
        return structure.head_network(self.critic.topology, head)

    def advantage_column(self, branch: str) -> int:
        """The critic-axis column whose advantage the branch's actor uses (per-branch ratio)."""
        for j, head in enumerate(self.critics):
            if branch in structure.head_serves(self.critic.topology, head, self.branches):
                return j
        raise KeyError(branch)

    def routing_matrix(self) -> list[list[float]]:
        """(n_critics, n_branches): critic reward = routing @ branch rewards."""
        return structure.routing_matrix(
            self.critic.topology, self.critic.reward_routing, self.branches
        )

    def optimizer_group_modules(self) -> dict[str, tuple[str, ...]]:
        """Optimiser/clip group -> module names (see ``ablate.spec.structure``)."""
        return structure.optimizer_group_modules(
            self.critic.topology, self.optimizer.split, self.branches
        )


def learner_config_from_run(config: RunConfig) -> LearnerConfig:
    """The learner a resolved record describes: its sections, its derived branch sizes."""
    d = config.derived
    return LearnerConfig(
        branches=BRANCHES,
        obs_dims={b: getattr(d, b).obs for b in BRANCHES},
        action_dims={b: getattr(d, b).action for b in BRANCHES},
        actor=config.actor,
        critic=config.critic,
        optimizer=config.optimizer,
        ppo=config.ppo,
        rollout_steps=config.budget.rollout_steps,
        iterations=config.budget.iterations,
        frozen_branches=tuple(t.branch for t in config.transfer if t.frozen),
        mean_action_branches=tuple(
            t.branch for t in config.transfer if t.frozen and t.frozen_actions == "mean"
        ),
    )
