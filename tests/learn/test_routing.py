"""Each factor changes exactly what it claims: which parameters a loss reaches, how clipping is scoped."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch as th

from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.buffer import MultiCriticSamples
from ablate.learn.config import LearnerConfig
from ablate.learn.ppo import clip_gradients, optimizer_groups, ppo_losses, value_clip_width
from tests.learn.helpers import small_learner, with_fields

BASE = small_learner(minibatch_size=32)
B = 32


def _config(base: LearnerConfig = BASE, **fields: Any) -> LearnerConfig:
    return with_fields(base, **fields)


def _setup(**fields: Any) -> tuple[LearnerConfig, MultiBranchActorCritic, MultiCriticSamples]:
    th.manual_seed(0)
    config = _config(**fields)
    policy = MultiBranchActorCritic(config, seed=0)
    obs = {b: th.randn(B, config.obs_dims[b]) for b in config.branches}
    with th.no_grad():
        actions, values, log_probs = policy(obs)
    c = config.n_critics
    data = MultiCriticSamples(
        observations=obs,
        actions=actions,
        old_values=values + 0.05 * th.randn(B, c),
        old_log_prob=log_probs + 0.3 * th.randn(B, len(config.branches)),  # ratios away from 1
        advantages=th.randn(B, c),
        returns=th.randn(B, c),
    )
    return config, policy, data


def _reached(policy: MultiBranchActorCritic, loss: th.Tensor) -> dict[str, bool]:
    """Which modules get a non-zero gradient from ``loss``."""
    policy.zero_grad(set_to_none=True)
    loss.backward(retain_graph=True)
    out = {}
    for b in policy.branches:
        out[f"actor/{b}"] = any(
            p.grad is not None and bool(p.grad.abs().sum() > 0) for p in policy.actor_parameters(b)
        )
    for c in policy.critics:
        out[f"critic/{c}"] = any(
            p.grad is not None and bool(p.grad.abs().sum() > 0) for p in policy.critic_parameters(c)
        )
    return out


def test_per_branch_ratio_keeps_each_surrogate_on_its_actor() -> None:
    config, policy, data = _setup(ratio="per_branch", topology="per_branch")
    _, parts = ppo_losses(policy, config, data)
    assert _reached(policy, parts.policy["loco"]) == {
        "actor/loco": True,
        "actor/arm": False,
        "critic/loco": False,
        "critic/arm": False,
    }
    assert _reached(policy, parts.policy["arm"]) == {
        "actor/loco": False,
        "actor/arm": True,
        "critic/loco": False,
        "critic/arm": False,
    }


def test_joint_ratio_couples_the_actors() -> None:
    config, policy, data = _setup(ratio="joint", topology="per_branch")
    _, parts = ppo_losses(policy, config, data)
    assert set(parts.policy) == {"loco", "arm"}  # one surrogate per critic advantage
    reached = _reached(policy, parts.policy["loco"])
    assert reached["actor/loco"] and reached["actor/arm"]
    assert not reached["critic/loco"] and not reached["critic/arm"]


def test_unified_critic_with_per_branch_ratio_shares_one_advantage() -> None:
    config, policy, data = _setup(ratio="per_branch", topology="unified")
    _, parts = ppo_losses(policy, config, data)
    assert _reached(policy, parts.policy["arm"]) == {
        "actor/loco": False,
        "actor/arm": True,
        "critic/unified": False,
    }
    # the same surrogate, recomputed with the unified advantage, is the arm's term
    _, lp, _ = policy.evaluate_actions(data.observations, data.actions)
    ratio = th.exp(lp[:, 1] - data.old_log_prob[:, 1])
    adv = data.advantages[:, 0]
    adv = (
        (adv - adv.mean()) / (adv.std() + 1e-8)
        if config.ppo.advantage_normalization == "per_minibatch"
        else adv
    )
    expected = -th.min(adv * ratio, adv * th.clamp(ratio, 0.8, 1.2)).mean()
    assert th.allclose(parts.policy["arm"], expected)


@pytest.mark.parametrize("topology", ["per_branch", "unified"])
def test_value_losses_reach_only_their_critic(topology: str) -> None:
    config, policy, data = _setup(topology=topology)
    _, parts = ppo_losses(policy, config, data)
    for critic, loss in parts.value.items():
        reached = _reached(policy, loss)
        assert [k for k, v in reached.items() if v] == [f"critic/{critic}"]


def test_summed_routing_and_by_branch_routing_matrices() -> None:
    assert _config(topology="per_branch").routing_matrix() == [
        [1.0, 0.0],
        [0.0, 1.0],
    ]
    assert _config(reward_routing="summed").routing_matrix() == [
        [1.0, 1.0],
        [1.0, 1.0],
    ]
    assert _config(topology="unified").routing_matrix() == [[1.0, 1.0]]


def test_split_optimizer_groups_partition_the_trainable_parameters() -> None:
    _, policy, _ = _setup(split="per_branch", topology="per_branch")
    config = _config(split="per_branch", topology="per_branch")
    groups = optimizer_groups(policy, config)
    assert set(groups) == {"loco", "arm"}
    ids = {k: {id(p) for p in v} for k, v in groups.items()}
    assert ids["loco"] == {
        id(p) for p in policy.actor_parameters("loco") + policy.critic_parameters("loco")
    }
    assert ids["arm"] == {
        id(p) for p in policy.actor_parameters("arm") + policy.critic_parameters("arm")
    }
    unified = _config(config, topology="unified")
    # the paper's S6s grouping: a unified critic serves both branches, so it is its own group
    assert set(optimizer_groups(MultiBranchActorCritic(unified, seed=0), unified)) == {
        "loco",
        "arm",
        "critic",
    }
    shared = _config(config, split="shared")
    assert set(optimizer_groups(policy, shared)) == {"all"}


@pytest.mark.parametrize("topology", ["unified", "per_branch", "multi_head"])
def test_per_network_groups_hold_each_actor_alone_whatever_the_critic(topology: str) -> None:
    config, policy, _ = _setup(split="per_network", topology=topology)
    ids = {k: {id(p) for p in v} for k, v in optimizer_groups(policy, config).items()}
    for b in config.branches:
        assert ids[f"actor.{b}"] == {id(p) for p in policy.actor_parameters(b)}
    critic_ids = set().union(*(ids[f"critic.{n}"] for n in config.critic_networks))
    assert critic_ids == {id(p) for c in config.critics for p in policy.critic_parameters(c)}
    assert len(ids) == len(config.branches) + len(config.critic_networks)


@pytest.mark.parametrize("split", ["shared", "per_branch", "per_network"])
def test_split_optimizer_scopes_gradient_clipping(split: str) -> None:
    """A huge arm loss shrinks the loco gradients only when one optimiser clips them together."""
    config, policy, data = _setup(
        split=split, topology="per_branch", ratio="per_branch", max_grad_norm=0.5
    )
    groups = optimizer_groups(policy, config)
    clipped_loco = []
    for arm_scale in (1.0, 1e4):
        _, parts = ppo_losses(policy, config, data)
        loss = (
            parts.policy["loco"]
            + parts.value["loco"]
            + arm_scale * (parts.policy["arm"] + parts.value["arm"])
        )
        policy.zero_grad(set_to_none=True)
        loss.backward()
        clip_gradients(groups, config.ppo.max_grad_norm)
        clipped_loco.append(
            th.cat(
                [p.grad.flatten() for p in policy.actor_parameters("loco") if p.grad is not None]
            )
        )
    if split in ("per_branch", "per_network"):
        assert th.equal(clipped_loco[0], clipped_loco[1])
    else:
        assert clipped_loco[1].norm() < 0.01 * clipped_loco[0].norm()


def test_scheduled_std_is_not_trained_and_frozen_actor_is_in_no_group() -> None:
    config = _config(std_mode="scheduled", frozen_branches=("loco",))
    policy = MultiBranchActorCritic(config, seed=0)
    trainable = {id(p) for ps in optimizer_groups(policy, config).values() for p in ps}
    assert not any(id(p) in trainable for p in policy.actor_parameters("loco"))
    assert id(policy.log_std("arm")) not in trainable
    assert all(
        id(p) in trainable for p in policy.actor_parameters("arm") if p is not policy.log_std("arm")
    )


def test_value_clip_width_per_head_scales_the_clip() -> None:
    config, policy, data = _setup(topology="per_branch", value_clip=0.2)
    _, absolute = ppo_losses(policy, config, data)
    wide = th.full((config.n_critics,), 1e6)
    _, unclipped = ppo_losses(policy, config, data, value_clip_width=wide)
    _, off = ppo_losses(policy, _config(config, value_clip=None), data)
    for c in config.critics:
        assert float(unclipped.value_clip_fraction[c]) == 0.0
        assert th.equal(unclipped.value[c], off.value[c])
    # old values sit 0.05 * N(0, 1) from the predictions: 0.2 binds on few, 1e-4 on all
    narrow = th.tensor([1e-4, 1e6])
    _, per_head = ppo_losses(policy, config, data, value_clip_width=narrow)
    assert float(per_head.value_clip_fraction["loco"]) == 1.0
    assert float(per_head.value_clip_fraction["arm"]) == 0.0
    assert float(absolute.value_clip_fraction["loco"]) < 0.1


def test_return_std_width_is_value_clip_times_each_heads_return_std() -> None:
    config = _config(value_clip=0.2, value_clip_scale="return_std")
    returns = np.stack([np.arange(8.0), 100.0 * np.arange(8.0)], axis=1).reshape(4, 2, 2)
    width = value_clip_width(config, returns)
    assert width is not None
    std = np.arange(8.0).std()
    np.testing.assert_allclose(width.numpy(), [0.2 * std, 20.0 * std], rtol=1e-6)
    assert value_clip_width(_config(config, value_clip_scale="absolute"), returns) is None
    assert value_clip_width(_config(config, value_clip=None), returns) is None
