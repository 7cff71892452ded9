"""Initial weights by name: a module's start depends on the seed and its name, nothing else."""

from __future__ import annotations

import pytest

from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.config import LearnerConfig
from ablate.learn.seeding import module_digests
from tests.learn.helpers import small_learner, with_fields

BASE = small_learner(hidden=(16, 16), std_mode="scheduled")


def _digests(config: LearnerConfig, seed: int = 1) -> dict[str, str]:
    return module_digests(MultiBranchActorCritic(config, seed).named_modules_params())


@pytest.mark.parametrize("topology", ["unified", "multi_head"])
def test_actors_start_identical_whatever_the_critic(topology: str) -> None:
    per_branch = _digests(BASE)
    other = _digests(with_fields(BASE, topology=topology, critic_hidden=(64,)))
    for actor in ("actor.loco", "actor.arm"):
        assert other[actor] == per_branch[actor]


def test_a_module_does_not_depend_on_the_modules_built_before_it() -> None:
    # a bigger loco actor is built before the arm actor and every critic
    wider = _digests(with_fields(BASE, obs_dims={"loco": 30, "arm": 5}))
    base = _digests(BASE)
    assert wider["actor.loco"] != base["actor.loco"]
    assert wider["actor.arm"] == base["actor.arm"]
    assert wider["critic.trunk.arm"] == base["critic.trunk.arm"]
    assert wider["critic.head.loco"] == base["critic.head.loco"]


def test_shared_trunk_is_the_same_module_under_unified_and_multi_head() -> None:
    unified = _digests(with_fields(BASE, topology="unified"))
    multi = _digests(with_fields(BASE, topology="multi_head"))
    assert unified["critic.trunk.unified"] == multi["critic.trunk.unified"]
    assert "critic.head.unified" in unified and "critic.head.loco" in multi


def test_the_seed_changes_every_module() -> None:
    a, b = _digests(BASE, seed=1), _digests(BASE, seed=2)
    assert a.keys() == b.keys()
    assert all(a[m] != b[m] for m in a)


@pytest.mark.parametrize("topology", ["unified", "per_branch", "multi_head"])
@pytest.mark.parametrize("split", ["shared", "per_branch", "per_network"])
def test_the_learner_builds_what_derived_learner_says(topology: str, split: str) -> None:
    from ablate.learn.config import learner_config_from_run
    from ablate.learn.ppo import optimizer_groups
    from ablate.spec.resolve import resolve
    from ablate.spec.schema import RunSpec

    config = resolve(
        RunSpec.model_validate(
            {
                "seed": 1,
                "critic": {"topology": topology, "network": {"hidden": [8]}},
                "actor": {"network": {"hidden": [8]}},
                "optimizer": {"split": split},
                "budget": {"n_envs": 2},
                "ppo": {"minibatch_size": 8},
            }
        )
    )
    learner = config.derived.learner
    policy = MultiBranchActorCritic(learner_config_from_run(config), seed=1)
    assert policy.critics == tuple(h.name for h in learner.critics)
    for h in learner.critics:
        assert policy.config.head_network(h.name) == h.network
        assert policy.network_obs_dim(h.network) == h.obs
    groups = optimizer_groups(policy, learner_config_from_run(config))
    modules = policy.named_modules_params()
    for g in learner.optimizer_groups:
        ids = {id(p) for m in g.modules for p in modules[m] if p.requires_grad}
        assert {id(p) for p in groups[g.name]} == ids
    assert list(groups) == [g.name for g in learner.optimizer_groups]
    n_params = sum(p.numel() for c in policy.critics for p in policy.critic_heads[c].parameters())
    n_params += sum(p.numel() for p in policy.critic_trunks.parameters())
    d = config.derived
    assert n_params == d.unified_critic_params + d.loco.critic_params + d.arm.critic_params
