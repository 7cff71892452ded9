"""``ablate bench train``: training throughput per topology against SB3's PPO, in one process.

Everything is measured in the same run on the same machine, one thread, so the
ratios (per_branch / unified, ours / peer) are what to read; absolute numbers move
with the machine's load.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch as th

if TYPE_CHECKING:
    from ablate.spec.schema import RunConfig

# each robot's own critic study: the humanoid sweep with robot.name overridden would stage the
# G1's children on the humanoid's parent, which a transfer refuses
SWEEPS = Path(__file__).resolve().parents[2] / "sweeps"
ROBOT_SWEEPS = {
    "humanoid": SWEEPS / "critic_only.yaml",
    "unitree_g1_23dof": SWEEPS / "critic_only_g1.yaml",
}


def quick_configs(robot: str, n_envs: int | None) -> dict[str, RunConfig]:
    """The quick budget's resolved config per topology (seed 1)."""
    from ablate.errors import UserError
    from ablate.spec.sweep import load_sweep, plan_sweep

    if robot not in ROBOT_SWEEPS:
        raise UserError(
            f"unknown robot {robot!r}; allowed: {', '.join(ROBOT_SWEEPS)}", file="--robot"
        )
    sweep = load_sweep(ROBOT_SWEEPS[robot])
    sets: list[str] = []
    if n_envs:
        # same number of minibatches per epoch as the quick budget
        quick = plan_sweep(sweep, seeds=1, budget="quick").runs[0].record.config
        minibatch = max(1, quick.ppo.minibatch_size * n_envs // quick.budget.n_envs)
        sets = [f"budget.n_envs={n_envs}", f"ppo.minibatch_size={minibatch}"]
    plan = plan_sweep(sweep, seeds=1, budget="quick", sets=sets)
    return {r.record.config.critic.topology: r.record.config for r in plan.runs}


class _Ours:
    """One learner on the record's env, run one PPO iteration at a time by its runner."""

    def __init__(self, config: RunConfig, sim_threads: int) -> None:
        from ablate.learn.runner import build_runner

        self.runner = build_runner(config, seed=1, sim_threads=sim_threads)
        self.runner.reset()
        self.i = 0
        self.wall = 0.0
        self.steps = 0

    def iteration(self, timed: bool = True) -> None:
        result = self.runner.iteration(self.i)
        self.i += 1
        if timed:
            self.wall += result.seconds
            self.steps += result.rollout.steps * result.n_envs
        else:  # warm-up: first-touch allocations, lazy imports
            self.runner.timings.reset()

    def result(self) -> dict[str, float]:
        timings = self.runner.timings
        parts = {"env": timings.env, "inference": timings.inference, "update": timings.update}
        out = {"fps": self.steps / self.wall}
        for k, v in parts.items():
            out[f"frac_{k}"] = v / self.wall
        out["frac_other"] = max(0.0, 1.0 - sum(parts.values()) / self.wall)
        return out

    def close(self) -> None:
        self.runner.env.close()


class _EnvOnly:
    """The record's env alone, stepped with fixed random actions."""

    def __init__(self, config: RunConfig, sim_threads: int) -> None:
        from ablate.learn.sb3_env import LocoManipVecEnv

        self.env = LocoManipVecEnv(config, seed=1, n_threads=sim_threads)
        self.env.reset()
        rng = np.random.default_rng(0)
        shape = (config.budget.rollout_steps, self.env.num_envs, self.env.n_actions)
        self.actions = (0.3 * rng.standard_normal(shape)).astype(np.float32)
        self.wall = 0.0
        self.steps = 0

    def iteration(self, timed: bool = True) -> None:
        t0 = time.perf_counter()
        for a in self.actions:
            self.env.step(a)
        if timed:
            self.wall += time.perf_counter() - t0
            self.steps += self.actions.shape[0] * self.env.num_envs


class _Peer:
    """SB3's PPO MlpPolicy on gymnasium Humanoid-v5 under DummyVecEnv, same sizes."""

    def __init__(self, config: RunConfig) -> None:
        import gymnasium as gym
        from stable_baselines3 import PPO
        from stable_baselines3.common.vec_env import DummyVecEnv

        n_envs, n_steps = config.budget.n_envs, config.budget.rollout_steps
        env = DummyVecEnv([lambda: gym.make("Humanoid-v5") for _ in range(n_envs)])
        self.batch = n_steps * n_envs
        self.ppo = PPO(
            "MlpPolicy",
            env,
            n_steps=n_steps,
            batch_size=config.ppo.minibatch_size,
            n_epochs=config.ppo.epochs,
            policy_kwargs={
                "net_arch": {
                    "pi": list(config.actor.network.hidden),
                    "vf": list(config.critic.network.hidden),
                }
            },
            seed=1,
            device="cpu",
        )
        self.first = True
        self.wall = 0.0
        self.steps = 0

    def iteration(self, timed: bool = True) -> None:
        t0 = time.perf_counter()
        self.ppo.learn(total_timesteps=self.batch, reset_num_timesteps=self.first)
        self.first = False
        if timed:
            self.wall += time.perf_counter() - t0
            self.steps += self.batch


def bench_train(
    robot: str = "humanoid", n_envs: int | None = None, iterations: int = 5, sim_threads: int = 1
) -> dict[str, Any]:
    """Interleaved, one iteration of each contender per round, so load drift hits all alike.

    Torch runs on one thread for every contender. ``sim_threads`` sizes our physics pool
    (as a lone ``ablate train`` does); the peer's DummyVecEnv steps its envs serially,
    which is what a user has without a batched simulator.
    """
    th.set_num_threads(1)
    th.distributions.Distribution.set_default_validate_args(False)  # as train_run does
    configs = quick_configs(robot, n_envs)
    config = configs["per_branch"]
    ours = {t: _Ours(configs[t], sim_threads) for t in ("unified", "per_branch")}
    env_only = _EnvOnly(config, sim_threads)
    peer = _Peer(config)
    contenders: list[_Ours | _EnvOnly | _Peer] = [*ours.values(), env_only, peer]
    for c in contenders:
        c.iteration(timed=False)
    for _ in range(iterations):
        for c in contenders:
            c.iteration()
    result: dict[str, Any] = {"robot": robot, "sim_threads": sim_threads, "torch_threads": 1}
    for topology, learner in ours.items():
        for k, v in learner.result().items():
            result[f"{topology}/{k}"] = round(v, 3) if k.startswith("frac") else round(v, 1)
    result["n_envs"] = config.budget.n_envs
    result["rollout_steps"] = config.budget.rollout_steps
    result["iterations"] = iterations
    result["env_steps_per_s"] = round(env_only.steps / env_only.wall, 1)
    result["peer_fps"] = round(peer.steps / peer.wall, 1)
    result["ratio_per_branch_over_unified"] = round(
        result["per_branch/fps"] / result["unified/fps"], 3
    )
    for topology in ("unified", "per_branch"):
        result[f"ratio_{topology}_over_peer"] = round(
            result[f"{topology}/fps"] / result["peer_fps"], 3
        )
    return result
