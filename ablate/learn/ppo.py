"""Multi-critic PPO: the algorithm, with the small public API a runner drives.

Per rollout step the runner calls :meth:`MultiCriticPPO.act` (sample actions for the
current observations) and, after stepping the env, :meth:`MultiCriticPPO.process_env_step`
(route the branch rewards to the critics, clamp, bootstrap timeouts, store the step); at the
rollout's end :meth:`MultiCriticPPO.compute_returns` (per-critic GAE, advantage
normalisation); then :meth:`MultiCriticPPO.update` (epochs over minibatches) returns
:class:`UpdateStats` and clears the buffer. The loop, its timing and its outputs belong to
``ablate.learn.runner``; this module owns the arithmetic the ablation changes (rsl_rl's
runner/algorithm split).

Surrogates: with ``ratio="per_branch"`` each actor b has ratio r_b and the advantage of its
critic (the one shared advantage under a unified critic); with ``ratio="joint"`` one ratio
r = exp(sum_b log r_b) multiplies each critic's advantage in its own clipped surrogate. A
frozen branch that acts on its mean (``frozen_actions: mean``) has no ratio: its log-prob
columns are 0 on both sides, so it is no factor of the joint ratio, and under per-branch
ratios it has no surrogate and no share of the clip fraction.
Total loss = sum of surrogates + ent_coef * (-mean of summed branch entropies)
+ vf_coef * sum of critic MSEs (:func:`ppo_losses`, pure; its parts are :class:`LossParts`).

With one branch and one critic every step is stable-baselines3's PPO arithmetic (its
rollout rules, GAE, minibatch draws, losses, clipping), which tests/learn/test_parity.py
checks bit for bit against SB3's own ``PPO``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch as th
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3.common.utils import explained_variance, set_random_seed

from ablate.learn import seeding
from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.buffer import MultiCriticRolloutBuffer, MultiCriticSamples
from ablate.learn.config import LearnerConfig
from ablate.learn.schedules import learning_rate_at, std_at
from ablate.spec import structure

ObsDict = Mapping[str, np.ndarray]


@dataclass(frozen=True)
class LossParts:
    """The parts of one minibatch's loss, each a 0-d tensor.

    ``policy`` and ``value`` keep their graphs (the routing tests backpropagate each alone);
    the rest are detached statistics.
    """

    policy: dict[
        str, th.Tensor
    ]  # surrogate -> loss: branch names (per-branch ratios), else critics
    value: dict[str, th.Tensor]  # critic -> MSE against its returns
    value_clip_fraction: dict[str, th.Tensor]  # critic -> share of samples the value clip holds
    entropy: th.Tensor  # mean over samples of the summed branch entropies
    approx_kl: th.Tensor  # of the joint ratio
    clip_fraction: th.Tensor  # share of ratios outside the clip range


@dataclass(frozen=True)
class UpdateStats:
    """One update: means over its minibatches, the rollout's explained variance, the state after."""

    policy_loss: dict[str, float]  # surrogate -> mean loss (names as in LossParts.policy)
    value_loss: dict[str, float]  # critic -> mean MSE
    value_clip_fraction: dict[str, float]  # critic -> mean share held by the value clip
    explained_variance: dict[str, float]  # critic -> of the rollout's values; NaN if undefined
    entropy: float
    approx_kl: float
    clip_fraction: float
    learning_rate: float  # the optimisers' rate during the update
    action_std: float  # mean over action dims, after the update
    finite: bool  # False: a loss or a parameter went non-finite and the update stopped there


def optimizer_groups(
    policy: MultiBranchActorCritic, config: LearnerConfig
) -> dict[str, list[th.nn.Parameter]]:
    """Trainable parameters per optimiser (and clip group), each list in registration order.

    The groups are ``config.optimizer_group_modules()`` (what ``derived.learner`` lists):
    shared: "all"; per_network: one per actor and one per critic network; per_branch: one
    per branch with the critic modules only it uses, plus "critic" for shared ones.
    Frozen parameters are in no group; a group left empty is dropped.
    """
    trainable = [p for p in policy.parameters() if p.requires_grad]
    by_module = policy.named_modules_params()
    groups = {}
    for name, modules in config.optimizer_group_modules().items():
        ids = {id(p) for m in modules for p in by_module[m]}
        groups[name] = [p for p in trainable if id(p) in ids]
    return {k: v for k, v in groups.items() if v}


def build_optimizers(
    groups: dict[str, list[th.nn.Parameter]], config: LearnerConfig
) -> dict[str, th.optim.Optimizer]:
    opt = config.optimizer
    cls = th.optim.AdamW if opt.name == "adamw" else th.optim.Adam
    return {
        name: cls(
            params, lr=opt.learning_rate, eps=opt.eps, weight_decay=opt.weight_decay, foreach=True
        )
        for name, params in groups.items()
    }


def clip_gradients(
    groups: dict[str, list[th.nn.Parameter]], max_grad_norm: float | None
) -> dict[str, float]:
    """Clip each group's gradients by its own total norm; returns the norms before clipping."""
    if max_grad_norm is None:
        return {}
    return {
        name: float(th.nn.utils.clip_grad_norm_(params, max_grad_norm))
        for name, params in groups.items()
    }


def value_clip_width(
    config: LearnerConfig, returns: np.ndarray, device: th.device | str = "cpu"
) -> th.Tensor | None:
    """(n_critics,) ``value_clip`` x the std of each head's rollout ``returns`` (T, n, n_critics)
    under ``value_clip_scale: return_std``; None where the clip is absolute or off."""
    ppo = config.ppo
    if ppo.value_clip is None or ppo.value_clip_scale == "absolute":
        return None
    std = returns.reshape(-1, config.n_critics).std(axis=0)
    return th.as_tensor(ppo.value_clip * std, dtype=th.float32, device=device)


def _surrogate(ratio: th.Tensor, advantages: th.Tensor, clip: float) -> th.Tensor:
    return -th.min(advantages * ratio, advantages * th.clamp(ratio, 1 - clip, 1 + clip)).mean()


def ppo_losses(
    policy: MultiBranchActorCritic,
    c: LearnerConfig,
    data: MultiCriticSamples,
    value_clip_width: th.Tensor | None = None,
) -> tuple[th.Tensor, LossParts]:
    """Total loss of one minibatch (0-d) and its parts.

    ``value_clip_width`` (n_critics,): the value clip per head under
    ``value_clip_scale: return_std``; None: ``ppo.value_clip`` for every head.
    """
    ppo = c.ppo
    values, log_prob, entropy = policy.evaluate_actions(data.observations, data.actions)
    advantages = data.advantages
    if ppo.advantage_normalization == "per_minibatch" and len(advantages) > 1:
        advantages = (advantages - advantages.mean(dim=0)) / (
            advantages.std(dim=0) + structure.ADVANTAGE_EPS
        )

    log_ratio = log_prob - data.old_log_prob  # (B, n_branches)
    policy_terms: dict[str, th.Tensor] = {}
    clip_fracs = []
    if ppo.ratio == "per_branch":
        for i, b in enumerate(c.branches):
            if b in c.mean_action_branches:
                continue
            ratio = th.exp(log_ratio[:, i])
            # a unified critic's one advantage serves every actor
            adv = advantages[:, c.advantage_column(b)]
            policy_terms[b] = _surrogate(ratio, adv, ppo.clip_range)
            clip_fracs.append(th.mean((th.abs(ratio - 1) > ppo.clip_range).float()))
    else:
        ratio = th.exp(log_prob.sum(dim=1) - data.old_log_prob.sum(dim=1))
        for j, critic in enumerate(c.critics):
            policy_terms[critic] = _surrogate(ratio, advantages[:, j], ppo.clip_range)
        clip_fracs.append(th.mean((th.abs(ratio - 1) > ppo.clip_range).float()))

    if ppo.value_clip is None:
        values_pred = values
    elif value_clip_width is None:  # SB3's rule: at most value_clip from the rollout's value
        values_pred = data.old_values + th.clamp(
            values - data.old_values, -ppo.value_clip, ppo.value_clip
        )
    else:
        delta = values - data.old_values
        values_pred = data.old_values + th.maximum(
            th.minimum(delta, value_clip_width), -value_clip_width
        )
    value_terms = {
        critic: F.mse_loss(data.returns[:, j], values_pred[:, j])
        for j, critic in enumerate(c.critics)
    }
    with th.no_grad():  # where the clip binds, the prediction gets no gradient
        clipped = (values_pred != values).float().mean(dim=0)
    entropy_loss = -th.mean(entropy.sum(dim=1))
    policy_loss = _sum(policy_terms)
    value_loss = _sum(value_terms)
    loss = policy_loss + ppo.ent_coef * entropy_loss + ppo.vf_coef * value_loss
    with th.no_grad():
        joint_log_ratio = log_ratio.sum(dim=1)
        approx_kl = th.mean((th.exp(joint_log_ratio) - 1) - joint_log_ratio)
    return loss, LossParts(
        policy=policy_terms,
        value=value_terms,
        value_clip_fraction={critic: clipped[j] for j, critic in enumerate(c.critics)},
        entropy=-entropy_loss,
        approx_kl=approx_kl,
        # no ratio at all when every actor is frozen on its mean
        clip_fraction=th.stack(clip_fracs).mean() if clip_fracs else th.zeros(()),
    )


def _sum(terms: dict[str, th.Tensor]) -> th.Tensor:
    """The terms added left to right, as python's ``sum`` (``0 + t0 + t1 ...``) adds them."""
    total: th.Tensor | int = 0 if terms else th.zeros(())
    for t in terms.values():
        total = total + t
    assert isinstance(total, th.Tensor)
    return total


@dataclass
class _LossLog:
    """Per-minibatch values of an update's loss parts, as python floats."""

    policy: dict[str, list[float]] = field(default_factory=dict)
    value: dict[str, list[float]] = field(default_factory=dict)
    value_clip_fraction: dict[str, list[float]] = field(default_factory=dict)
    entropy: list[float] = field(default_factory=list)
    approx_kl: list[float] = field(default_factory=list)
    clip_fraction: list[float] = field(default_factory=list)

    def add(self, parts: LossParts) -> None:
        for into, terms in (
            (self.policy, parts.policy),
            (self.value, parts.value),
            (self.value_clip_fraction, parts.value_clip_fraction),
        ):
            for name, value in terms.items():
                into.setdefault(name, []).append(float(value.detach()))
        self.entropy.append(float(parts.entropy.detach()))
        self.approx_kl.append(float(parts.approx_kl.detach()))
        self.clip_fraction.append(float(parts.clip_fraction.detach()))


def _means(terms: dict[str, list[float]]) -> dict[str, float]:
    return {name: float(np.mean(values)) for name, values in terms.items()}


@dataclass(frozen=True)
class _OpenStep:
    """What ``act`` sampled, held until ``process_env_step`` stores it."""

    obs: ObsDict
    actions: np.ndarray  # (n, A) as sampled, unclipped
    values: np.ndarray  # (n, n_critics)
    log_probs: np.ndarray  # (n, n_branches)


class MultiCriticPPO:
    """PPO with branch actors and one or several critics; every factor from ``config``.

    Observations are dicts with one key per branch; rewards (n_envs, n_branches); see
    :class:`ablate.learn.peer.SingleBranchVecEnv` to run a plain gymnasium env as one branch.

    Seeding, in SB3's order: the process's global streams (python, numpy: the minibatch
    draws, torch) from ``seed`` (SB3's ``set_random_seed``); every module from the seed and
    its name (``ablate.learn.seeding``); then torch's global stream, which samples the
    actions, from the seed and ``ROLLOUT_STREAM``, so the first actions do not depend on
    which modules were built.
    """

    def __init__(
        self,
        config: LearnerConfig,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        n_envs: int,
        *,
        seed: int,
        device: str = "cpu",
    ) -> None:
        self.config = config
        self.n_envs = n_envs
        self.device = th.device(device)
        set_random_seed(seed)
        self.action_low, self.action_high = action_space.low, action_space.high
        self.buffer = MultiCriticRolloutBuffer(
            config.rollout_steps,
            observation_space,
            action_space,
            n_envs,
            n_critics=config.n_critics,
            n_branches=len(config.branches),
            gamma=config.ppo.gamma,
            gae_lambda=config.ppo.gae_lambda,
            device=self.device,
        )
        self.policy = MultiBranchActorCritic(config, seed).to(self.device)
        # the sampling stream starts from the seed and its name, not from whatever the
        # weight draws left behind: same seed, same actors -> same first actions
        th.manual_seed(seeding.module_seed(seed, seeding.ROLLOUT_STREAM))
        self.routing = np.asarray(config.routing_matrix(), dtype=np.float32)  # (C, B)
        self.param_groups = optimizer_groups(self.policy, config)
        self.optimizers = build_optimizers(self.param_groups, config)
        self.value_clip_width: th.Tensor | None = None
        self.episode_starts = np.ones(n_envs, dtype=bool)  # the previous step's dones
        self._open: _OpenStep | None = None

    # ------------------------------------------------------------------ schedules

    def apply_schedules(self, iteration: int) -> None:
        """Learning rate and (scheduled) std for this iteration, before its rollout."""
        c, opt = self.config, self.config.optimizer
        lr = learning_rate_at(
            iteration, c.iterations, opt.learning_rate, opt.min_learning_rate, opt.schedule
        )
        for optimizer in self.optimizers.values():
            for group in optimizer.param_groups:
                group["lr"] = lr
        std = c.actor.std
        if std.mode == "scheduled":
            self.policy.set_std(std_at(iteration, c.iterations, std.init, std.final))

    # ------------------------------------------------------------------ rollout

    def reset_episodes(self) -> None:
        """Every env starts an episode (after the env's reset)."""
        self.episode_starts = np.ones(self.n_envs, dtype=bool)

    def _obs_tensors(self, obs: ObsDict) -> dict[str, th.Tensor]:
        return {k: th.as_tensor(v, device=self.device) for k, v in obs.items()}

    def act(self, obs: ObsDict) -> np.ndarray:
        """Sample actions (n, A) for ``obs`` {branch: (n, d)}, clipped to the action space.

        SB3's rule: the env gets the clipped actions, the buffer keeps the sample; the step
        stays open until :meth:`process_env_step`.
        """
        if self.policy.training:
            self.policy.set_training_mode(False)
        with th.no_grad():
            actions, values, log_probs = self.policy(self._obs_tensors(obs))
        sampled = actions.cpu().numpy()
        self._open = _OpenStep(
            obs=obs,
            actions=sampled,
            values=values.cpu().numpy(),
            log_probs=log_probs.cpu().numpy(),
        )
        return np.clip(sampled, self.action_low, self.action_high)

    def process_env_step(
        self, rewards: np.ndarray, dones: np.ndarray, infos: list[dict[str, Any]]
    ) -> None:
        """Store the open step with the env's answer: rewards (n, n_branches), dones (n,).

        Rewards are routed per critic and clamped; under ``ppo.timeouts: bootstrap`` a
        truncated env's critic rewards gain ``gamma * V_c(s_T)`` (``infos[i]`` has SB3's
        ``terminal_observation`` and ``TimeLimit.truncated``).
        """
        step, self._open = self._open, None
        if step is None:
            raise RuntimeError("process_env_step without act")
        critic_rewards = self._critic_rewards(rewards)
        if self.config.ppo.timeouts == "bootstrap":
            self._bootstrap_timeouts(critic_rewards, dones, infos)
        self.buffer.add(
            step.obs, step.actions, critic_rewards, self.episode_starts, step.values, step.log_probs
        )
        self.episode_starts = dones

    def compute_returns(self, last_obs: ObsDict) -> None:
        """Per-critic GAE from the values of ``last_obs``; the value clip widths; advantages
        normalised over the rollout under ``advantage_normalization: per_rollout``."""
        with th.no_grad():
            values = self.policy.predict_values(self._obs_tensors(last_obs))
        self.buffer.compute_returns_and_advantage(values.cpu().numpy(), self.episode_starts)
        self.value_clip_width = value_clip_width(self.config, self.buffer.returns, self.device)
        if self.config.ppo.advantage_normalization == "per_rollout":
            self.buffer.normalize_advantages()

    def _critic_rewards(self, rewards: np.ndarray) -> np.ndarray:
        """(n, n_branches) branch rewards -> (n, n_critics) routed, clamped critic rewards."""
        r = np.asarray(rewards, dtype=np.float32).reshape(self.n_envs, -1)
        out = r @ self.routing.T if self.routing.shape != (1, 1) else r.copy()
        clamp = self.config.ppo.reward_clamp
        if clamp is not None:
            out = np.clip(out, *clamp)
        return out.astype(np.float32, copy=False)

    def _bootstrap_timeouts(
        self, critic_rewards: np.ndarray, dones: np.ndarray, infos: list[dict[str, Any]]
    ) -> None:
        """r_c += gamma * V_c(s_T) for envs truncated by the time limit (SB3's rule, per critic)."""
        idx = [
            i
            for i, d in enumerate(dones)
            if d
            and infos[i].get("terminal_observation") is not None
            and infos[i].get("TimeLimit.truncated", False)
        ]
        # one env at a time, as SB3 does: a batch of one rounds like the peer (truncations are rare)
        for i in idx:
            terminal = {
                k: th.as_tensor(infos[i]["terminal_observation"][k], device=self.device)[None]
                for k in self.config.branches
            }
            with th.no_grad():
                discounted = self.config.ppo.gamma * self.policy.predict_values(terminal)[0]
            critic_rewards[i] += discounted.cpu().numpy()

    # ------------------------------------------------------------------ update

    def _step_optimizers(self) -> None:
        clip_gradients(self.param_groups, self.config.ppo.max_grad_norm)
        for optimizer in self.optimizers.values():
            optimizer.step()

    def _parameters_finite(self) -> bool:
        return all(bool(th.isfinite(p).all()) for ps in self.param_groups.values() for p in ps)

    def update(self) -> UpdateStats:
        """Epochs over minibatches of the full buffer; its statistics; the buffer cleared."""
        c, ppo = self.config, self.config.ppo
        self.policy.set_training_mode(True)
        log = _LossLog()
        finite = True
        stop = False
        for _epoch in range(ppo.epochs):
            for data in self.buffer.minibatches(ppo.minibatch_size):
                loss, parts = ppo_losses(self.policy, c, data, self.value_clip_width)
                log.add(parts)
                if not bool(th.isfinite(loss)):
                    finite, stop = False, True
                    break
                if (
                    ppo.target_kl is not None
                    and float(parts.approx_kl) > structure.TARGET_KL_FACTOR * ppo.target_kl
                ):
                    stop = True
                    break
                for optimizer in self.optimizers.values():
                    optimizer.zero_grad()
                loss.backward()
                self._step_optimizers()
                # stop at the first step that breaks a parameter, before a forward trips on it
                if not self._parameters_finite():
                    finite, stop = False, True
                    break
            if stop:
                break
        flat = self.buffer.flattened()
        values = flat.values.reshape(-1, c.n_critics)
        returns = flat.returns.reshape(-1, c.n_critics)
        self.buffer.clear()
        return UpdateStats(
            policy_loss=_means(log.policy),
            value_loss=_means(log.value),
            value_clip_fraction=_means(log.value_clip_fraction),
            explained_variance={
                critic: float(explained_variance(values[:, j], returns[:, j]))
                for j, critic in enumerate(c.critics)
            },
            entropy=float(np.mean(log.entropy)),
            approx_kl=float(np.mean(log.approx_kl)),
            clip_fraction=float(np.mean(log.clip_fraction)),
            learning_rate=float(next(iter(self.optimizers.values())).param_groups[0]["lr"]),
            action_std=self.policy.action_std(),
            finite=finite,
        )
