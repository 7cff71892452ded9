"""Multi-critic PPO on stable-baselines3's OnPolicyAlgorithm.

SB3 supplies seeding, the VecEnv handling, the learn loop and its bookkeeping;
this class replaces the policy (branch actors, critics by topology), the buffer
(a critic axis) and the two methods whose arithmetic the ablation changes:
``collect_rollouts`` (reward routing, clamp, per-critic timeout bootstrap) and
``train`` (per-branch or joint ratio, per-critic value losses, shared or split
optimisers with their own gradient clipping).

Surrogates: with ``ratio="per_branch"`` each actor b has ratio r_b and the
advantage of its critic (the one shared advantage under a unified critic); with
``ratio="joint"`` one ratio r = exp(sum_b log r_b) multiplies each critic's
advantage in its own clipped surrogate. Total loss = sum of surrogates
+ ent_coef * (-mean of summed branch entropies) + vf_coef * sum of critic MSEs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import torch as th
import torch.nn.functional as F
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.utils import explained_variance
from stable_baselines3.common.vec_env import VecEnv

from ablate.learn import seeding
from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.buffer import MultiCriticRolloutBuffer, MultiCriticSamples
from ablate.learn.config import LearnerConfig
from ablate.learn.schedules import learning_rate_at, std_at
from ablate.spec import structure

ObsDict = dict[str, np.ndarray]


@dataclass
class UpdateStats:
    """Means over the minibatches of one update; dict values keyed by branch/critic/surrogate."""

    policy_loss: dict[str, float] = field(default_factory=dict)
    value_loss: dict[str, float] = field(default_factory=dict)
    explained_variance: dict[str, float] = field(default_factory=dict)
    value_clip_fraction: dict[str, float] = field(default_factory=dict)
    entropy: float = 0.0
    approx_kl: float = 0.0
    clip_fraction: float = 0.0
    learning_rate: float = 0.0
    action_std: float = 0.0
    finite: bool = True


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
    cls = th.optim.AdamW if config.optimizer == "adamw" else th.optim.Adam
    return {
        name: cls(
            params,
            lr=config.learning_rate,
            eps=config.eps,
            weight_decay=config.weight_decay,
            foreach=True,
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


def _surrogate(ratio: th.Tensor, advantages: th.Tensor, clip: float) -> th.Tensor:
    return -th.min(advantages * ratio, advantages * th.clamp(ratio, 1 - clip, 1 + clip)).mean()


def ppo_losses(
    policy: MultiBranchActorCritic,
    c: LearnerConfig,
    data: MultiCriticSamples,
    value_clip_width: th.Tensor | None = None,
) -> tuple[th.Tensor, dict[str, Any]]:
    """Total loss of one minibatch and its parts.

    ``value_clip_width`` (n_critics,): the value clip per head under
    ``value_clip_scale: return_std``; None: ``c.value_clip`` for every head.

    parts: "policy" {surrogate name: loss} (branch names under per-branch ratios,
    critic names under a joint ratio), "value" {critic: loss}, "value_clip_fraction"
    {critic: share of samples whose prediction the value clip holds}, "entropy" (mean summed
    branch entropy), "approx_kl" (of the joint ratio), "clip_fraction".
    """
    values, log_prob, entropy = policy.evaluate_actions(data.observations, data.actions)
    advantages = data.advantages
    if c.advantage_normalization == "per_minibatch" and len(advantages) > 1:
        advantages = (advantages - advantages.mean(dim=0)) / (
            advantages.std(dim=0) + structure.ADVANTAGE_EPS
        )

    log_ratio = log_prob - data.old_log_prob  # (B, n_branches)
    policy_terms: dict[str, th.Tensor] = {}
    clip_fracs = []
    if c.ratio == "per_branch":
        for i, b in enumerate(c.branches):
            ratio = th.exp(log_ratio[:, i])
            # a unified critic's one advantage serves every actor
            adv = advantages[:, c.advantage_column(b)]
            policy_terms[b] = _surrogate(ratio, adv, c.clip_range)
            clip_fracs.append(th.mean((th.abs(ratio - 1) > c.clip_range).float()))
    else:
        ratio = th.exp(log_prob.sum(dim=1) - data.old_log_prob.sum(dim=1))
        for j, critic in enumerate(c.critics):
            policy_terms[critic] = _surrogate(ratio, advantages[:, j], c.clip_range)
        clip_fracs.append(th.mean((th.abs(ratio - 1) > c.clip_range).float()))

    if c.value_clip is None:
        values_pred = values
    elif value_clip_width is None:  # SB3's rule: at most value_clip from the rollout's value
        values_pred = data.old_values + th.clamp(
            values - data.old_values, -c.value_clip, c.value_clip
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
    value_clip_fraction = {critic: clipped[j] for j, critic in enumerate(c.critics)}
    entropy_loss = -th.mean(entropy.sum(dim=1))
    policy_loss = sum(policy_terms.values())
    value_loss = sum(value_terms.values())
    loss = policy_loss + c.ent_coef * entropy_loss + c.vf_coef * value_loss
    with th.no_grad():
        joint_log_ratio = log_ratio.sum(dim=1)
        approx_kl = th.mean((th.exp(joint_log_ratio) - 1) - joint_log_ratio)
    parts = {
        "policy": policy_terms,
        "value": value_terms,
        "entropy": -entropy_loss,
        "approx_kl": approx_kl,
        "clip_fraction": th.stack(clip_fracs).mean(),
        "value_clip_fraction": value_clip_fraction,
    }
    return loss, parts  # type: ignore[return-value]


class MultiCriticPPO(OnPolicyAlgorithm):
    """PPO with branch actors and one or several critics; every factor from ``config``.

    ``env`` yields dict observations with one key per branch and rewards
    (n_envs, n_branches); see :class:`ablate.learn.peer.SingleBranchVecEnv` to run a
    plain gymnasium env as one branch.
    """

    policy: MultiBranchActorCritic  # type: ignore[assignment]
    rollout_buffer: MultiCriticRolloutBuffer

    def __init__(
        self, env: VecEnv, config: LearnerConfig, *, seed: int | None, device: str = "cpu"
    ) -> None:
        self.config = config
        super().__init__(
            policy=MultiBranchActorCritic,  # type: ignore[arg-type]
            env=env,
            learning_rate=config.learning_rate,
            n_steps=config.n_steps,
            gamma=config.gamma,
            gae_lambda=config.gae_lambda,
            ent_coef=config.ent_coef,
            vf_coef=config.vf_coef,
            max_grad_norm=config.max_grad_norm or 0.0,
            use_sde=False,
            sde_sample_freq=-1,
            rollout_buffer_class=MultiCriticRolloutBuffer,
            rollout_buffer_kwargs={
                "n_critics": config.n_critics,
                "n_branches": len(config.branches),
            },
            monitor_wrapper=False,
            verbose=0,
            seed=seed,
            device=device,
            _init_setup_model=True,
            supported_action_spaces=(spaces.Box,),
        )

    # ------------------------------------------------------------------ setup

    def _setup_model(self) -> None:
        self._setup_lr_schedule()
        self.set_random_seed(self.seed)
        self.rollout_buffer = MultiCriticRolloutBuffer(
            self.n_steps,
            self.observation_space,  # type: ignore[arg-type]
            self.action_space,
            device=self.device,
            gamma=self.gamma,
            gae_lambda=self.gae_lambda,
            n_envs=self.n_envs,
            **self.rollout_buffer_kwargs,
        )
        seed = self.seed if self.seed is not None else int(th.randint(0, 2**62, ()).item())
        self.policy = MultiBranchActorCritic(self.config, seed).to(self.device)
        # the sampling stream starts from the seed and its name, not from whatever the
        # weight draws left behind: same seed, same actors -> same first actions
        th.manual_seed(seeding.module_seed(seed, seeding.ROLLOUT_STREAM))
        self.value_clip_width: th.Tensor | None = None
        self.routing = th.tensor(self.config.routing_matrix(), dtype=th.float32).numpy()  # (C, B)
        self.param_groups = optimizer_groups(self.policy, self.config)
        self.optimizers = build_optimizers(self.param_groups, self.config)
        self.iteration = 0
        self.timings = {"env": 0.0, "inference": 0.0, "update": 0.0}

    # ------------------------------------------------------------------ loop

    def setup_learn(
        self, total_timesteps: int, callback: BaseCallback | None = None
    ) -> BaseCallback:
        """SB3's ``_setup_learn`` (env reset, counters); returns the callback to pass on."""
        self.timings = {"env": 0.0, "inference": 0.0, "update": 0.0}
        # SB3's default logger makes a /tmp/SB3-<time> folder per run; telemetry.mcap is ours.
        if not self._custom_logger:
            self.set_logger(Logger(folder=None, output_formats=[]))
        _, callback = self._setup_learn(
            total_timesteps, callback=callback, reset_num_timesteps=True, progress_bar=False
        )
        callback.on_training_start(locals(), globals())
        return callback

    def apply_schedules(self, iteration: int) -> None:
        """Learning rate and (scheduled) std for this iteration, before its rollout."""
        c = self.config
        self.iteration = iteration
        lr = learning_rate_at(
            iteration, c.iterations, c.learning_rate, c.min_learning_rate, c.lr_schedule
        )
        for opt in self.optimizers.values():
            for group in opt.param_groups:
                group["lr"] = lr
        if c.std_mode == "scheduled":
            self.policy.set_std(std_at(iteration, c.iterations, c.std_init, c.std_final))

    # ------------------------------------------------------------------ rollout

    def _critic_rewards(self, rewards: np.ndarray) -> np.ndarray:
        """(n, n_branches) branch rewards -> (n, n_critics) routed, clamped critic rewards."""
        r = np.asarray(rewards, dtype=np.float32).reshape(self.n_envs, -1)
        out = r @ self.routing.T if self.routing.shape != (1, 1) else r.copy()
        if self.config.reward_clamp is not None:
            out = np.clip(out, *self.config.reward_clamp)
        return out.astype(np.float32, copy=False)

    def _obs_tensors(self, obs: Any) -> dict[str, th.Tensor]:
        return {k: th.as_tensor(v, device=self.device) for k, v in cast(ObsDict, obs).items()}

    def collect_rollouts(  # type: ignore[override]
        self,
        env: VecEnv,
        callback: BaseCallback,
        rollout_buffer: MultiCriticRolloutBuffer,
        n_rollout_steps: int,
    ) -> bool:
        """SB3's loop; rewards are routed per critic, clamped and (optionally) bootstrapped."""
        assert self._last_obs is not None and self._last_episode_starts is not None
        self.policy.set_training_mode(False)
        n_steps = 0
        rollout_buffer.reset()
        callback.on_rollout_start()
        box = cast(spaces.Box, self.action_space)
        while n_steps < n_rollout_steps:
            t0 = time.perf_counter()
            with th.no_grad():
                actions, values, log_probs = self.policy(self._obs_tensors(self._last_obs))
            actions_np = actions.cpu().numpy()
            t1 = time.perf_counter()
            # SB3's rule: sampled actions are stored unclipped, sent clipped to the space
            new_obs, rewards, dones, infos = env.step(np.clip(actions_np, box.low, box.high))
            t2 = time.perf_counter()
            self.timings["inference"] += t1 - t0
            self.timings["env"] += t2 - t1
            self.num_timesteps += env.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            n_steps += 1
            critic_rewards = self._critic_rewards(rewards)
            if self.config.timeouts == "bootstrap":
                self._bootstrap_timeouts(critic_rewards, dones, infos)
            rollout_buffer.add(
                cast(ObsDict, self._last_obs),
                actions_np,
                critic_rewards,
                self._last_episode_starts,
                values,
                log_probs,
            )
            self._last_obs = new_obs  # type: ignore[assignment]
            self._last_episode_starts = dones
        with th.no_grad():
            values = self.policy.predict_values(self._obs_tensors(new_obs))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        self.value_clip_width = self._value_clip_width(rollout_buffer)
        if self.config.advantage_normalization == "per_rollout":
            rollout_buffer.normalize_advantages()
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True

    def _value_clip_width(self, buffer: MultiCriticRolloutBuffer) -> th.Tensor | None:
        """(n_critics,) value_clip x the std of each head's rollout returns (return_std scale)."""
        c = self.config
        if c.value_clip is None or c.value_clip_scale == "absolute":
            return None
        std = buffer.returns.reshape(-1, c.n_critics).std(axis=0)
        return th.as_tensor(c.value_clip * std, dtype=th.float32, device=self.device)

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
                discounted = self.gamma * self.policy.predict_values(terminal)[0]
            critic_rewards[i] += discounted.cpu().numpy()

    # ------------------------------------------------------------------ update

    def step_optimizers(self) -> None:
        clip_gradients(self.param_groups, self.config.max_grad_norm)
        for opt in self.optimizers.values():
            opt.step()

    def parameters_finite(self) -> bool:
        return all(bool(th.isfinite(p).all()) for ps in self.param_groups.values() for p in ps)

    def train(self) -> None:
        t0 = time.perf_counter()
        self.last_update = self.update()
        self.timings["update"] = self.timings.get("update", 0.0) + time.perf_counter() - t0

    def update(self) -> UpdateStats:
        """Epochs over minibatches of the filled buffer; returns the update's statistics."""
        c = self.config
        self.policy.set_training_mode(True)
        sums: dict[str, list[float]] = {}

        def log(key: str, value: th.Tensor) -> None:
            sums.setdefault(key, []).append(float(value.detach()))

        finite = True
        continue_training = True
        for _epoch in range(c.epochs):
            for data in self.rollout_buffer.get(c.minibatch_size):
                loss, parts = ppo_losses(self.policy, self.config, data, self.value_clip_width)
                for k, v in parts["policy"].items():
                    log(f"policy/{k}", v)
                for k, v in parts["value"].items():
                    log(f"value/{k}", v)
                for k, v in parts["value_clip_fraction"].items():
                    log(f"value_clip/{k}", v)
                for k in ("entropy", "approx_kl", "clip_fraction"):
                    log(k, parts[k])
                if not bool(th.isfinite(loss)):
                    finite = False
                    continue_training = False
                    break
                if (
                    c.target_kl is not None
                    and float(parts["approx_kl"]) > structure.TARGET_KL_FACTOR * c.target_kl
                ):
                    continue_training = False
                    break
                for opt in self.optimizers.values():
                    opt.zero_grad()
                loss.backward()
                self.step_optimizers()
                # stop at the first step that breaks a parameter, before a forward trips on it
                if not self.parameters_finite():
                    finite = False
                    continue_training = False
                    break
            self._n_updates += 1
            if not continue_training:
                break
        buf = self.rollout_buffer
        values = buf.values.reshape(-1, c.n_critics)
        returns = buf.returns.reshape(-1, c.n_critics)
        return UpdateStats(
            policy_loss={
                k[7:]: float(np.mean(v)) for k, v in sums.items() if k.startswith("policy/")
            },
            value_loss={
                k[6:]: float(np.mean(v)) for k, v in sums.items() if k.startswith("value/")
            },
            value_clip_fraction={
                k[11:]: float(np.mean(v)) for k, v in sums.items() if k.startswith("value_clip/")
            },
            explained_variance={
                critic: float(explained_variance(values[:, j], returns[:, j]))
                for j, critic in enumerate(c.critics)
            },
            entropy=float(np.mean(sums["entropy"])),
            approx_kl=float(np.mean(sums["approx_kl"])),
            clip_fraction=float(np.mean(sums["clip_fraction"])),
            learning_rate=float(next(iter(self.optimizers.values())).param_groups[0]["lr"]),
            action_std=self.policy.action_std(),
            finite=finite,
        )
