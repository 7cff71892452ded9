"""Execute one planned run: claim its lock, start it from scratch, train, journal the outcome.

Both backends call :func:`execute_run`: the local pool in a fresh process per run
(``python -m ablate.run.worker RUN_DIR``), Ray inside a task. A fresh process per run
keeps a crash (SIGKILL, segfault, out of memory) to that one run. ``ablate train``
(:func:`train_in_place`) takes the same lock and verdict (:func:`claimed`), and refuses in
one line where a worker skips.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import sys
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Literal

from ablate.errors import FileFault, UserError
from ablate.io import FAULT_ALSO_KILL, RunDir, RunStatus, atomic_write_json, atomic_write_text
from ablate.run.journal import clear_attempt, hold_claim, hold_run_lock, write_failure
from ablate.run.reuse import find_donor, take_from
from ablate.rundir.verify import Verdict, state_of, verify_done
from ablate.spec.record import RunRecord, read_record
from ablate.spec.stage import bind_at_start, pending_stage

#: ``done``/``failed``: this call ran it. ``busy``: another live process holds its lock, or
#: trains its config hash in another run directory (the claim, ``ablate.run.journal``).
#: ``reused``: once claimed, another run directory already held its config hash done.
#: ``already_done``/``already_failed``: nothing to do (a failed run needs ``--retry-failed``).
#: ``refused``: its files on disk cannot be trusted (a tampered record, a link); not run.
Result = Literal["done", "failed", "busy", "reused", "already_done", "already_failed", "refused"]

THREAD_ENV = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS")


@dataclass(frozen=True)
class RunOutcome:
    """What one attempt at one run came to; ``train_seconds`` is the trainer's wall time."""

    run_id: str
    result: Result
    reason: str | None = None
    train_seconds: float | None = None
    host: str | None = None
    pid: int | None = None
    worker_seconds: float | None = None  # the worker process's whole life, imports included

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> RunOutcome:
        return cls(**obj)


def limit_threads() -> None:
    """One thread per worker: N workers on N cores must not each start N BLAS/torch threads."""
    for name in THREAD_ENV:
        os.environ.setdefault(name, "1")
    import torch

    torch.set_num_threads(1)
    try:
        torch.set_num_interop_threads(1)
    except RuntimeError:  # already set in this process (a reused Ray worker)
        pass


@contextmanager
def claimed(run: RunDir) -> Iterator[Verdict | None]:
    """Take ``run``'s lock without waiting and yield its verdict while holding it; None where
    another process holds it. A done run is done only when its files verify (a corrupt one is
    trained again)."""
    with hold_run_lock(run) as held:
        yield state_of(run) if held else None


def execute_run(
    run_path: Path, *, retry_failed: bool = False, log_to_run_dir: bool = False
) -> RunOutcome:
    """Run ``run_path`` unless it is done, failed (without ``retry_failed``) or held elsewhere.

    A claimed run that is not verified done (planned, interrupted, corrupt, or failed and
    retried) starts from scratch: what an earlier attempt left is removed first. A run
    with a symbolic link among its files fails with one line naming it; nothing is written. The trainer writes
    ``running -> done|failed``; an exception it did not journal is journalled here.
    """
    run = RunDir(Path(run_path))
    run_id = run.path.name
    host, pid = socket.gethostname(), os.getpid()
    try:
        run.check_links()  # before the lock: its file too must not lead outside
    except UserError as err:
        return RunOutcome(run_id, "failed", reason=str(err), host=host, pid=pid)
    with claimed(run) as verdict:
        if verdict is None:
            return RunOutcome(run_id, "busy", host=host, pid=pid)
        if verdict.state == "done":
            return RunOutcome(run_id, "already_done", host=host, pid=pid)
        if verdict.state == "failed" and not retry_failed:
            return RunOutcome(run_id, "already_failed", reason=verdict.problem, host=host, pid=pid)
        try:
            record: RunRecord | None = read_record(run.path)
        except UserError:  # no claim: the attempt journals why its record does not load
            record = None
        if record is not None and pending_stage(record.config) is not None:
            # a child binds its parent's checkpoint before it trains (or finds it missing)
            try:
                record = bind_at_start(run)
            except UserError as err:  # its parent is not trained: nothing of it is written
                return RunOutcome(run_id, "failed", reason=str(err), host=host, pid=pid)
        # the same config may be another sweep's run too: one process trains it, the other
        # waits (busy) and then takes the done one's outputs instead of training it again
        claim = nullcontext(True) if record is None else hold_claim(run, record.config_hash)
        with claim as hash_claimed:
            if not hash_claimed:
                return RunOutcome(run_id, "busy", host=host, pid=pid)
            donor = None if record is None else find_donor(run.records_dir, run, record)
            if donor is not None:
                take_from(run.records_dir, run, donor)
                return RunOutcome(run_id, "reused", host=host, pid=pid)
            with _output_to(run.path / "worker.log") if log_to_run_dir else nullcontext():
                return _attempt(run, verdict.status, host, pid)


def run_dir_of(target: Path, out: Path | None) -> Path:
    """The run directory ``ablate train TARGET [--out OUT]`` trains: TARGET itself, or, for a
    run-spec YAML, OUT with the spec's record written there first (UserError: one line why not)."""
    if target.is_dir():
        if out is not None:
            raise UserError("is only for a spec; a run directory trains in place", file="--out")
        return target
    if target.is_file():
        return _record_from_spec(target, out)
    raise UserError("does not exist; give a run directory or a run-spec YAML", file=str(target))


def _record_from_spec(spec_path: Path, out: Path | None) -> Path:
    """Resolve a run-spec YAML and write its record to ``out`` before any training step."""
    from ablate.spec.record import load_spec, make_record, write_record
    from ablate.spec.resolve import resolve

    spec = load_spec(spec_path)
    if spec.seed is None:
        raise UserError(
            "is null; training needs a seed: set seed to an integer >= 0",
            file=str(spec_path),
            field="seed",
        )
    if out is None:
        raise UserError(
            "is required when training from a spec: the run directory to create", file="--out"
        )
    try:
        config = resolve(spec, base_dir=spec_path.parent)
    except UserError as err:
        raise UserError(str(err), file=str(spec_path)) from None
    run = RunDir(out)
    if run.record.exists() or run.status.exists():
        raise UserError(
            f"{out} already holds a run; choose an empty or new directory", file="--out"
        )
    write_record(out, make_record(config))
    return out


def train_in_place(
    run_dir: Path, *, force: bool, sim_threads: int, say: Callable[[str], None]
) -> str | None:
    """``ablate train`` of a run directory: the worker's sequence under the run's lock, refusing
    (UserError, one line) where a launch worker would skip: the lock held elsewhere, a done run
    without ``force``, a child whose parent has not trained. ``say`` is told what a retrain
    removes. Returns None when trained, else the trainer's failure (journalled, traceback.txt).
    """
    run = RunDir(run_dir)
    run.check_links()
    with claimed(run) as verdict:
        if verdict is None:
            raise UserError(
                "is held by another process (a launch worker is training it); wait for it, "
                "or stop that launch first",
                file=str(run_dir),
            )
        if verdict.state == "done" and not force:
            raise UserError(
                "is done and its files verify; nothing to train. `ablate train --force` retrains "
                "it from scratch, replacing its checkpoints, telemetry and evaluation",
                file=str(run_dir),
            )
        bind_at_start(run)  # a child: its parent's checkpoint bound first, or one line why not
        outputs = _outputs(run)
        if outputs:
            what = "done run" if verdict.state == "done" else f"{verdict.state} run"
            say(
                f"ablate: retraining the {what} {run_dir} from scratch; removing "
                + ", ".join(outputs)
            )
        clear_attempt(run, overwrite_done=True)
        from ablate.learn.train import TrainingFailed, train_run

        try:
            train_run(run_dir, sim_threads=sim_threads)
        except TrainingFailed as exc:
            return str(exc)
    return None


def _outputs(run: RunDir) -> list[str]:
    """What an earlier attempt left that a retrain removes, for the user to see."""
    out = []
    if run.checkpoints.is_dir():
        n = sum(1 for p in run.checkpoints.iterdir() if p.is_file())
        out.append(f"{run.checkpoints.name}/ ({n} files)")
    for path in (run.telemetry, run.eval_json, run.eval_mcap, run.traceback):
        if path.exists():
            out.append(path.name)
    return out


def _attempt(run: RunDir, status: RunStatus | None, host: str, pid: int) -> RunOutcome:
    """One attempt at a claimed run, from scratch; the caller holds the run's lock."""
    run_id = run.path.name
    clear_attempt(run, overwrite_done=True)  # the caller found it not verified done
    started = time.time()
    previous = status.attempt if status is not None else None
    run.write_status(
        "running",
        attempt=(previous or 0) + 1,
        host=host,
        pid=pid,
        started_unix=started,
        reason=None,
    )
    try:
        limit_threads()
        from ablate.learn.train import train_run

        train_run(run.path)
    except Exception as err:
        _journal_exception(run, err)
    seconds = time.time() - started
    verdict = verify_done(run)
    if verdict.ok:
        return RunOutcome(run_id, "done", train_seconds=seconds, host=host, pid=pid)
    final = run.read_status_lenient()
    if final.state != "failed":
        write_failure(
            run,
            "the trainer returned without a verified done run: "
            + (verdict.problem or "it did not mark the run done"),
            "no exception was raised\n",
        )
        final = run.read_status_lenient()
    return RunOutcome(
        run_id, "failed", reason=final.reason, train_seconds=seconds, host=host, pid=pid
    )


def _journal_exception(run: RunDir, err: Exception) -> None:
    text = traceback.format_exc()
    if run.read_status_lenient().state == "failed":  # the trainer journalled it; keep its reason
        if not run.traceback.exists():
            atomic_write_text(run.output(run.traceback), text)
        return
    if isinstance(err, UserError | FileFault):  # one line that names the file already
        reason = str(err).splitlines()[0][:500]
    else:
        reason = f"{type(err).__name__}: {err}".splitlines()[0][:500]
    write_failure(run, reason, text)


@contextmanager
def _output_to(log: Path) -> Iterator[None]:
    """Send fds 1 and 2 to ``log`` for one run, then back.

    Only after the claim: a worker that finds the run done or busy must not touch its files.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW, 0o666)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])


def die_with_parent(parent_pid: int) -> None:
    """Linux: get SIGKILL when the launcher dies, so no orphan keeps training a run nobody waits for."""
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        pr_set_pdeathsig = 1
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the launcher died before prctl took effect
        os._exit(1)


def serve(parent_pid: int | None) -> int:
    """Run requests from stdin, one JSON line each: ``{run_dir, outcome, retry_failed}``.

    The heavy imports (torch, mujoco) are paid once per worker, not once per run; each
    outcome is written atomically to the request's ``outcome`` path, which is how the
    launcher learns the run is over. EOF on stdin: exit.
    """
    if parent_pid is not None:
        die_with_parent(parent_pid)
        FAULT_ALSO_KILL.append(parent_pid)  # ABLATE_FAULT: a power cut takes the launcher too
    try:
        limit_threads()
        import torch

        import ablate.learn.train  # noqa: F401  warm-up; an import error is journalled per run

        # The trainer turns this on; its first call imports torch._dynamo (about 1.5 s),
        # paid here, while the launcher plans, instead of inside the first run.
        torch.use_deterministic_algorithms(True)
    except Exception:
        pass
    while True:
        line = sys.stdin.readline()
        if not line:
            # Everything this worker wrote is already atomic and fsynced; skipping the
            # interpreter's teardown of torch saves about a second per worker.
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(0)
        request = json.loads(line)
        outcome = execute_run(
            Path(request["run_dir"]), retry_failed=request["retry_failed"], log_to_run_dir=True
        )
        atomic_write_json(Path(request["outcome"]), outcome.to_json(), boundary="outcome")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ablate.run.worker", description=__doc__)
    parser.add_argument("--parent-pid", type=int, default=None, help="die when this process dies")
    args = parser.parse_args(argv)
    return serve(args.parent_pid)


if __name__ == "__main__":
    sys.exit(main())
