"""Train one run: ``train_run(run_dir)`` reads ``record.json`` and writes everything else.

Order of effects, so that nothing already written is lost: the record exists
before this starts; ``status.json`` says ``running``; per iteration one telemetry
message; periodic checkpoints; ``final.safetensors``; the telemetry closed and fsynced;
``status.json`` ``done`` with the manifest (record hash, sha256 of every artifact), last.
Any exception (non-finite losses or parameters included) leaves ``failed`` with
the reason, ``traceback.txt``, the checkpoints so far and a finished telemetry file;
SystemExit and KeyboardInterrupt (the process stopped, not the run) leave ``running``,
which reads as interrupted once the process is gone.
"""

from __future__ import annotations

import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from ablate.errors import UserError
from ablate.io import RunDir, atomic_write_json, atomic_write_text
from ablate.learn.checkpoint import branch_keys, load_checkpoint, save_checkpoint, sha256_file
from ablate.learn.config import learner_config_from_run
from ablate.learn.ppo import MultiCriticPPO, UpdateStats
from ablate.learn.seeding import initial_weights
from ablate.learn.telemetry import TelemetryWriter
from ablate.learn.tensorboard import ScalarWriter
from ablate.sim.step_report import COUNTERS
from ablate.spec.record import read_record
from ablate.spec.schema import BranchTransfer, RunConfig

STATUS_EVERY = 5  # iterations between status.json updates


class TrainingFailed(RuntimeError):
    """The run stopped; status.json says ``failed`` with this message as the reason."""


class RolloutStats(BaseCallback):
    """Per-step sums over one rollout: branch rewards and every weighted reward term."""

    def __init__(self) -> None:
        super().__init__(verbose=0)
        self.reset()

    def reset(self) -> None:
        self.steps = 0
        self.reward = np.zeros(2, dtype=np.float64)
        self.terms: dict[str, float] = {}

    def _on_step(self) -> bool:
        rewards = np.asarray(self.locals["rewards"], dtype=np.float64).reshape(-1, 2)
        self.reward += rewards.mean(axis=0)
        for key, values in getattr(self.training_env, "reward_terms", {}).items():
            self.terms[key] = self.terms.get(key, 0.0) + float(np.mean(values))
        self.steps += 1
        return True


def _counters(env: Any) -> dict[str, int]:
    counters = getattr(env, "counters", {})
    return {k: int(counters.get(k, 0)) for k in COUNTERS}


def _check_seed(config: RunConfig, record_file: Path) -> int:
    if config.seed is None:
        raise UserError(
            "is null; a run cannot be trained unseeded: set seed to an integer >= 0",
            file=str(record_file),
            field="config.seed",
        )
    return config.seed


def transfer_checkpoint(t: BranchTransfer, run_dir: Path) -> Path:
    """Where a transfer's checkpoint lies: a stage transfer's is relative to the records dir."""
    path = Path(t.checkpoint)
    if t.parent is not None and not path.is_absolute():
        return Path(run_dir).resolve().parents[1] / path
    return path


def _verify_transfers(config: RunConfig, record_file: Path) -> None:
    """Every parent checkpoint exists and has the sha256 the record pins (before anything is written)."""
    for i, t in enumerate(config.transfer):
        path = transfer_checkpoint(t, record_file.parent)
        if t.checkpoint_sha256 is None:
            raise UserError(
                f"is not bound: the parent run {str(t.parent)[:12]} has not trained yet; "
                "`ablate launch` trains the parent first and then binds it",
                file=str(record_file),
                field=f"config.transfer[{i}].checkpoint_sha256",
            )
        if not path.is_file():
            raise UserError(
                f"{path} does not exist",
                file=str(record_file),
                field=f"config.transfer[{i}].checkpoint",
            )
        digest = sha256_file(path)
        if digest != t.checkpoint_sha256:
            raise UserError(
                f"{path} has sha256 {digest}, the record pins {t.checkpoint_sha256}",
                file=str(record_file),
                field=f"config.transfer[{i}].checkpoint_sha256",
            )


def _apply_transfers(algo: MultiCriticPPO, config: RunConfig, record_file: Path) -> None:
    """Initialise branches from parent checkpoints (verified by ``_verify_transfers``)."""
    for i, t in enumerate(config.transfer):
        path = transfer_checkpoint(t, record_file.parent)
        parent = branch_keys(load_checkpoint(path), t.branch)
        own = branch_keys(algo.policy.state_dict(), t.branch)
        bad = sorted(k for k in own if k not in parent or parent[k].shape != own[k].shape)
        if bad:
            raise UserError(
                f"{path} has no {t.branch} actor of this shape (mismatch: {', '.join(bad[:3])})",
                file=str(record_file),
                field=f"config.transfer[{i}].checkpoint",
            )
        algo.policy.load_state_dict(parent, strict=False)


def _message(
    iteration: int,
    algo: MultiCriticPPO,
    update: UpdateStats,
    rollout: RolloutStats,
    delta: dict[str, int],
    env: Any,
    fps: float,
    wall: float,
) -> dict[str, float | int | None]:
    steps = max(rollout.steps, 1)
    msg: dict[str, float | int | None] = {
        "iteration": iteration,
        "env_steps": int(algo.num_timesteps),
        "fps": fps,
        "wall_time_s": wall,
        "learning_rate": update.learning_rate,
        "reward/loco": float(rollout.reward[0] / steps),
        "reward/arm": float(rollout.reward[1] / steps),
        "approx_kl": update.approx_kl,
        "clip_fraction": update.clip_fraction,
        "entropy": update.entropy,
        "action_std": update.action_std,
        "curriculum_level": int(getattr(env, "level", 0)),
        "curriculum_reach_rate": float(getattr(env, "reach_rate", 0.0)),
        "targets": delta["targets"],
        "validated_reaches": delta["validated"],
        "position_only_reaches": delta["position_only"],
        "timeouts": delta["timeouts"],
        "falls": delta["falls"],
        "diverged": delta["diverged"],
        "validated_reach_rate": delta["validated"] / delta["targets"] if delta["targets"] else 0.0,
        "falls_per_1k_steps": 1000.0 * delta["falls"] / max(delta["env_steps"], 1),
    }
    for key, total in sorted(rollout.terms.items()):
        msg[f"reward_terms/{key}"] = total / steps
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


def build_learner(
    config: RunConfig, *, seed: int, n_envs: int | None = None, sim_threads: int = 1
) -> MultiCriticPPO:
    """The env of the record and the learner on it, seeded (same seed: same initial env states).

    ``sim_threads`` sizes the physics thread pool; mujoco.batch is bit-identical at any
    count, so it changes speed only. Torch stays on one thread either way.
    """
    from ablate.learn.sb3_env import LocoManipVecEnv

    env = LocoManipVecEnv(config, seed=seed, n_envs=n_envs, n_threads=sim_threads)
    return MultiCriticPPO(env, learner_config_from_run(config), seed=seed)


def train_run(run_dir: Path, *, sim_threads: int = 1) -> None:
    """Train the run in ``run_dir`` to its budget. Raises TrainingFailed after recording a failure.

    ``sim_threads``: physics threads (1 where runs share the cores, as launch's workers do;
    the results are bit-identical at any count).
    """
    run = RunDir(Path(run_dir))
    record = read_record(run.record)
    config = record.config
    seed = _check_seed(config, run.record)
    _verify_transfers(config, run.record)
    th.set_num_threads(1)
    th.use_deterministic_algorithms(True)
    # non-finite values are caught by the update's own checks, which name the iteration;
    # torch's argument validation would raise from inside a distribution instead (and costs time)
    validate_before = th.distributions.Distribution._validate_args
    th.distributions.Distribution.set_default_validate_args(False)
    iterations = config.budget.iterations
    began = time.perf_counter()
    run.write_status("running", iteration=0, iterations=iterations, fps=0.0, level=0, reason=None)
    run.output(run.checkpoints).mkdir(parents=True, exist_ok=True)
    telemetry = TelemetryWriter(run.output(run.telemetry))
    scalars = ScalarWriter(run.path)  # the same messages for TensorBoard
    algo: MultiCriticPPO | None = None
    iteration = -1
    try:
        algo = build_learner(config, seed=seed, sim_threads=sim_threads)
        _apply_transfers(algo, config, run.record)
        # what each module starts from (transfers applied), so diff can say which shared
        # modules of two runs started identical
        atomic_write_json(
            run.init_weights,
            initial_weights(algo.policy.named_modules_params(), seed),
        )
        env = algo.env
        stats = RolloutStats()
        callback = algo.setup_learn(config.derived.total_env_steps, callback=stats)
        before = _counters(env)
        start = time.perf_counter()
        setup_s = start - began
        for iteration in range(iterations):
            t0 = time.perf_counter()
            stats.reset()
            algo.apply_schedules(iteration)
            algo.collect_rollouts(env, callback, algo.rollout_buffer, algo.n_steps)  # type: ignore[arg-type]
            algo._update_current_progress_remaining(algo.num_timesteps, algo._total_timesteps)
            algo.train()
            update = algo.last_update
            if not update.finite:
                raise TrainingFailed(f"non-finite loss or parameters at iteration {iteration}")
            now = _counters(env)
            delta = {k: now[k] - before[k] for k in COUNTERS}
            before = now
            fps = algo.n_steps * algo.n_envs / max(time.perf_counter() - t0, 1e-9)
            msg = _message(
                iteration, algo, update, stats, delta, env, fps, time.perf_counter() - start
            )
            sim_seconds = (iteration + 1) * algo.n_steps * config.derived.policy_dt
            telemetry.write(msg, sim_seconds)
            scalars.write(iteration, msg)
            done_iters = iteration + 1
            if done_iters % config.budget.checkpoint_every == 0 and done_iters < iterations:
                save_checkpoint(
                    run.checkpoints / f"iter_{done_iters:06d}.safetensors",
                    algo.policy.state_dict(),
                    iteration=done_iters,
                    env_steps=algo.num_timesteps,
                    config_hash=record.config_hash,
                )
            if done_iters % STATUS_EVERY == 0 or done_iters == iterations:
                run.write_status(
                    "running",
                    iteration=done_iters,
                    iterations=iterations,
                    fps=round(fps, 1),
                    level=int(msg["curriculum_level"]),
                )
        save_checkpoint(
            run.final_checkpoint,
            algo.policy.state_dict(),
            iteration=iterations,
            env_steps=algo.num_timesteps,
            config_hash=record.config_hash,
        )
        # done is written last: after the telemetry is closed and fsynced, with the sha256
        # of every artifact, so a done run's files are complete whenever it says done.
        telemetry.close()
        scalars.close()
        # setup_s and train_s let `ablate plan` estimate the next sweep of this shape
        run.write_done(
            record.config_hash,
            iteration=iterations,
            iterations=iterations,
            reason=None,
            setup_s=round(setup_s, 3),
            train_s=round(time.perf_counter() - began, 3),
        )
    except (SystemExit, KeyboardInterrupt):
        # The process is being stopped (Ctrl-C, a Ray driver gone), not the run failing:
        # status stays running, the lock goes with the process, so the run reads as
        # interrupted and the next launch resumes it.
        raise
    except BaseException as exc:
        if isinstance(exc, TrainingFailed | UserError):
            reason = str(exc)
        else:  # one short line; the whole story is in traceback.txt
            first = (str(exc).splitlines() or [""])[0][:200]
            reason = f"{type(exc).__name__}: {first}"
            if iteration >= 0:
                reason = f"at iteration {iteration}: {reason}"
        atomic_write_text(run.output(run.traceback), traceback.format_exc())
        run.write_status("failed", reason=reason)
        if isinstance(exc, UserError):
            raise
        raise TrainingFailed(reason) from exc
    finally:
        th.distributions.Distribution.set_default_validate_args(validate_before)
        telemetry.close()
        scalars.close()
        if algo is not None and algo.env is not None:
            algo.env.close()
