"""The training loop: a runner owns the env, drives the algorithm, times it and writes the run.

rsl_rl's split (``OnPolicyRunner`` / ``PPO``): :class:`Runner` holds the env and the
current observations and, per iteration, applies the schedules, steps ``rollout_steps``
times (``algorithm.act``, ``env.step``, ``algorithm.process_env_step``; the env and the
inference timed apart), has the algorithm compute the returns, times its update and reads
what the task reports. :class:`RunOutputs` is what a run directory gets per iteration
(telemetry.mcap, TensorBoard scalars, periodic checkpoints, ``status.json`` progress) and at
the end (the final checkpoint, the telemetry fsynced). ``train_run``, ``ablate bench train``,
the calibration, the audit and the SB3 parity test all run this loop.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

from ablate.io import RunDir
from ablate.learn.checkpoint import save_checkpoint
from ablate.learn.config import LearnerConfig, learner_config_from_run
from ablate.learn.ppo import MultiCriticPPO, UpdateStats
from ablate.learn.sb3_env import LocoManipVecEnv
from ablate.learn.telemetry import TelemetryWriter
from ablate.learn.tensorboard import ScalarWriter
from ablate.numerics import numerics_platform
from ablate.sim.step_report import COUNTERS
from ablate.spec.schema import RunConfig

STATUS_EVERY = 5  # iterations between status.json updates

ObsDict = dict[str, np.ndarray]


class TrainingFailed(RuntimeError):
    """The run stopped; status.json says ``failed`` with this message as the reason."""


@dataclass
class Timings:
    """Seconds spent since the last ``reset``: stepping the env, sampling actions, updating."""

    env: float = 0.0
    inference: float = 0.0
    update: float = 0.0

    def reset(self) -> None:
        self.env = self.inference = self.update = 0.0


@dataclass(frozen=True)
class RolloutStats:
    """Per-step means over one rollout (each step's value the mean over envs)."""

    steps: int
    reward: tuple[float, ...]  # per branch, in the env's reward-column order
    reward_terms: dict[str, float]  # "<branch>/<term>" -> weighted term (the task's StepReport)


@dataclass(frozen=True)
class TaskProgress:
    """The task env's curriculum after an iteration and its counts within the iteration."""

    level: int
    reach_rate: float
    counts: dict[str, int]  # keys sim.step_report.COUNTERS


@dataclass(frozen=True)
class IterationResult:
    iteration: int
    n_envs: int
    env_steps: int  # cumulative, summed over envs
    seconds: float  # wall time of the iteration
    rollout: RolloutStats
    update: UpdateStats
    task: TaskProgress | None  # None for an env that is not the loco-manipulation task

    @property
    def fps(self) -> float:
        """Env steps per second of this iteration."""
        return self.rollout.steps * self.n_envs / max(self.seconds, 1e-9)


def _dict_obs(obs: object) -> ObsDict:
    if not isinstance(obs, dict):
        raise TypeError(f"the env must return dict observations, got {type(obs).__name__}")
    return obs


class Runner:
    """One learner on one VecEnv: ``reset`` once, then ``iteration(i)`` for i = 0, 1, ...

    The env yields dict observations {branch: (n, d)} and rewards (n, n_branches); the
    algorithm is built on its spaces (:class:`MultiCriticPPO`, seeded by ``seed``), and the
    env is seeded with it (SB3's ``VecEnv.seed``; the task env fixes its streams itself).
    """

    def __init__(self, env: VecEnv, config: LearnerConfig, *, seed: int) -> None:
        if not isinstance(env.observation_space, spaces.Dict):
            raise TypeError("the env's observation space must be a gymnasium Dict")
        if not isinstance(env.action_space, spaces.Box):
            raise TypeError("the env's action space must be a gymnasium Box")
        self.env = env
        self.seed = seed
        self.algorithm = MultiCriticPPO(
            config, env.observation_space, env.action_space, env.num_envs, seed=seed
        )
        self.task = env if isinstance(env, LocoManipVecEnv) else None
        self.obs: ObsDict = {}
        self.env_steps = 0
        self.timings = Timings()
        self.current_iteration = -1
        self._counted = dict.fromkeys(COUNTERS, 0)

    def reset(self) -> ObsDict:
        """Seed and reset the env; every env starts an episode. Returns the observations."""
        self.env.seed(self.seed)
        self.obs = _dict_obs(self.env.reset())
        self.algorithm.reset_episodes()
        self.env_steps = 0
        self._counted = self._counts()
        return self.obs

    # ------------------------------------------------------------------ one iteration

    def collect_rollout(self, on_step: Callable[[], None] | None = None) -> RolloutStats:
        """Fill the algorithm's buffer with one rollout and compute its returns.

        ``on_step`` is called after each env step (an observer reading the env).
        """
        algorithm, env = self.algorithm, self.env
        steps = algorithm.config.rollout_steps
        reward_sum: np.ndarray | None = None
        # branch -> (terms,) sums of the per-step means, one reduce per branch and step:
        # row by row, the same bits as a float(np.mean(row)) per term (a row's pairwise sum
        # over the envs, over n), at a twentieth of its cost
        term_sums: dict[str, np.ndarray] = {}
        obs = self.obs
        for _ in range(steps):
            t0 = time.perf_counter()
            actions = algorithm.act(obs)
            t1 = time.perf_counter()
            new_obs, rewards, dones, infos = env.step(actions)
            t2 = time.perf_counter()
            self.timings.inference += t1 - t0
            self.timings.env += t2 - t1
            self.env_steps += env.num_envs
            algorithm.process_env_step(rewards, dones, infos)
            obs = _dict_obs(new_obs)
            step_means = np.asarray(rewards, dtype=np.float64).reshape(env.num_envs, -1).mean(0)
            if reward_sum is None:
                reward_sum = np.zeros_like(step_means)
            reward_sum += step_means
            if self.task is not None:
                for branch, matrix in self.task.report.term_matrices.items():
                    # from +0.0, as the float sums were: -0.0 (a zero penalty) then adds to +0.0
                    total = term_sums.setdefault(branch, np.zeros(matrix.shape[0]))
                    total += np.add.reduce(matrix, axis=1) / matrix.shape[1]
            if on_step is not None:
                on_step()
        self.obs = obs
        algorithm.compute_returns(obs)
        assert reward_sum is not None
        return RolloutStats(
            steps=steps,
            reward=tuple(float(r / steps) for r in reward_sum),
            reward_terms=self._term_means(term_sums, steps),
        )

    def _term_means(self, term_sums: dict[str, np.ndarray], steps: int) -> dict[str, float]:
        """ "<branch>/<term>" -> the rollout's mean per-step weighted term, keys sorted."""
        if self.task is None:
            return {}
        keys = self.task.report.term_keys
        out = {
            key: float(total) / steps
            for branch, totals in term_sums.items()
            for key, total in zip(keys[branch], totals, strict=True)
        }
        return dict(sorted(out.items()))

    def update(self) -> UpdateStats:
        t0 = time.perf_counter()
        stats = self.algorithm.update()
        self.timings.update += time.perf_counter() - t0
        return stats

    def iteration(self, iteration: int) -> IterationResult:
        """Schedules, one rollout, its returns, one update; what the task reported."""
        self.current_iteration = iteration
        t0 = time.perf_counter()
        self.algorithm.apply_schedules(iteration)
        rollout = self.collect_rollout()
        update = self.update()
        return IterationResult(
            iteration=iteration,
            n_envs=self.env.num_envs,
            env_steps=self.env_steps,
            seconds=time.perf_counter() - t0,
            rollout=rollout,
            update=update,
            task=self._progress(),
        )

    def _counts(self) -> dict[str, int]:
        if self.task is None:
            return dict.fromkeys(COUNTERS, 0)
        return {k: int(self.task.counters[k]) for k in COUNTERS}

    def _progress(self) -> TaskProgress | None:
        if self.task is None:
            return None
        now = self._counts()
        counts = {k: now[k] - self._counted[k] for k in COUNTERS}
        self._counted = now
        return TaskProgress(
            level=int(self.task.level), reach_rate=float(self.task.reach_rate), counts=counts
        )

    # ------------------------------------------------------------------ a whole run

    def learn(self, outputs: RunOutputs) -> None:
        """Every iteration of the budget, each written to ``outputs``; then the final checkpoint.

        Raises :class:`TrainingFailed` at the first update that goes non-finite.
        """
        start = time.perf_counter()
        iterations = self.algorithm.config.iterations
        for iteration in range(iterations):
            result = self.iteration(iteration)
            if not result.update.finite:
                raise TrainingFailed(f"non-finite loss or parameters at iteration {iteration}")
            outputs.write(result, time.perf_counter() - start, self.algorithm.policy)
        outputs.finish(self.algorithm.policy, env_steps=self.env_steps)


def build_runner(
    config: RunConfig, *, seed: int, n_envs: int | None = None, sim_threads: int = 1
) -> Runner:
    """The record's env (``n_envs`` envs; None: the budget's) and its learner, seeded.

    Same seed: same initial env states. ``sim_threads`` sizes the physics thread pool;
    mujoco.batch is bit-identical at any count, so it changes speed only.
    """
    env = LocoManipVecEnv(config, seed=seed, n_envs=n_envs, n_threads=sim_threads)
    return Runner(env, learner_config_from_run(config), seed=seed)


# ---------------------------------------------------------------------- run outputs


def telemetry_message(result: IterationResult, wall_time_s: float) -> dict[str, float | int | None]:
    """One ``/train/iteration`` message (keys: ``ablate.learn.telemetry``)."""
    task, update, rollout = result.task, result.update, result.rollout
    if task is None:
        raise TypeError("telemetry is the loco-manipulation task's: this env reports no task")
    counts = task.counts
    msg: dict[str, float | int | None] = {
        "iteration": result.iteration,
        "env_steps": result.env_steps,
        "fps": result.fps,
        "wall_time_s": wall_time_s,
        "learning_rate": update.learning_rate,
        "reward/loco": rollout.reward[0],
        "reward/arm": rollout.reward[1],
        "approx_kl": update.approx_kl,
        "clip_fraction": update.clip_fraction,
        "entropy": update.entropy,
        "action_std": update.action_std,
        "curriculum_level": task.level,
        "curriculum_reach_rate": task.reach_rate,
        "targets": counts["targets"],
        "validated_reaches": counts["validated"],
        "position_only_reaches": counts["position_only"],
        "timeouts": counts["timeouts"],
        "falls": counts["falls"],
        "diverged": counts["diverged"],
        "validated_reach_rate": counts["validated"] / counts["targets"]
        if counts["targets"]
        else 0.0,
        "falls_per_1k_steps": 1000.0 * counts["falls"] / max(counts["env_steps"], 1),
    }
    for key, value in rollout.reward_terms.items():
        msg[f"reward_terms/{key}"] = value
    for name, v in update.value_loss.items():
        msg[f"value_loss/{name}"] = v
    for name, v in update.policy_loss.items():
        msg[f"policy_loss/{name}"] = v
    for name, v in update.explained_variance.items():
        # undefined (NaN) where the rollout's returns are constant: null, not a number
        msg[f"explained_variance/{name}"] = v if np.isfinite(v) else None
    for name, v in update.value_clip_fraction.items():
        msg[f"value_clip_fraction/{name}"] = v
    return msg


class RunOutputs:
    """What a run directory gets while it trains, in the order that loses nothing.

    On opening: ``status.json`` ``running``, ``checkpoints/``, ``telemetry.mcap`` and the
    TensorBoard event file. Per iteration (:meth:`write`): one telemetry message and the same
    scalars, ``checkpoints/iter_NNNNNN.safetensors`` every ``budget.checkpoint_every``,
    ``status.json`` progress every ``STATUS_EVERY``. At the end (:meth:`finish`):
    ``final.safetensors``, then the telemetry closed and fsynced. ``done`` is the caller's,
    after this (``train_run``).
    """

    def __init__(self, run: RunDir, config: RunConfig, config_hash: str) -> None:
        self.run = run
        self.config_hash = config_hash
        self.iterations = config.budget.iterations
        self.checkpoint_every = config.budget.checkpoint_every
        self.rollout_steps = config.budget.rollout_steps
        self.policy_dt = config.derived.policy_dt
        run.write_status(
            "running",
            iteration=0,
            iterations=self.iterations,
            fps=0.0,
            level=0,
            reason=None,
            numerics=numerics_platform(),
        )
        run.output(run.checkpoints).mkdir(parents=True, exist_ok=True)
        self.telemetry = TelemetryWriter(run.output(run.telemetry))
        self.scalars = ScalarWriter(run.path)  # the same messages for TensorBoard

    def _checkpoint(self, path: Path, policy: nn.Module, iteration: int, env_steps: int) -> None:
        save_checkpoint(
            path,
            policy.state_dict(),
            iteration=iteration,
            env_steps=env_steps,
            config_hash=self.config_hash,
        )

    def write(self, result: IterationResult, wall_time_s: float, policy: nn.Module) -> None:
        """One iteration's telemetry and scalars; ``policy``'s checkpoint when one is due."""
        msg = telemetry_message(result, wall_time_s)
        # logged on the simulation clock: the simulated seconds each env has run
        self.telemetry.write(msg, (result.iteration + 1) * self.rollout_steps * self.policy_dt)
        self.scalars.write(result.iteration, msg)
        done = result.iteration + 1
        if done % self.checkpoint_every == 0 and done < self.iterations:
            self._checkpoint(
                self.run.checkpoints / f"iter_{done:06d}.safetensors",
                policy,
                done,
                result.env_steps,
            )
        if done % STATUS_EVERY == 0 or done == self.iterations:
            assert result.task is not None  # telemetry_message has refused otherwise
            self.run.write_status(
                "running",
                iteration=done,
                iterations=self.iterations,
                fps=round(result.fps, 1),
                level=result.task.level,
            )

    def finish(self, policy: nn.Module, *, env_steps: int) -> None:
        """The final checkpoint, then the telemetry closed and fsynced."""
        self._checkpoint(self.run.final_checkpoint, policy, self.iterations, env_steps)
        self.close()

    def close(self) -> None:
        """Finish both telemetry files; idempotent (a failed run closes them too)."""
        self.telemetry.close()
        self.scalars.close()
