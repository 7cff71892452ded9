"""The pools a launch feeds: a local process pool, or Ray; opened as the backend says.

A pool runs one run per worker (:class:`Pool`); :func:`launch_pool` opens the one a launch
uses and says how it is warmed once the launch knows how many runs need a worker.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Literal, Protocol

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.run.worker import RunOutcome

Backend = Literal["local", "ray"]


class Pool(Protocol):
    def capacity(self) -> int: ...
    def in_flight(self) -> int: ...
    def submit(self, run: RunDir, *, retry_failed: bool | None = None) -> None: ...
    def poll(self) -> list[tuple[RunDir, RunOutcome]]: ...
    def shutdown(self) -> None: ...
    def warm(self, runs_to_do: int) -> None: ...


def default_workers() -> int:
    """The cores this process may run on (a container or taskset may allow fewer than exist)."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class LazyPool:
    """Opens the real pool when warmed for a run or given one: a launch with nothing to run
    starts no Ray."""

    def __init__(self, open_: Callable[[], Pool], workers: int) -> None:
        self._open = open_
        self._pool: Pool | None = None
        self._workers = workers

    def capacity(self) -> int:
        return self._workers if self._pool is None else self._pool.capacity()

    def in_flight(self) -> int:
        return 0 if self._pool is None else self._pool.in_flight()

    def warm(self, runs_to_do: int) -> None:
        if runs_to_do > 0 and self._pool is None:
            self._pool = self._open()
        if self._pool is not None:
            self._pool.warm(runs_to_do)

    def submit(self, run: RunDir, *, retry_failed: bool | None = None) -> None:
        self.warm(1)
        assert self._pool is not None
        self._pool.submit(run, retry_failed=retry_failed)

    def poll(self) -> list[tuple[RunDir, RunOutcome]]:
        return [] if self._pool is None else self._pool.poll()

    def shutdown(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()


def require_backend(backend: Backend) -> None:
    """Refuse an unknown or uninstalled backend (one line saying how to install it)."""
    if backend == "ray":
        from ablate.run.ray_backend import require_ray

        require_ray()
    elif backend != "local":
        raise UserError(f"--backend {backend!r} is unknown; allowed: local, ray")


def open_pool(backend: Backend, workers: int, address: str | None) -> Pool:
    """The pool for ``workers`` runs at once; nothing runs until :meth:`Pool.warm` or a submit.

    Local: ``warm(n)`` starts n worker processes, whose imports (torch, MuJoCo: seconds)
    then overlap the launcher's writing of the records. Ray: the cluster is joined at
    ``warm(n)`` with n > 0, which a launch calls before it writes a record (a wrong
    ``--address`` writes nothing), and not at all when nothing is left to run.
    """
    require_backend(backend)
    if backend == "local":
        from ablate.run.local import LocalPool

        return LocalPool(workers)
    from ablate.run.ray_backend import RayPool

    return LazyPool(lambda: RayPool(workers, address=address), workers)
