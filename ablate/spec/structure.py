"""The learner's effective structure: what the critic and optimiser fields imply, computed once.

``learner_structure(...)`` turns ``critic.topology``, ``critic.reward_routing``,
``optimizer.split`` and the PPO fields into the table the record shows in
``derived.learner`` (each value head's inputs, reward, served actors, normalisation,
clamp and value clip; the optimiser/clip groups). The learner (``ablate.learn``)
builds its networks, routing and optimiser groups from this same function, so what the
record says is what the code does. Pure Python, no torch.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from ablate.spec.schema import CriticHead, LearnerStructure, OptimizerGroup

UNIFIED = "unified"
# SB3's orthogonal-init gains (ActorCriticPolicy): trunks sqrt 2, action heads 0.01, value heads 1
INIT_GAINS = {"trunk": math.sqrt(2), "actor_head": 0.01, "value_head": 1.0}
ADVANTAGE_EPS = 1e-8  # SB3's, in the advantage normalisation's denominator
TARGET_KL_FACTOR = 1.5  # SB3's: an update stops once approx_kl > 1.5 x ppo.target_kl
INIT_SEEDING = "per_module: sha256(run seed, module name) seeds each module's own generator"


def actor_module(branch: str) -> str:
    return f"actor.{branch}"


def trunk_module(network: str) -> str:
    return f"critic.trunk.{network}"


def head_module(head: str) -> str:
    return f"critic.head.{head}"


def critic_networks(topology: str, branches: Sequence[str]) -> tuple[str, ...]:
    """Critic trunks: ``("unified",)`` on the concatenated observations, or one per branch."""
    return tuple(branches) if topology == "per_branch" else (UNIFIED,)


def critic_heads(topology: str, branches: Sequence[str]) -> tuple[str, ...]:
    """Value heads (the critic axis of the buffer): ``("unified",)`` or one per branch."""
    return (UNIFIED,) if topology == "unified" else tuple(branches)


def head_network(topology: str, head: str) -> str:
    return head if topology == "per_branch" else UNIFIED


def head_serves(topology: str, head: str, branches: Sequence[str]) -> tuple[str, ...]:
    """Actors whose surrogate uses this head's advantage (per-branch ratio)."""
    return tuple(branches) if head == UNIFIED else (head,)


def routing_matrix(
    topology: str, reward_routing: str, branches: Sequence[str]
) -> list[list[float]]:
    """(n_heads, n_branches): head reward = routing @ branch rewards."""
    n = len(branches)
    heads = critic_heads(topology, branches)
    if reward_routing == "summed" or topology == "unified":
        return [[1.0] * n for _ in heads]
    return [[1.0 if b == h else 0.0 for b in branches] for h in heads]


def optimizer_group_modules(
    topology: str, split: str, branches: Sequence[str]
) -> dict[str, tuple[str, ...]]:
    """Optimiser (and clip) group -> module names, in registration order within each group."""
    actors = [actor_module(b) for b in branches]
    networks = critic_networks(topology, branches)
    heads = critic_heads(topology, branches)
    trunks = [trunk_module(n) for n in networks]
    head_mods = [head_module(h) for h in heads]
    if split == "shared":
        return {"all": (*actors, *trunks, *head_mods)}
    if split == "per_network":
        groups: dict[str, tuple[str, ...]] = {actor_module(b): (actor_module(b),) for b in branches}
        for n in networks:
            on_it = [head_module(h) for h in heads if head_network(topology, h) == n]
            groups[f"critic.{n}"] = (trunk_module(n), *on_it)
        return groups
    # per_branch: a branch's group holds its actor and the critic modules only it uses
    users: dict[str, set[str]] = {}
    for h in heads:
        served = set(head_serves(topology, h, branches))
        users.setdefault(head_module(h), set()).update(served)
        users.setdefault(trunk_module(head_network(topology, h)), set()).update(served)
    groups = {}  # the same dict[str, tuple[str, ...]] as above
    for b in branches:
        own = [m for m in (*trunks, *head_mods) if users[m] == {b}]
        groups[b] = (actor_module(b), *own)
    shared = tuple(m for m in (*trunks, *head_mods) if len(users[m]) > 1)
    if shared:
        groups["critic"] = shared
    return groups


def _normalisation(scope: str) -> str:
    if scope == "none":
        return "none"
    return f"{scope.replace('_', ' ')}, over this head's advantages"


def _value_clip(value_clip: float | None, scale: str) -> str:
    if value_clip is None:
        return "none"
    if scale == "absolute":
        return f"{value_clip!r} absolute"
    return f"{value_clip!r} x return std"


def learner_structure(
    *,
    branches: Sequence[str],
    obs_dims: Mapping[str, int],
    topology: str,
    reward_routing: str,
    split: str,
    advantage_normalization: str,
    reward_clamp: tuple[float, float] | None,
    value_clip: float | None,
    value_clip_scale: str,
    max_grad_norm: float | None,
) -> LearnerStructure:
    routing = routing_matrix(topology, reward_routing, branches)
    heads = []
    for h, row in zip(critic_heads(topology, branches), routing, strict=True):
        network = head_network(topology, h)
        inputs = tuple(branches) if network == UNIFIED else (network,)
        heads.append(
            CriticHead(
                name=h,
                network=network,
                inputs=inputs,  # type: ignore[arg-type]
                obs=sum(obs_dims[b] for b in inputs),
                reward={b: w for b, w in zip(branches, row, strict=True)},
                serves=head_serves(topology, h, branches),  # type: ignore[arg-type]
                advantage_normalization=_normalisation(advantage_normalization),
                reward_clamp=reward_clamp,
                value_clip=_value_clip(value_clip, value_clip_scale),
            )
        )
    groups = optimizer_group_modules(topology, split, branches)
    return LearnerStructure(
        network="per_branch" if topology == "per_branch" else "shared",
        credit="summed" if topology == "unified" else "per_branch",
        critics=tuple(heads),
        optimizer_groups=tuple(OptimizerGroup(name=k, modules=v) for k, v in groups.items()),
        max_grad_norm=max_grad_norm,
        init_gains=dict(INIT_GAINS),
        init_seeding=INIT_SEEDING,
        advantage_eps=ADVANTAGE_EPS,
        target_kl_factor=TARGET_KL_FACTOR,
    )
