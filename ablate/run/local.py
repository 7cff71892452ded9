"""The local backend: a pool of worker processes, each running one run at a time.

Each worker is a ``python -m ablate.run.worker`` process with one torch and one BLAS
thread, so ``workers`` runs use ``workers`` cores. A worker imports torch and MuJoCo
once and then trains run after run (the trainer seeds everything from the record, so a
reused process trains the same bytes as a fresh one: a test checks it); it is replaced
after ``runs_per_worker`` runs. A crash of one worker (SIGKILL, segfault, out of
memory) ends the one run it was on; the pool starts a new worker for the next. Workers
run in their own session (a Ctrl-C at the terminal reaches the launcher, which stops
them) and die with the launcher (Linux ``PR_SET_PDEATHSIG``), leaving their runs
``interrupted``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO

from ablate.io import BrokenFile, RunDir, open_regular
from ablate.run.journal import hold_run_lock, write_failure
from ablate.run.worker import THREAD_ENV, RunOutcome


@dataclass
class _Worker:
    process: subprocess.Popen[bytes]
    stderr: IO[bytes]
    runs: int = 0
    run: RunDir | None = None
    outcome_file: Path | None = None
    submitted: float = 0.0

    def tail(self) -> str:
        """What the worker printed outside a run's log, and the end of that run's log."""
        self.stderr.seek(0)
        text = self.stderr.read()[-4000:].decode("utf-8", "replace")
        if self.run is not None:
            text += _log_tail(self.run.path / "worker.log", 4000)
        return text


def _log_tail(path: Path, size: int) -> str:
    """The last ``size`` bytes of a run's log as text; empty when it is absent or not a file."""
    try:
        with os.fdopen(open_regular(path, what="worker log"), "rb") as f:
            f.seek(max(f.seek(0, os.SEEK_END) - size, 0))
            return f.read(size).decode("utf-8", "replace")
    except (OSError, BrokenFile):
        return ""


class LocalPool:
    """Runs at most ``workers`` runs at once on as many worker processes."""

    def __init__(
        self, workers: int, *, retry_failed: bool = False, runs_per_worker: int = 16
    ) -> None:
        self.workers = workers
        self.retry_failed = retry_failed
        self.runs_per_worker = runs_per_worker
        self._scratch = tempfile.TemporaryDirectory(prefix="ablate-launch-")
        self._workers: list[_Worker] = []
        self._requests = 0
        self._env = {**os.environ, **{name: "1" for name in THREAD_ENV}}

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def _busy(self) -> list[_Worker]:
        return [w for w in self._workers if w.run is not None]

    def capacity(self) -> int:
        return self.workers - len(self._busy())

    def in_flight(self) -> int:
        return len(self._busy())

    def _spawn(self) -> _Worker:
        stderr = tempfile.TemporaryFile(dir=self._scratch.name)
        process = subprocess.Popen(
            [sys.executable, "-m", "ablate.run.worker", "--parent-pid", str(os.getpid())],
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            env=self._env,
            start_new_session=True,
        )
        worker = _Worker(process, stderr)
        self._workers.append(worker)
        return worker

    def warm(self, runs_to_do: int) -> None:
        """Start up to ``runs_to_do`` idle workers now, so their imports overlap the launcher's planning."""
        while len(self._workers) < min(runs_to_do, self.workers):
            self._spawn()

    def _retire(self, worker: _Worker) -> None:
        self._workers.remove(worker)
        if worker.process.stdin is not None:
            try:
                worker.process.stdin.close()  # EOF: an idle worker exits
            except OSError:
                pass
        worker.stderr.close()

    def submit(self, run: RunDir, *, retry_failed: bool | None = None) -> None:
        retry = self.retry_failed if retry_failed is None else retry_failed
        self._requests += 1
        outcome_file = Path(self._scratch.name) / f"outcome-{self._requests}.json"
        request = {"run_dir": str(run.path), "outcome": str(outcome_file), "retry_failed": retry}
        for _ in range(2):  # an idle worker may have died since; then a fresh one
            worker = next((w for w in self._workers if w.run is None), None) or self._spawn()
            try:
                assert worker.process.stdin is not None
                worker.process.stdin.write((json.dumps(request) + "\n").encode())
                worker.process.stdin.flush()
            except OSError:
                self._retire(worker)
                continue
            worker.run, worker.outcome_file, worker.submitted = run, outcome_file, time.monotonic()
            return
        raise RuntimeError("could not start a worker process")

    def worker_pids(self) -> dict[str, int]:
        """Run id -> pid of the worker process now on it."""
        return {w.run.path.name: w.process.pid for w in self._busy() if w.run is not None}

    def poll(self) -> list[tuple[RunDir, RunOutcome]]:
        """Outcomes of the runs that ended since the last poll."""
        finished = []
        for worker in list(self._workers):
            code = worker.process.poll()
            if worker.run is None:
                if code is not None:  # an idle worker died: nothing was lost
                    self._retire(worker)
                continue
            run, outcome_file = worker.run, worker.outcome_file
            assert outcome_file is not None
            if outcome_file.exists():
                outcome = RunOutcome.from_json(json.loads(outcome_file.read_text()))
            elif code is not None:
                outcome = journal_lost_worker(run, describe_exit(code), worker.tail())
            else:
                continue
            outcome = replace(outcome, worker_seconds=time.monotonic() - worker.submitted)
            finished.append((run, outcome))
            worker.run = worker.outcome_file = None
            worker.runs += 1
            if code is not None or worker.runs >= self.runs_per_worker:
                self._retire(worker)
        return finished

    def shutdown(self) -> None:
        """Stop every worker (the runs they were on are left ``interrupted``, to be rerun)."""
        processes = []
        for worker in list(self._workers):
            busy = worker.run is not None
            self._retire(worker)
            if worker.process.poll() is None:
                # An idle worker holds no run (it may still be importing): kill it outright.
                worker.process.send_signal(signal.SIGTERM if busy else signal.SIGKILL)
            processes.append(worker.process)
        for process in processes:
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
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
        from ablate.rundir.verify import verify_done

        if verify_done(run).ok:  # died after journalling done (while writing its outcome)
            return RunOutcome(run_id, "done")
        status = run.read_status_lenient()
        state = status.state or "planned"
        where = ""
        if state == "running" and status.iteration is not None:
            where = f" at iteration {status.iteration}/{status.iterations or '?'}"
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
            reason = status.reason or reason
        return RunOutcome(run_id, "failed", reason=reason)
