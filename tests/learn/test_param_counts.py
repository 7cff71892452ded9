"""The record's parameter counts (``derived.*_params``) are what the built networks hold.

Resolution computes the counts by formula (``spec.resolve.mlp_params``); here they are
checked against ``numel()`` of the module the learner actually builds from the record, so a
change of either side that the other does not follow fails.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.config import learner_config_from_run
from ablate.learn.ppo import optimizer_groups
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec

CASES: dict[str, dict[str, Any]] = {
    "default": {},
    "unified": {"critic": {"topology": "unified"}},
    "multi_head": {"critic": {"topology": "multi_head"}},
    "learned_std": {"actor": {"std": {"mode": "learned"}}},
    "other_widths": {
        "actor": {"network": {"hidden": [64, 32, 16]}},
        "critic": {"network": {"hidden": [48]}},
    },
    "other_widths_unified": {
        "actor": {"network": {"hidden": [64, 32, 16]}},
        "critic": {"network": {"hidden": [48]}, "topology": "unified"},
    },
    "unapplied_extras": {"actions": {"arm": {"extra_unapplied": 7}}},
}


def _trainable(params: Any) -> int:
    return sum(p.numel() for p in params if p.requires_grad)


def _check(spec: dict[str, Any]) -> None:
    config = resolve(RunSpec.model_validate(spec))
    policy = MultiBranchActorCritic(learner_config_from_run(config), seed=0)
    d = config.derived
    per_branch = config.critic.topology == "per_branch"
    for branch, dims in (("loco", d.loco), ("arm", d.arm)):
        assert dims.actor_params == _trainable(policy.actor_parameters(branch)), branch
        # a branch's own critic: its trunk and its value head
        built_critic = _trainable(policy.critic_parameters(branch)) if per_branch else 0
        assert dims.critic_params == built_critic, branch
    # one trunk on the concatenated observations and every value head on it
    built_shared = 0
    if not per_branch:
        built_shared = _trainable(policy.critic_trunks.parameters())
        built_shared += _trainable(policy.critic_heads.parameters())
    assert d.unified_critic_params == built_shared
    # nothing trainable in the module is left out of the record's counts
    counted = sum(b.actor_params + b.critic_params for b in (d.loco, d.arm))
    assert _trainable(policy.parameters()) == counted + d.unified_critic_params
    # and the optimisers the learner builds train exactly those parameters, each once
    groups = optimizer_groups(policy, learner_config_from_run(config))
    in_groups = [p for params in groups.values() for p in params]
    assert len({id(p) for p in in_groups}) == len(in_groups)
    assert sum(p.numel() for p in in_groups) == counted + d.unified_critic_params


@pytest.mark.parametrize("case", sorted(CASES))
def test_record_parameter_counts_match_the_built_network_humanoid(case: str) -> None:
    _check(CASES[case])


@pytest.mark.parametrize("case", ["default", "unified", "multi_head", "unapplied_extras"])
def test_record_parameter_counts_match_the_built_network_g1(case: str, g1_mjcf: Path) -> None:
    _check({**CASES[case], "robot": {"name": "unitree_g1_23dof", "mjcf": str(g1_mjcf)}})
