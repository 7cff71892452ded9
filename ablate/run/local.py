"""The local backend: a pool of worker processes, one fresh process per run.

Each run gets its own ``python -m ablate.run.worker`` process, with one torch and one
BLAS thread, so ``workers`` runs use ``workers`` cores and a crash of one process
(SIGKILL, segfault, out of memory) ends that run only. Workers run in their own
session (a Ctrl-C at the terminal reaches the launcher, which stops them) and die with
the launcher (Linux ``PR_SET_PDEATHSIG``), leaving their runs ``interrupted``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from ablate.io import RunDir
from ablate.run.journal import hold_run_lock, write_failure
from ablate.run.worker import THREAD_ENV, RunOutcome


@dataclass
class _Worker:
    run: RunDir
    process: subprocess.Popen[bytes]
    outcome_file: Path
    stderr: IO[bytes]
    started: float


class LocalPool:
    """Runs at most ``workers`` runs at once, each in a fresh worker process."""

    def __init__(self, workers: int, *, retry_failed: bool = False) -> None:
        self.workers = workers
        self.retry_failed = retry_failed
        self._scratch = tempfile.TemporaryDirectory(prefix="ablate-launch-")
        self._active: dict[int, _Worker] = {}
        self._env = {**os.environ, **{name: "1" for name in THREAD_ENV}}

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def capacity(self) -> int:
        return self.workers - len(self._active)

    def in_flight(self) -> int:
        return len(self._active)

    def submit(self, run: RunDir, *, retry_failed: bool | None = None) -> None:
        retry = self.retry_failed if retry_failed is None else retry_failed
        outcome_file = (
            Path(self._scratch.name) / f"{run.path.name}.{len(os.listdir(self._scratch.name))}.json"
        )
        stderr = tempfile.TemporaryFile(dir=self._scratch.name)
        cmd = [
            sys.executable,
            "-m",
            "ablate.run.worker",
            str(run.path),
            "--outcome",
            str(outcome_file),
            "--parent-pid",
            str(os.getpid()),
        ]
        if retry:
            cmd.append("--retry-failed")
        process = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            env=self._env,
            start_new_session=True,
        )
        self._active[process.pid] = _Worker(run, process, outcome_file, stderr, time.monotonic())

    def worker_pids(self) -> dict[str, int]:
        """Run id -> pid of the worker process now on it."""
        return {w.run.path.name: pid for pid, w in self._active.items()}

    def poll(self) -> list[tuple[RunDir, RunOutcome]]:
        """Outcomes of the workers that exited since the last poll."""
        finished = []
        for pid, worker in list(self._active.items()):
            code = worker.process.poll()
            if code is None:
                continue
            del self._active[pid]
            outcome = dataclasses.replace(
                self._outcome(worker, code), worker_seconds=time.monotonic() - worker.started
            )
            finished.append((worker.run, outcome))
        return finished

    def _outcome(self, worker: _Worker, code: int) -> RunOutcome:
        try:
            if code == 0 and worker.outcome_file.exists():
                return RunOutcome.from_json(json.loads(worker.outcome_file.read_text()))
            worker.stderr.seek(0)
            tail = worker.stderr.read()[-4000:].decode("utf-8", "replace")
            log = worker.run.path / "worker.log"  # where a worker writes once it holds the run
            if log.exists():
                tail += log.read_bytes()[-4000:].decode("utf-8", "replace")
            return journal_lost_worker(worker.run, describe_exit(code), tail)
        finally:
            worker.stderr.close()

    def shutdown(self) -> None:
        """Stop every worker (their runs are left ``interrupted``, to be rerun)."""
        for worker in self._active.values():
            if worker.process.poll() is None:
                worker.process.send_signal(signal.SIGTERM)
        for worker in self._active.values():
            try:
                worker.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                worker.process.kill()
                worker.process.wait()
            worker.stderr.close()
        self._active.clear()
        self._scratch.cleanup()


def describe_exit(code: int) -> str:
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        return f"worker process killed by {name}"
    return f"worker process exited with code {code}"


def journal_lost_worker(run: RunDir, how: str, log_tail: str) -> RunOutcome:
    """A worker died without reporting: mark its run failed, unless it finished or someone else has it."""
    run_id = run.path.name
    with hold_run_lock(run) as claimed:
        if not claimed:  # it died before claiming, and another launch holds the run
            return RunOutcome(run_id, "busy")
        status = run.read_status() or {}
        state = status.get("state", "planned")
        if state == "done":  # died after journalling done (while writing its outcome)
            return RunOutcome(run_id, "done")
        where = ""
        if state == "running" and status.get("iteration") is not None:
            where = f" at iteration {status.get('iteration')}/{status.get('iterations', '?')}"
        elif state == "planned":
            where = " before it started training"
        reason = f"{how}{where}"
        if state != "failed":
            write_failure(
                run,
                reason,
                f"{reason}; no Python traceback exists for a killed process.\n"
                f"last output of the worker:\n{log_tail}",
            )
        else:
            reason = status.get("reason") or reason
        return RunOutcome(run_id, "failed", reason=reason)
