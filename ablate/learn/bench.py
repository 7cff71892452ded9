"""``ablate bench train``: training throughput per topology against SB3's PPO, in one process.

Everything is measured in the same run on the same machine, one thread, so the
ratios (per_branch / unified, ours / peer) are what to read; absolute numbers move
with the machine's load.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

SWEEP = Path(__file__).resolve().parents[2] / "sweeps" / "critic_only.yaml"
ROBOT_SETS = {"humanoid": [], "unitree_g1_23dof": ["robot.name=unitree_g1_23dof"]}


def quick_configs(robot: str, n_envs: int | None) -> dict[str, Any]:
    """The quick budget's resolved config per topology (seed 1)."""
    from ablate.errors import UserError
    from ablate.spec.sweep import load_sweep, plan_sweep

    if robot not in ROBOT_SETS:
        raise UserError(
            f"unknown robot {robot!r}; allowed: {', '.join(ROBOT_SETS)}", file="--robot"
        )
    sweep = load_sweep(SWEEP)
    sets = list(ROBOT_SETS[robot])
    if n_envs:
        # same number of minibatches per epoch as the quick budget
        quick = plan_sweep(sweep, seeds=1, budget="quick", sets=sets).runs[0].record.config
        minibatch = max(1, quick.ppo.minibatch_size * n_envs // quick.budget.n_envs)
        sets += [f"budget.n_envs={n_envs}", f"ppo.minibatch_size={minibatch}"]
    plan = plan_sweep(sweep, seeds=1, budget="quick", sets=sets)
    return {r.record.config.critic.topology: r.record.config for r in plan.runs}


def _train_fps(config: Any, iterations: int) -> dict[str, float]:
    from ablate.learn.train import build_learner

    algo = build_learner(config, seed=1)
    callback = algo.setup_learn(config.derived.total_env_steps)

    def one(i: int) -> None:
        algo.apply_schedules(i)
        algo.collect_rollouts(algo.env, callback, algo.rollout_buffer, algo.n_steps)  # type: ignore[arg-type]
        algo.train()

    one(0)  # warm-up: first-touch allocations, lazy imports
    algo.timings = {"env": 0.0, "inference": 0.0, "update": 0.0}
    t0 = time.perf_counter()
    for i in range(1, iterations + 1):
        one(i)
    wall = time.perf_counter() - t0
    steps = iterations * algo.n_steps * algo.n_envs
    out = {"fps": steps / wall}
    for k, v in algo.timings.items():
        out[f"frac_{k}"] = v / wall
    out["frac_other"] = max(0.0, 1.0 - sum(algo.timings.values()) / wall)
    return out


def _env_steps_per_s(config: Any, n_steps: int) -> float:
    from ablate.sim.vec_env import LocoManipVecEnv

    env = LocoManipVecEnv(config, seed=1, n_threads=1)
    env.reset()
    rng = np.random.default_rng(0)
    shape = (n_steps, env.num_envs, env.n_actions)
    actions = (0.3 * rng.standard_normal(shape)).astype(np.float32)
    env.step(actions[0])
    t0 = time.perf_counter()
    for a in actions[1:]:
        env.step(a)
    return (n_steps - 1) * env.num_envs / (time.perf_counter() - t0)


def _peer_fps(config: Any, iterations: int) -> float:
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    n_envs, n_steps = config.budget.n_envs, config.budget.rollout_steps
    env = DummyVecEnv([lambda: gym.make("Humanoid-v5") for _ in range(n_envs)])
    hidden = list(config.actor.network.hidden)
    peer = PPO(
        "MlpPolicy",
        env,
        n_steps=n_steps,
        batch_size=config.ppo.minibatch_size,
        n_epochs=config.ppo.epochs,
        policy_kwargs={"net_arch": {"pi": hidden, "vf": list(config.critic.network.hidden)}},
        seed=1,
        device="cpu",
    )
    batch = n_steps * n_envs
    peer.learn(total_timesteps=batch)  # warm-up iteration
    t0 = time.perf_counter()
    peer.learn(total_timesteps=iterations * batch, reset_num_timesteps=False)
    return iterations * batch / (time.perf_counter() - t0)


def bench_train(
    robot: str = "humanoid", n_envs: int | None = None, iterations: int = 5
) -> dict[str, Any]:
    th.set_num_threads(1)
    configs = quick_configs(robot, n_envs)
    result: dict[str, Any] = {"robot": robot}
    for topology in ("unified", "per_branch"):
        for k, v in _train_fps(configs[topology], iterations).items():
            result[f"{topology}/{k}"] = round(v, 3) if k.startswith("frac") else round(v, 1)
    config = configs["per_branch"]
    result["n_envs"] = config.budget.n_envs
    result["rollout_steps"] = config.budget.rollout_steps
    result["env_steps_per_s"] = round(_env_steps_per_s(config, 4 * config.budget.rollout_steps), 1)
    result["peer_fps"] = round(_peer_fps(config, iterations), 1)
    result["ratio_per_branch_over_unified"] = round(
        result["per_branch/fps"] / result["unified/fps"], 3
    )
    for topology in ("unified", "per_branch"):
        result[f"ratio_{topology}_over_peer"] = round(
            result[f"{topology}/fps"] / result["peer_fps"], 3
        )
    return result
