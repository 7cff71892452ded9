"""Branch actors and critics by topology, in one module.

One actor per branch sees only its branch's observations and emits its branch's
actions through SB3's :class:`DiagGaussianDistribution`. Critics follow
``topology``: ``unified`` is one critic on the concatenated observations,
``per_branch`` one critic per branch on its own observations.

Layout mirrors SB3's ``ActorCriticPolicy`` on purpose: actor trunks, then critic
trunks, then actor heads and critic heads are built, registered (log-stds as
direct parameters, so first, like SB3's) and
orthogonally initialised in that order, with SB3's gains (sqrt 2 / 0.01 / 1). With
one branch and one critic the module is then, parameter for parameter and RNG
draw for RNG draw, the peer's ``MlpPolicy``; that is what the parity test checks.
"""

from __future__ import annotations

import math
from functools import partial

import numpy as np
import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

from ablate.learn.config import LearnerConfig

ACTIVATIONS: dict[str, type[nn.Module]] = {"elu": nn.ELU, "tanh": nn.Tanh, "relu": nn.ReLU}

ObsDict = dict[str, th.Tensor]


def mlp(in_dim: int, hidden: tuple[int, ...], activation: str) -> nn.Sequential:
    """Linear+activation per hidden layer (the head is separate, as in SB3's MlpExtractor)."""
    layers: list[nn.Module] = []
    for width in hidden:
        act = ACTIVATIONS[activation]
        # in place where torch allows it: the backward reads the output, not the input
        layers += [nn.Linear(in_dim, width), act() if act is nn.Tanh else act(inplace=True)]
        in_dim = width
    return nn.Sequential(*layers)


class MultiBranchActorCritic(nn.Module):
    """Actors per branch, critics per ``config.topology``.

    Shapes (n = batch): ``obs[b]`` (n, obs_dims[b]); actions (n, sum(action_dims))
    with branches concatenated in ``config.branches`` order; values (n, n_critics);
    log-probs and entropies (n, n_branches).
    """

    def __init__(self, config: LearnerConfig) -> None:
        super().__init__()
        self.config = config
        self.branches = config.branches
        self.critics = config.critics
        last_actor = config.actor_hidden[-1] if config.actor_hidden else None
        last_critic = config.critic_hidden[-1] if config.critic_hidden else None
        self.actor_trunks = nn.ModuleDict(
            {
                b: mlp(config.obs_dims[b], config.actor_hidden, config.actor_activation)
                for b in self.branches
            }
        )
        self.critic_trunks = nn.ModuleDict(
            {
                c: mlp(self.critic_obs_dim(c), config.critic_hidden, config.critic_activation)
                for c in self.critics
            }
        )
        self.distributions = {
            b: DiagGaussianDistribution(config.action_dims[b]) for b in self.branches
        }
        heads, log_stds = {}, {}
        log_std_init = math.log(config.std_init)
        for b in self.branches:
            heads[b], log_stds[b] = self.distributions[b].proba_distribution_net(
                last_actor or config.obs_dims[b], log_std_init=log_std_init
            )
            log_stds[b].requires_grad_(config.std_mode == "learned")
        self.actor_heads = nn.ModuleDict(heads)
        for (
            b
        ) in self.branches:  # direct parameters come first in parameters(), as SB3's log_std does
            self.register_parameter(f"log_std_{b}", log_stds[b])
        self.critic_heads = nn.ModuleDict(
            {c: nn.Linear(last_critic or self.critic_obs_dim(c), 1) for c in self.critics}
        )
        init = ActorCriticPolicy.init_weights
        for module, gain in (
            (self.actor_trunks, np.sqrt(2)),
            (self.critic_trunks, np.sqrt(2)),
            (self.actor_heads, 0.01),
            (self.critic_heads, 1.0),
        ):
            module.apply(partial(init, gain=gain))
        for b in config.frozen_branches:
            for p in self.actor_parameters(b):
                p.requires_grad_(False)

    # ----------------------------------------------------------------- structure

    def log_std(self, branch: str) -> nn.Parameter:
        """(action_dims[branch],) log of the branch's action std."""
        return getattr(self, f"log_std_{branch}")

    def critic_obs_dim(self, critic: str) -> int:
        if critic == "unified":
            return sum(self.config.obs_dims[b] for b in self.branches)
        return self.config.obs_dims[critic]

    def actor_parameters(self, branch: str) -> list[nn.Parameter]:
        """The branch's actor: trunk, head and log-std (in registration order)."""
        return [
            *self.actor_trunks[branch].parameters(),
            *self.actor_heads[branch].parameters(),
            self.log_std(branch),
        ]

    def critic_parameters(self, critic: str) -> list[nn.Parameter]:
        return [*self.critic_trunks[critic].parameters(), *self.critic_heads[critic].parameters()]

    def action_slices(self) -> dict[str, slice]:
        out, start = {}, 0
        for b in self.branches:
            out[b] = slice(start, start + self.config.action_dims[b])
            start += self.config.action_dims[b]
        return out

    def set_std(self, std: float) -> None:
        """Overwrite every non-frozen branch's log-std (the paper's schedule)."""
        with th.no_grad():
            for b in self.branches:
                if b not in self.config.frozen_branches:
                    self.log_std(b).fill_(math.log(std))

    def action_std(self) -> float:
        """Mean std over all action dims."""
        return float(th.cat([self.log_std(b).detach().exp() for b in self.branches]).mean())

    # ----------------------------------------------------------------- forward

    def _critic_input(self, critic: str, obs: ObsDict) -> th.Tensor:
        if critic == "unified":
            return th.cat([obs[b].float() for b in self.branches], dim=1)
        return obs[critic].float()

    def predict_values(self, obs: ObsDict) -> th.Tensor:
        """(n, n_critics)."""
        return th.cat(
            [
                self.critic_heads[c](self.critic_trunks[c](self._critic_input(c, obs)))
                for c in self.critics
            ],
            dim=1,
        )

    def branch_distribution(self, branch: str, obs: ObsDict) -> DiagGaussianDistribution:
        mean = self.actor_heads[branch](self.actor_trunks[branch](obs[branch].float()))
        return self.distributions[branch].proba_distribution(mean, self.log_std(branch))

    def forward(
        self, obs: ObsDict, deterministic: bool = False
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Sample: actions (n, A), values (n, n_critics), log-probs (n, n_branches)."""
        values = self.predict_values(obs)
        actions, log_probs = [], []
        for b in self.branches:
            dist = self.branch_distribution(b, obs)
            a = dist.get_actions(deterministic=deterministic)
            actions.append(a)
            log_probs.append(dist.log_prob(a))
        return th.cat(actions, dim=1), values, th.stack(log_probs, dim=1)

    def act(self, obs: ObsDict) -> th.Tensor:
        """Deterministic actions (n, A): each actor's mean."""
        return th.cat(
            [self.actor_heads[b](self.actor_trunks[b](obs[b].float())) for b in self.branches],
            dim=1,
        )

    def evaluate_actions(
        self, obs: ObsDict, actions: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """values (n, n_critics), log-probs (n, n_branches), entropies (n, n_branches)."""
        values = self.predict_values(obs)
        log_probs, entropies = [], []
        for b, sl in self.action_slices().items():
            dist = self.branch_distribution(b, obs)
            log_probs.append(dist.log_prob(actions[:, sl]))
            entropy = dist.entropy()
            assert entropy is not None  # a diagonal Gaussian has a closed form
            entropies.append(entropy)
        return values, th.stack(log_probs, dim=1), th.stack(entropies, dim=1)

    def set_training_mode(self, mode: bool) -> None:
        self.train(mode)
