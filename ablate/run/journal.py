"""The status journal of one run and the lock that says who is running it. stdlib + filelock.

A run's ``status.json`` moves ``planned -> running -> done | failed`` and is only ever
replaced atomically (:meth:`ablate.io.RunDir.write_status`). Who is running a run is
not written anywhere: it is whoever holds the run's OS file lock (``.run.lock``,
``flock``). The kernel drops that lock when the holder dies, however it dies, so

- ``running`` with the lock held: a worker is on it (here, another launch, another node);
- ``running`` with the lock free: its worker died (SIGKILL, reboot): *interrupted*;
  the next claim starts it again from scratch, which the trainer's determinism makes
  bit-identical to an uninterrupted run;
- ``done`` is final once verified (:func:`ablate.rundir.verify.verify_done`: the manifest's
  hashes match the files): never claimed again, its files never touched again. A ``done``
  whose files fail verification is *corrupt*: not done, so the next claim reruns it.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import AbstractContextManager, contextmanager
from pathlib import Path
from typing import Literal

from filelock import FileLock, Timeout

from ablate.io import RunDir, peek_json

#: What a run looks like from disk. ``interrupted`` is ``running`` without a lock holder;
#: ``corrupt``: its files fail verification (see :mod:`ablate.rundir.verify`), so it is not done.
DisplayState = Literal["planned", "running", "interrupted", "done", "failed", "corrupt", "missing"]


def _file_lock(path: Path) -> FileLock:
    # A soft (marker-file) lock would survive a SIGKILL of its holder and make a crashed
    # run look busy forever; only a kernel lock says "holder alive". filelock >= 4 would
    # fall back to a soft lock where flock is missing unless the lock file is preserved.
    try:
        return FileLock(path, timeout=0, preserve_lock_file=True)  # type: ignore[call-arg]
    except TypeError:  # filelock 3.x: always a kernel lock on Unix
        return FileLock(path, timeout=0)


@contextmanager
def _hold(path: Path) -> Iterator[bool]:
    """Try to take the kernel lock on ``path`` without waiting; yields whether it is held now."""
    lock = _file_lock(path)
    try:
        lock.acquire(timeout=0)
    except Timeout:
        yield False
        return
    try:
        yield True
    finally:
        lock.release()


def hold_run_lock(run: RunDir) -> AbstractContextManager[bool]:
    """Try to take ``run``'s lock without waiting; yields whether this process now holds it."""
    return _hold(run.lock)


#: ``<records>/.claims/<config_hash>.lock``: held while a run of that config hash trains, so
#: that two launches (two sweeps sharing a run, on one machine or a cluster) whose run
#: directories differ but whose records are the same train it once, and the second reuses it
CLAIMS_DIR = ".claims"


def claim_path(run: RunDir, config_hash: str) -> Path:
    """The config hash's claim file in ``run``'s records dir (``<records>/<sweep>/<run>``)."""
    return run.records_dir / CLAIMS_DIR / f"{config_hash}.lock"


def hold_claim(run: RunDir, config_hash: str) -> AbstractContextManager[bool]:
    """Try to take the claim on ``config_hash`` without waiting; yields whether it is held now."""
    path = claim_path(run, config_hash)
    path.parent.mkdir(exist_ok=True)
    return _hold(path)


def _record_hash(run: RunDir) -> str | None:
    try:
        value = peek_json(run.record, what="record.json")["config_hash"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return value if isinstance(value, str) else None


def claim_is_held(run: RunDir) -> bool:
    """Whether a live process (maybe another sweep's run) trains ``run``'s config hash now."""
    config_hash = _record_hash(run)
    if config_hash is None or not claim_path(run, config_hash).exists():
        return False
    with hold_claim(run, config_hash) as got:
        return not got


def busy_elsewhere(run: RunDir) -> bool:
    """Whether ``run``, or another run with its config hash, is being trained by a live process."""
    return lock_is_held(run) or claim_is_held(run)


def lock_is_held(run: RunDir) -> bool:
    """Whether some live process holds ``run``'s lock (probes by trying to take it)."""
    if not run.lock.exists():
        return False
    with hold_run_lock(run) as got:
        return not got


def display(run: RunDir, *, cached: bool = False) -> tuple[DisplayState, str | None]:
    """(state, why) as a reader should see it: ``running`` split into alive and interrupted,
    ``done`` verified (``corrupt`` with the reason otherwise). ``cached``: see verify_done."""
    from ablate.rundir.verify import state_of

    verdict = state_of(run, cached=cached)
    if verdict.state == "running":
        return ("running" if lock_is_held(run) else "interrupted"), None
    return verdict.state, verdict.problem


def display_state(run: RunDir) -> DisplayState:
    """The state of :func:`display`."""
    return display(run)[0]


# Outputs of an attempt. A claimed run that is not done starts again from scratch, so
# whatever an earlier, unfinished attempt left is removed before the trainer starts.
_ATTEMPT_OUTPUTS = ("telemetry.mcap", "checkpoints", "traceback.txt", "eval.json", "eval.mcap")


def clear_attempt(run: RunDir, *, overwrite_done: bool = False) -> None:
    """Remove what an unfinished attempt left; a verified done run only with ``overwrite_done``.

    A symbolic link among the outputs is refused (UserError naming it), never followed.
    """
    from ablate.rundir.verify import verify_done

    if not overwrite_done and verify_done(run).ok:
        raise RuntimeError(f"{run.path}: refusing to clear a done run")
    run.check_links()
    for name in _ATTEMPT_OUTPUTS:
        target = run.path / name
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
    for events in run.path.glob("events.out.tfevents.*"):  # TensorBoard scalars
        events.unlink(missing_ok=True)
    for tmp in run.path.glob(".*.tmp"):  # atomic writes cut off mid-way
        tmp.unlink(missing_ok=True)


def write_failure(run: RunDir, reason: str, traceback_text: str) -> None:
    """Mark ``run`` failed with a one-line ``reason``; the traceback goes to traceback.txt."""
    from ablate.io import atomic_write_text

    atomic_write_text(
        run.output(run.traceback),
        traceback_text if traceback_text.endswith("\n") else traceback_text + "\n",
    )
    run.write_status("failed", reason=reason)
