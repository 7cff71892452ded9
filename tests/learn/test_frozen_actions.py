"""transfer.frozen_actions: a frozen branch that acts on its mean changes exactly that branch's
actions, and PPO's ratio, entropy and clip statistics then come from the branches that sample."""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces

from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.buffer import MultiCriticSamples
from ablate.learn.config import LearnerConfig, learner_config_from_run
from ablate.learn.ppo import MultiCriticPPO, ppo_losses
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec
from tests.learn.helpers import small_learner

B = 32
LOCO, ARM = slice(0, 4), slice(4, 7)  # small_learner's action layout


def _pair(**fields: object) -> tuple[LearnerConfig, LearnerConfig]:
    """The same learner with a frozen loco branch that samples, and one that acts on its mean."""
    sampled = small_learner(frozen_branches=("loco",), **fields)
    meaned = small_learner(frozen_branches=("loco",), mean_action_branches=("loco",), **fields)
    return sampled, meaned


def _obs(config: LearnerConfig) -> dict[str, th.Tensor]:
    g = th.Generator().manual_seed(3)
    return {b: th.randn(B, config.obs_dims[b], generator=g) for b in config.branches}


def test_the_field_changes_the_actions_exactly_on_the_frozen_branch() -> None:
    sampled, meaned = _pair()
    pol_s, pol_m = MultiBranchActorCritic(sampled, seed=0), MultiBranchActorCritic(meaned, seed=0)
    obs = _obs(sampled)
    means = pol_m.act(obs).detach()
    assert th.equal(means, pol_s.act(obs).detach())  # the same actors, the same means
    with th.no_grad():
        th.manual_seed(1)
        a_s, v_s, lp_s = pol_s(obs)
        th.manual_seed(1)
        a_m, v_m, lp_m = pol_m(obs)
    assert th.equal(a_m[:, LOCO], means[:, LOCO])  # mean: exactly the actor's mean
    assert not th.allclose(a_s[:, LOCO], means[:, LOCO])  # sample: the std-0.05-like noise
    assert not th.allclose(a_m[:, ARM], means[:, ARM])  # the arm still samples
    assert th.equal(v_s, v_m)
    # a mean-acting branch has no log-prob; the sampling one keeps its own
    assert th.equal(lp_m[:, 0], th.zeros(B))
    arm = pol_m.branch_distribution("arm", obs)
    assert th.equal(lp_m[:, 1], arm.log_prob(a_m[:, ARM]))
    _, lp_eval, ent_eval = pol_m.evaluate_actions(obs, a_m)
    assert th.equal(lp_eval[:, 0], th.zeros(B)) and th.equal(ent_eval[:, 0], th.zeros(B))
    assert th.equal(lp_eval[:, 1], lp_m[:, 1])


def _data(policy: MultiBranchActorCritic, config: LearnerConfig) -> MultiCriticSamples:
    """A minibatch rolled out by ``policy``, its arm's old log-probs moved (ratios away from 1)."""
    obs = _obs(config)
    th.manual_seed(2)
    with th.no_grad():
        actions, values, log_probs = policy(obs)
    c = config.n_critics
    g = th.Generator().manual_seed(4)
    old = log_probs.clone()
    old[:, 1] += 0.3 * th.randn(B, generator=g)
    return MultiCriticSamples(
        observations=obs,
        actions=actions,
        old_values=values,
        old_log_prob=old,
        advantages=th.randn(B, c, generator=g),
        returns=th.randn(B, c, generator=g),
    )


def _arm_grads(policy: MultiBranchActorCritic, loss: th.Tensor) -> list[th.Tensor]:
    policy.zero_grad(set_to_none=True)
    loss.backward()
    return [p.grad.clone() for p in policy.actor_parameters("arm") if p.grad is not None]


def test_the_joint_ratio_is_the_sampling_branchs_alone() -> None:
    """Joint ratio: the mean-acting branch is no factor. A sampling frozen branch whose
    stored log-prob is its current one (ratio 1) gives the same loss and arm gradient."""
    sampled, meaned = _pair(ratio="joint", topology="unified")
    pol_s, pol_m = MultiBranchActorCritic(sampled, seed=0), MultiBranchActorCritic(meaned, seed=0)
    data = _data(pol_m, meaned)
    assert th.equal(data.old_log_prob[:, 0], th.zeros(B))
    _, lp_loco, ent_loco = pol_s.evaluate_actions(data.observations, data.actions)
    old_s = data.old_log_prob.clone()
    old_s[:, 0] = lp_loco[:, 0].detach()
    data_s = MultiCriticSamples(**{**vars(data), "old_log_prob": old_s})
    loss_m, parts_m = ppo_losses(pol_m, meaned, data)
    loss_s, parts_s = ppo_losses(pol_s, sampled, data_s)
    for name in parts_m.policy:
        assert th.allclose(parts_m.policy[name], parts_s.policy[name], atol=1e-6)
    assert th.allclose(parts_m.approx_kl, parts_s.approx_kl, atol=1e-6)
    # the entropy bonus counts the sampling branch only
    assert th.allclose(parts_m.entropy, parts_s.entropy - ent_loco[:, 0].mean(), atol=1e-5)
    # the arm's policy gradient is the same (the entropy term adds nothing there: scheduled
    # std is off here, but the loco entropy has no arm parameter in it either way)
    g_m = _arm_grads(pol_m, parts_m.policy["unified"])
    g_s = _arm_grads(pol_s, parts_s.policy["unified"])
    assert len(g_m) == len(g_s) > 0
    for a, b in zip(g_m, g_s, strict=True):
        assert th.allclose(a, b, atol=1e-6)


def test_per_branch_ratios_leave_the_mean_acting_branch_out() -> None:
    sampled, meaned = _pair(ratio="per_branch")
    pol_s, pol_m = MultiBranchActorCritic(sampled, seed=0), MultiBranchActorCritic(meaned, seed=0)
    data = _data(pol_m, meaned)
    _, parts_m = ppo_losses(pol_m, meaned, data)
    _, parts_s = ppo_losses(pol_s, sampled, data)
    assert list(parts_m.policy) == ["arm"] and list(parts_s.policy) == ["loco", "arm"]
    assert th.equal(parts_m.policy["arm"], parts_s.policy["arm"])
    # the loco surrogate of a sampling frozen branch reaches no parameter; the arm's does
    g = _arm_grads(pol_m, parts_m.policy["arm"])
    assert any(bool(x.abs().sum() > 0) for x in g)


def test_the_rollout_stores_the_means_and_no_log_prob() -> None:
    _, meaned = _pair()
    obs_space = spaces.Dict(
        {b: spaces.Box(-np.inf, np.inf, (meaned.obs_dims[b],), np.float32) for b in meaned.branches}
    )
    act_space = spaces.Box(-10.0, 10.0, (7,), np.float32)
    ppo = MultiCriticPPO(meaned, obs_space, act_space, n_envs=B, seed=1)
    obs = {b: v.numpy() for b, v in _obs(meaned).items()}
    actions = ppo.act(obs)
    means = ppo.policy.act({b: th.as_tensor(v) for b, v in obs.items()}).detach().numpy()
    assert np.array_equal(actions[:, LOCO], means[:, LOCO])
    ppo.buffer.log_probs[:] = 1.0  # so a stored 0 is the step's, not the buffer's start
    ppo.process_env_step(np.zeros((B, 2), np.float32), np.zeros(B, bool), [{} for _ in range(B)])
    assert np.array_equal(ppo.buffer.log_probs[0, :, 0], np.zeros(B))
    assert not np.any(ppo.buffer.log_probs[0, :, 1] == 0.0)


def test_the_learner_reads_frozen_actions_from_the_record(tmp_path) -> None:  # noqa: ANN001
    checkpoint = tmp_path / "parent.safetensors"
    checkpoint.write_bytes(b"weights")

    def learner(**transfer: object) -> LearnerConfig:
        t = {"branch": "loco", "checkpoint": str(checkpoint), **transfer}
        return learner_config_from_run(resolve(RunSpec.model_validate({"transfer": [t]})))

    assert learner().mean_action_branches == ()  # sample: today's behaviour
    assert learner(frozen_actions="mean").mean_action_branches == ("loco",)
    assert learner(frozen_actions="mean").frozen_branches == ("loco",)
