"""Every hyperparameter of one learner, in one flat, visible dataclass.

:class:`LearnerConfig` is what the networks, the buffer and the PPO update read; it
is built from a resolved record by :func:`learner_config_from_run`, or written out
directly (the SB3 parity test does, with one branch and one critic). Each field is
one factor of the paper's ablation and is honoured independently of the others.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

from ablate.spec import structure

if TYPE_CHECKING:
    from ablate.spec.schema import RunConfig


@dataclass(frozen=True)
class LearnerConfig:
    # --- branch layout: names in action order (loco first), sizes per branch
    branches: tuple[str, ...]
    obs_dims: dict[str, int]
    action_dims: dict[str, int]
    # --- networks
    actor_hidden: tuple[int, ...] = (256, 256)
    actor_activation: Literal["elu", "tanh", "relu"] = "elu"
    critic_hidden: tuple[int, ...] = (256, 256)
    critic_activation: Literal["elu", "tanh", "relu"] = "elu"
    # --- critic
    topology: Literal["unified", "per_branch", "multi_head"] = "per_branch"
    reward_routing: Literal["by_branch", "summed"] = "by_branch"
    # --- action std
    std_mode: Literal["learned", "scheduled"] = "scheduled"
    std_init: float = 0.5
    std_final: float = 0.15
    # --- optimiser
    optimizer: Literal["adamw", "adam"] = "adamw"
    optimizer_split: Literal["shared", "per_branch", "per_network"] = "per_network"
    learning_rate: float = 3e-4
    weight_decay: float = 1e-5
    lr_schedule: Literal["cosine", "constant"] = "cosine"
    min_learning_rate: float = 0.0
    eps: float = 1e-8
    # --- PPO
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    value_clip: float | None = 0.2
    value_clip_scale: Literal["absolute", "return_std"] = "absolute"
    max_grad_norm: float | None = 0.5
    epochs: int = 5
    minibatch_size: int = 4096
    vf_coef: float = 0.5
    ent_coef: float = 0.01
    ratio: Literal["joint", "per_branch"] = "per_branch"
    advantage_normalization: Literal["per_rollout", "per_minibatch", "none"] = "per_rollout"
    reward_clamp: tuple[float, float] | None = None
    timeouts: Literal["terminal", "bootstrap"] = "terminal"
    target_kl: float | None = None
    # --- budget
    n_steps: int = 24
    iterations: int = 1
    # --- transfer: branches whose actor is not trained
    frozen_branches: tuple[str, ...] = field(default_factory=tuple)

    # the structure comes from ablate.spec.structure, the function that writes derived.learner

    @property
    def critics(self) -> tuple[str, ...]:
        """Value heads (the buffer's critic axis): ``("unified",)`` or one per branch."""
        return structure.critic_heads(self.topology, self.branches)

    @property
    def critic_networks(self) -> tuple[str, ...]:
        """Critic trunks: ``("unified",)`` on the concatenated observations, or one per branch."""
        return structure.critic_networks(self.topology, self.branches)

    def head_network(self, head: str) -> str:
        return structure.head_network(self.topology, head)

    def advantage_column(self, branch: str) -> int:
        """The critic-axis column whose advantage the branch's actor uses (per-branch ratio)."""
        for j, head in enumerate(self.critics):
            if branch in structure.head_serves(self.topology, head, self.branches):
                return j
        raise KeyError(branch)

    @property
    def n_critics(self) -> int:
        return len(self.critics)

    def routing_matrix(self) -> list[list[float]]:
        """(n_critics, n_branches): critic reward = routing @ branch rewards."""
        return structure.routing_matrix(self.topology, self.reward_routing, self.branches)

    def optimizer_group_modules(self) -> dict[str, tuple[str, ...]]:
        """Optimiser/clip group -> module names (see ``ablate.spec.structure``)."""
        return structure.optimizer_group_modules(self.topology, self.optimizer_split, self.branches)


def learner_config_from_run(config: RunConfig) -> LearnerConfig:
    """The learner a resolved record describes; nothing is defaulted here that the record holds."""
    d = config.derived
    ppo, opt = config.ppo, config.optimizer
    return LearnerConfig(
        branches=("loco", "arm"),
        obs_dims={"loco": d.loco.obs, "arm": d.arm.obs},
        action_dims={"loco": d.loco.action, "arm": d.arm.action},
        actor_hidden=tuple(config.actor.network.hidden),
        actor_activation=config.actor.network.activation,
        critic_hidden=tuple(config.critic.network.hidden),
        critic_activation=config.critic.network.activation,
        topology=config.critic.topology,
        reward_routing=config.critic.reward_routing,
        std_mode=config.actor.std.mode,
        std_init=config.actor.std.init,
        std_final=config.actor.std.final,
        optimizer=opt.name,
        optimizer_split=opt.split,
        learning_rate=opt.learning_rate,
        weight_decay=opt.weight_decay,
        lr_schedule=opt.schedule,
        min_learning_rate=opt.min_learning_rate,
        eps=opt.eps,
        gamma=ppo.gamma,
        gae_lambda=ppo.gae_lambda,
        clip_range=ppo.clip_range,
        value_clip=ppo.value_clip,
        value_clip_scale=ppo.value_clip_scale,
        max_grad_norm=ppo.max_grad_norm,
        epochs=ppo.epochs,
        minibatch_size=ppo.minibatch_size,
        vf_coef=ppo.vf_coef,
        ent_coef=ppo.ent_coef,
        ratio=ppo.ratio,
        advantage_normalization=ppo.advantage_normalization,
        reward_clamp=tuple(ppo.reward_clamp) if ppo.reward_clamp is not None else None,  # type: ignore[arg-type]
        timeouts=ppo.timeouts,
        target_kl=ppo.target_kl,
        n_steps=config.budget.rollout_steps,
        iterations=config.budget.iterations,
        frozen_branches=tuple(t.branch for t in config.transfer if t.frozen),
    )
