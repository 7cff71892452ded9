"""The Ray backend: each run one Ray task that declares the one CPU it uses.

``address=None`` starts a local Ray instance with ``workers`` CPUs; an address joins
an existing cluster (``ray start --head`` / ``ray start --address``; docs/cluster.md).
Every node must see the records directory at the same path (a shared filesystem with
``flock``): the run locks and the status journal live there.

The only module that imports ray.
"""

from __future__ import annotations

import socket
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.run.worker import RunOutcome

try:
    import ray
except ImportError:  # pragma: no cover - exercised by a subprocess test with ray hidden
    ray = None  # type: ignore[assignment]


def require_ray() -> Any:
    if ray is None:
        raise UserError(
            "--backend ray needs Ray, which is not installed: pip install 'ablate[ray]'"
        )
    return ray


def _reachable(address: str, timeout_s: float = 5.0) -> None:
    """Refuse at once an address where nothing listens (ray.init would retry for minutes)."""
    host, sep, port = address.rpartition(":")
    if not sep or "://" in address or not port.isdigit():
        return  # "auto", "ray://...": left to Ray
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        raise UserError(
            f"--address {address}: no Ray cluster answers there ({err.strerror or err}); "
            "start one with `ray start --head` (docs/cluster.md)"
        ) from None


def join_ray(workers: int, address: str | None) -> bool:
    """Start a local Ray instance of ``workers`` CPUs (``address=None``) or join the cluster
    at ``address``; True when this call started or joined it (so it shuts it down)."""
    rt = require_ray()
    if rt.is_initialized():
        return False
    if address is None:
        rt.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    else:
        _reachable(address)
        try:
            rt.init(address=address, log_to_driver=False)
        except ConnectionError as err:
            raise UserError(f"--address {address}: cannot join the Ray cluster ({err})") from err
    return True


class RayTaskLost(RuntimeError):
    """The Ray task of a call died (its worker or node went) before it returned."""


class RayCalls:
    """Calls module-level functions as Ray tasks of one CPU each, blocking the calling
    thread until the task returns: a caller's thread pool of ``workers`` threads caps the
    tasks in flight. A task is not retried by Ray (``max_retries=0``): its caller decides."""

    def __init__(self, workers: int, *, address: str | None = None) -> None:
        self._started_here = join_ray(workers, address)
        self._remote: dict[Any, Any] = {}

    def __enter__(self) -> RayCalls:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._started_here:
            ray.shutdown()

    def call(self, fn: Any, *args: Any) -> Any:
        """``fn(*args)`` in a Ray task; its return value. Raises RayTaskLost where the task's
        process died, and the function's own exception where it raised."""
        task = self._remote.get(fn)
        if task is None:
            task = self._remote[fn] = ray.remote(num_cpus=1, max_retries=0)(fn)
        try:
            return ray.get(task.remote(*args))
        except ray.exceptions.RayTaskError as err:
            raise err.as_instanceof_cause() from None
        except ray.exceptions.RayError as err:
            raise RayTaskLost(f"Ray task lost ({type(err).__name__})") from err


def _execute_in_task(run_path: str, retry_failed: bool) -> dict[str, Any]:
    from ablate.run.worker import execute_run

    return execute_run(Path(run_path), retry_failed=retry_failed).to_json()


class RayPool:
    """Submits runs as Ray tasks; ``capacity`` caps the tasks in flight at ``workers``."""

    def __init__(
        self, workers: int, *, address: str | None = None, retry_failed: bool = False
    ) -> None:
        rt = require_ray()
        self.workers = workers
        self.retry_failed = retry_failed
        self._started_here = join_ray(workers, address)
        # Threads are pinned inside the task (ablate.run.worker.limit_threads); Ray also
        # sets OMP_NUM_THREADS to the task's num_cpus. A killed worker is journalled as
        # failed, not retried behind the user's back: --retry-failed decides.
        self._task = rt.remote(num_cpus=1, max_retries=0)(_execute_in_task)
        self._in_flight: dict[Any, RunDir] = {}

    def __enter__(self) -> RayPool:
        return self

    def __exit__(self, *exc: object) -> None:
        self.shutdown()

    def capacity(self) -> int:
        return self.workers - len(self._in_flight)

    def in_flight(self) -> int:
        return len(self._in_flight)

    def warm(self, runs_to_do: int) -> None:
        """Nothing to start ahead: Ray starts a worker per task."""

    def submit(self, run: RunDir, *, retry_failed: bool | None = None) -> None:
        retry = self.retry_failed if retry_failed is None else retry_failed
        self._in_flight[self._task.remote(str(run.path), retry)] = run

    def poll(self) -> list[tuple[RunDir, RunOutcome]]:
        if not self._in_flight:
            return []
        ready, _ = ray.wait(list(self._in_flight), num_returns=len(self._in_flight), timeout=0)
        finished = []
        for ref in ready:
            run = self._in_flight.pop(ref)
            try:
                outcome = RunOutcome.from_json(ray.get(ref))
            except ray.exceptions.RayError as err:
                from ablate.run.local import journal_lost_worker

                how = f"Ray task lost ({type(err).__name__})"
                outcome = journal_lost_worker(run, how, str(err)[-4000:])
            finished.append((run, outcome))
        return finished

    def shutdown(self) -> None:
        for ref in self._in_flight:
            ray.cancel(ref, force=True)
        self._in_flight.clear()
        if self._started_here:
            ray.shutdown()
