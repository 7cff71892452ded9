"""Branch actors and critics by topology, in one module.

One actor per branch sees only its branch's observations and emits its branch's
actions through SB3's :class:`DiagGaussianDistribution`. Critics follow
``topology`` (``ablate.spec.structure`` names them): ``unified`` is one trunk on the
concatenated observations with one value head; ``multi_head`` the same trunk with one
value head per branch; ``per_branch`` one trunk and head per branch on its own
observations.

Layout mirrors SB3's ``ActorCriticPolicy`` on purpose: log-stds as direct parameters
(first in ``parameters()``, like SB3's), actor trunks, critic trunks, actor heads, value
heads, with SB3's orthogonal gains (sqrt 2 / 0.01 / 1). The weights are drawn per named
module (``actor.<branch>``, ``critic.trunk.<network>``, ``critic.head.<head>``), each
from its own generator seeded by the run seed and the name (``ablate.learn.seeding``),
so a module's start does not depend on which other modules are built. The parity test
initialises SB3's peer by the same rule and then checks the rollout and update are
bit-identical.
"""

from __future__ import annotations

import math

import torch as th
from stable_baselines3.common.distributions import DiagGaussianDistribution
from torch import nn

from ablate.learn import seeding
from ablate.learn.config import LearnerConfig
from ablate.spec import structure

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
    """Actors per branch, critics per ``config.critic.topology``.

    Shapes (n = batch): ``obs[b]`` (n, obs_dims[b]); actions (n, sum(action_dims))
    with branches concatenated in ``config.branches`` order; values (n, n_critics);
    log-probs and entropies (n, n_branches).

    A branch in ``config.mean_action_branches`` (frozen, ``frozen_actions: mean``) acts on
    its mean in :meth:`forward` and draws nothing from torch's stream; its log-prob and
    entropy columns are 0 there and in :meth:`evaluate_actions`, so it adds no factor to a
    joint ratio and nothing to the entropy bonus: the rollout's policy is deterministic in
    that branch, and the log-density of a point mass is no number PPO should see.
    """

    def __init__(self, config: LearnerConfig, seed: int) -> None:
        super().__init__()
        self.config = config
        self.branches = config.branches
        self.critics = config.critics
        actor_net, critic_net = config.actor.network, config.critic.network
        last_actor = actor_net.hidden[-1] if actor_net.hidden else None
        last_critic = critic_net.hidden[-1] if critic_net.hidden else None
        self.actor_trunks = nn.ModuleDict(
            {
                b: mlp(config.obs_dims[b], actor_net.hidden, actor_net.activation)
                for b in self.branches
            }
        )
        self.critic_trunks = nn.ModuleDict(
            {
                n: mlp(self.network_obs_dim(n), critic_net.hidden, critic_net.activation)
                for n in config.critic_networks
            }
        )
        self.distributions = {
            b: DiagGaussianDistribution(config.action_dims[b]) for b in self.branches
        }
        heads, log_stds = {}, {}
        log_std_init = math.log(config.actor.std.init)
        for b in self.branches:
            heads[b], log_stds[b] = self.distributions[b].proba_distribution_net(
                last_actor or config.obs_dims[b], log_std_init=log_std_init
            )
            log_stds[b].requires_grad_(config.actor.std.mode == "learned")
        self.actor_heads = nn.ModuleDict(heads)
        for b in self.branches:  # direct parameters come first in parameters(), as SB3's log_std
            self.register_parameter(f"log_std_{b}", log_stds[b])
        self.critic_heads = nn.ModuleDict(
            {
                c: nn.Linear(last_critic or self.network_obs_dim(config.head_network(c)), 1)
                for c in self.critics
            }
        )
        gains = structure.INIT_GAINS
        for b in self.branches:
            seeding.init_module(
                structure.actor_module(b),
                [
                    (self.actor_trunks[b], gains["trunk"]),
                    (self.actor_heads[b], gains["actor_head"]),
                ],
                seed,
            )
        for n in config.critic_networks:
            seeding.init_module(
                structure.trunk_module(n), [(self.critic_trunks[n], gains["trunk"])], seed
            )
        for c in self.critics:
            seeding.init_module(
                structure.head_module(c), [(self.critic_heads[c], gains["value_head"])], seed
            )
        for b in config.frozen_branches:
            for p in self.actor_parameters(b):
                p.requires_grad_(False)
        self.mean_action_branches = frozenset(config.mean_action_branches)
        assert self.mean_action_branches <= set(config.frozen_branches), (
            "only a frozen branch acts on its mean"
        )

    # ----------------------------------------------------------------- structure

    def log_std(self, branch: str) -> nn.Parameter:
        """(action_dims[branch],) log of the branch's action std."""
        return getattr(self, f"log_std_{branch}")

    def network_obs_dim(self, network: str) -> int:
        if network == structure.UNIFIED:
            return sum(self.config.obs_dims[b] for b in self.branches)
        return self.config.obs_dims[network]

    def actor_parameters(self, branch: str) -> list[nn.Parameter]:
        """The branch's actor: trunk, head and log-std (in registration order)."""
        return [
            *self.actor_trunks[branch].parameters(),
            *self.actor_heads[branch].parameters(),
            self.log_std(branch),
        ]

    def critic_parameters(self, head: str) -> list[nn.Parameter]:
        """A value head and the trunk it sits on (a shared trunk is in every head's list)."""
        network = self.config.head_network(head)
        return [*self.critic_trunks[network].parameters(), *self.critic_heads[head].parameters()]

    def named_modules_params(self) -> dict[str, list[nn.Parameter]]:
        """Module name (``ablate.spec.structure``) -> its parameters, in registration order."""
        out = {structure.actor_module(b): self.actor_parameters(b) for b in self.branches}
        for n in self.config.critic_networks:
            out[structure.trunk_module(n)] = list(self.critic_trunks[n].parameters())
        for c in self.critics:
            out[structure.head_module(c)] = list(self.critic_heads[c].parameters())
        return out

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

    def _network_input(self, network: str, obs: ObsDict) -> th.Tensor:
        if network == structure.UNIFIED:
            return th.cat([obs[b].float() for b in self.branches], dim=1)
        return obs[network].float()

    def predict_values(self, obs: ObsDict) -> th.Tensor:
        """(n, n_critics): each value head on its trunk's features (a shared trunk runs once)."""
        features = {
            n: self.critic_trunks[n](self._network_input(n, obs))
            for n in self.config.critic_networks
        }
        return th.cat(
            [self.critic_heads[c](features[self.config.head_network(c)]) for c in self.critics],
            dim=1,
        )

    def branch_distribution(self, branch: str, obs: ObsDict) -> DiagGaussianDistribution:
        mean = self.actor_heads[branch](self.actor_trunks[branch](obs[branch].float()))
        return self.distributions[branch].proba_distribution(mean, self.log_std(branch))

    def forward(
        self, obs: ObsDict, deterministic: bool = False
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Sample: actions (n, A), values (n, n_critics), log-probs (n, n_branches).

        A mean-acting branch gives its mean and a log-prob of 0 (see the class docstring).
        """
        values = self.predict_values(obs)
        actions, log_probs = [], []
        for b in self.branches:
            dist = self.branch_distribution(b, obs)
            if b in self.mean_action_branches:
                a = dist.mode()
                actions.append(a)
                log_probs.append(th.zeros(a.shape[0], dtype=a.dtype, device=a.device))
                continue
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
        """values (n, n_critics), log-probs (n, n_branches), entropies (n, n_branches).

        A mean-acting branch's columns are 0, as :meth:`forward` stored them.
        """
        values = self.predict_values(obs)
        log_probs, entropies = [], []
        for b, sl in self.action_slices().items():
            if b in self.mean_action_branches:
                zero = th.zeros(actions.shape[0], dtype=values.dtype, device=values.device)
                log_probs.append(zero)
                entropies.append(zero)
                continue
            dist = self.branch_distribution(b, obs)
            log_probs.append(dist.log_prob(actions[:, sl]))
            entropy = dist.entropy()
            assert entropy is not None  # a diagonal Gaussian has a closed form
            entropies.append(entropy)
        return values, th.stack(log_probs, dim=1), th.stack(entropies, dim=1)

    def set_training_mode(self, mode: bool) -> None:
        self.train(mode)
