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

import torch as th

from ablate.errors import FileFault, UserError
from ablate.io import RunDir, atomic_write_json, atomic_write_text
from ablate.learn.actor_critic import MultiBranchActorCritic
from ablate.learn.checkpoint import branch_keys, load_checkpoint, sha256_file
from ablate.learn.runner import Runner, RunOutputs, TrainingFailed, build_runner
from ablate.learn.seeding import initial_weights
from ablate.spec.record import read_record
from ablate.spec.schema import BranchTransfer, RunConfig

__all__ = ["TrainingFailed", "train_run", "transfer_checkpoint"]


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


def _apply_transfers(policy: MultiBranchActorCritic, config: RunConfig, record_file: Path) -> None:
    """Initialise branches from parent checkpoints (verified by ``_verify_transfers``)."""
    for i, t in enumerate(config.transfer):
        path = transfer_checkpoint(t, record_file.parent)
        parent = branch_keys(load_checkpoint(path), t.branch)
        own = branch_keys(policy.state_dict(), t.branch)
        bad = sorted(k for k in own if k not in parent or parent[k].shape != own[k].shape)
        if bad:
            raise UserError(
                f"{path} has no {t.branch} actor of this shape (mismatch: {', '.join(bad[:3])})",
                file=str(record_file),
                field=f"config.transfer[{i}].checkpoint",
            )
        policy.load_state_dict(parent, strict=False)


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
    began, began_cpu = time.perf_counter(), time.process_time()
    outputs = RunOutputs(run, config, record.config_hash)
    runner: Runner | None = None
    try:
        runner = build_runner(config, seed=seed, sim_threads=sim_threads)
        policy = runner.algorithm.policy
        _apply_transfers(policy, config, run.record)
        # what each module starts from (transfers applied), so diff can say which shared
        # modules of two runs started identical
        atomic_write_json(run.init_weights, initial_weights(policy.named_modules_params(), seed))
        runner.reset()
        setup_s, setup_cpu_s = time.perf_counter() - began, time.process_time() - began_cpu
        runner.learn(outputs)
        # done is written last: after the telemetry is closed and fsynced, with the sha256
        # of every artifact, so a done run's files are complete whenever it says done.
        # setup_s and train_s let `ablate plan` estimate the next sweep of this shape; the
        # CPU seconds (this process, all its threads) say what the run cost where other work
        # shared the cores, which the wall time alone overstates
        iterations = config.budget.iterations
        run.write_done(
            record.config_hash,
            iteration=iterations,
            iterations=iterations,
            reason=None,
            setup_s=round(setup_s, 3),
            train_s=round(time.perf_counter() - began, 3),
            setup_cpu_s=round(setup_cpu_s, 3),
            train_cpu_s=round(time.process_time() - began_cpu, 3),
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
            # a FileFault (a full disk) is one line naming its path and what to do already
            reason = str(exc) if isinstance(exc, FileFault) else f"{type(exc).__name__}: {first}"
            if runner is not None and runner.current_iteration >= 0:
                reason = f"at iteration {runner.current_iteration}: {reason}"
        atomic_write_text(run.output(run.traceback), traceback.format_exc())
        run.write_status("failed", reason=reason)
        if isinstance(exc, UserError):
            raise
        raise TrainingFailed(reason) from exc
    finally:
        th.distributions.Distribution.set_default_validate_args(validate_before)
        outputs.close()
        if runner is not None:
            runner.env.close()
