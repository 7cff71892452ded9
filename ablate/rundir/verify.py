"""The integrity chain of a run directory: is this run done, and is what it holds its own?

A run is ``done`` only when its files say so and prove it:

- ``record.json`` verifies (:func:`ablate.spec.record.read_record`: the config hash, and the
  ``run`` labels follow from the hashed config), names this run directory's id and sweep,
  and is a regular file in it;
- ``status.json`` says ``done`` and holds a manifest: the record's ``config_hash`` and the
  sha256 of every artifact (each checkpoint, ``final.safetensors`` among them, and
  ``telemetry.mcap``), written last, after the artifacts were closed and fsynced;
- every artifact exists, is a regular file inside the run directory and has that sha256.

:func:`verify_done` says whether all of that holds (a :class:`Verdict` with the first
reason it does not); launch, status, ``check --records``, eval and report ask it before
they use a run. ``eval.json`` is bound to its run by
:func:`ablate.rundir.binding.check_eval`.

stdlib + the spec layer: no torch, no mujoco (``check --records`` hashes files, it
loads no model).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from ablate.errors import UserError
from ablate.io import BrokenFile, RunDir, RunStatus, UnreadableFile, link_in, sha256_file

#: What a reader sees of a run directory, before the lock decides running vs interrupted.
#: ``corrupt``: its files fail verification (the reason says which and why); not done.
#: ``unreadable``: the system will not give its files (permission denied, a FIFO or a
#: device where a file belongs): what they hold is unknown. ``missing``: no status.json.
Verified = Literal["planned", "running", "done", "failed", "corrupt", "missing", "unreadable"]

FINAL = "checkpoints/final.safetensors"
TELEMETRY = "telemetry.mcap"


@dataclass(frozen=True)
class Verdict:
    """What a run's files prove. ``state`` is ``done`` only when ``ok``; ``problem`` says why not."""

    state: Verified
    problem: str | None = None
    status: RunStatus | None = None
    config_hash: str | None = None

    @property
    def ok(self) -> bool:
        return self.state == "done"

    @property
    def final_checkpoint_sha256(self) -> str | None:
        if not self.ok or self.status is None:
            return None
        return (self.status.artifacts or {}).get(FINAL)


def _record_problem(run: RunDir, *, done: bool = False) -> tuple[str | None, str | None]:
    """(problem, config_hash) of the run's record: read, verified, and naming this run dir;
    ``done``: of a run that says done, whose stage (if any) must be bound."""
    from ablate.spec.record import read_record

    if run.record.is_symlink():
        return f"{run.record}: is a symbolic link; a record is a regular file in its run dir", None
    try:
        record = read_record(run.record)
    except UnreadableFile:
        raise  # not a wrong record: one the system does not give (verify_done says unreadable)
    except UserError as err:
        return str(err), None
    from ablate.spec.stage import pending_paths

    pending = pending_paths(record.config) if done else []
    if pending:  # training refuses a pending stage, so a done one was never trained from it
        return (
            f"{run.record}: config.{pending[0]}: is pending, but the run says done: a child "
            "trains only once its parent's checkpoint sha256 is bound into its record",
            record.config_hash,
        )
    if record.run is not None:
        # absolute: a run dir given as '.' or as its bare name has no parent in its own path
        where = run.path.absolute()
        if record.run.run_id != where.name:
            return (
                f"{run.record}: run.run_id: is {record.run.run_id!r}, but the record lies in "
                f"{where.name!r}; a record belongs to the run directory it names",
                record.config_hash,
            )
        if record.run.sweep != where.parent.name:
            return (
                f"{run.record}: run.sweep: is {record.run.sweep!r}, but the run lies under "
                f"{where.parent.name!r}",
                record.config_hash,
            )
    return None, record.config_hash


def artifact_problem(run: RunDir, status: RunStatus, config_hash: str | None) -> str | None:
    """Why a ``done`` status does not prove its files (None: it does). Hashes every artifact."""
    where = str(run.status)
    artifacts = status.artifacts
    if not artifacts:
        return f"{where}: says done but holds no artifact manifest (artifacts); the run is not done"
    if config_hash is not None and status.config_hash != config_hash:
        return (
            f"{where}: config_hash: is {str(status.config_hash)[:12]}, the record's is "
            f"{config_hash[:12]}: these files are not this record's run"
        )
    if status.record_sha256 is not None:  # done runs before this field bind no record bytes
        got = sha256_file(run.record)
        if got != status.record_sha256:
            return (
                f"{run.record}: sha256 {got[:12]} differs from the {status.record_sha256[:12]} "
                "recorded when the run finished: its provenance or run section was edited"
            )
    for required in (FINAL, TELEMETRY):
        if required not in artifacts:
            return f"{where}: artifacts: names no {required}; a done run has one"
    for rel, digest in sorted(artifacts.items()):
        path = run.path / rel
        if ".." in Path(rel).parts or Path(rel).is_absolute():
            return f"{where}: artifacts: {rel!r} lies outside the run directory"
        link = link_in(run.path, path)
        if link is not None:
            return f"{link}: is a symbolic link; a run's artifacts are regular files in it"
        if not path.exists():
            return f"{path}: is missing; the run is marked done with it"
        got = sha256_file(path)  # UnreadableFile where it is a FIFO, a device, a directory
        if got != digest:
            return (
                f"{path}: sha256 {got[:12]} differs from the {digest[:12]} recorded when the run "
                "finished: the file was changed, truncated or replaced"
            )
    return None


_CACHE: dict[Path, tuple[tuple[Any, ...], Verdict]] = {}
_RECORD_CACHE: dict[Path, tuple[tuple[Any, ...], str | None]] = {}


def _signature(run: RunDir, artifacts: Mapping[str, str] | None) -> tuple[Any, ...]:
    """What a verdict depends on, as file identities (inode, size, mtime)."""
    paths = [run.status, run.record] + [run.path / rel for rel in artifacts or {}]
    out: list[Any] = []
    for p in paths:
        try:
            st = p.lstat()
            out.append((str(p), st.st_ino, st.st_size, st.st_mtime_ns))
        except OSError:
            out.append((str(p), None))
    return tuple(out)


def _access_problem(run: RunDir) -> str | None:
    """Why the system will not let this run's directory be examined (None: it will)."""
    try:
        run.status.lstat()  # fails with EACCES where the run dir cannot be searched
        os.listdir(run.path)  # and where it cannot be listed
    except FileNotFoundError:
        return None
    except PermissionError:
        return f"{run.path}: cannot be read: permission denied; ablate needs read access to it"
    except NotADirectoryError:
        return f"{run.path}: is not a directory; a run directory is one"
    except OSError as exc:
        return f"{run.path}: cannot be read ({exc.strerror})"
    return None


def verify_done(run_dir: Path | RunDir, *, cached: bool = False) -> Verdict:
    """What ``run_dir``'s files prove; see the module docstring. Never raises on bad files.

    ``unreadable`` where the system will not give a file the verdict rests on (the run
    dir, status.json, record.json, an artifact); ``corrupt`` where a file's content is wrong.
    ``cached``: reuse the last verdict while no file it rests on changed identity (size,
    mtime, inode): for a live view redrawn every second. Decisions never use the cache.
    """
    run = run_dir if isinstance(run_dir, RunDir) else RunDir(Path(run_dir))
    problem = _access_problem(run)
    if problem is not None:
        return Verdict("unreadable", problem)
    try:
        return _verify_done(run, cached=cached)
    except UnreadableFile as err:
        return Verdict("unreadable", str(err))


def _verify_done(run: RunDir, *, cached: bool) -> Verdict:
    try:
        status = run.read_status()
    except UnreadableFile:
        raise
    except BrokenFile as err:
        return Verdict("corrupt", str(err))
    if status is None:
        return Verdict("missing", f"{run.status}: is missing")
    if status.state != "done":
        return Verdict(status.state or "planned", status.reason, status)
    signature = _signature(run, status.artifacts) if cached else ()
    if cached and run.path in _CACHE and _CACHE[run.path][0] == signature:
        return _CACHE[run.path][1]
    problem, config_hash = _record_problem(run, done=True)
    if problem is None:
        problem = artifact_problem(run, status, config_hash)
    verdict = (
        Verdict("corrupt", problem, status, config_hash)
        if problem is not None
        else Verdict("done", None, status, config_hash)
    )
    if cached:
        _CACHE[run.path] = (signature, verdict)
    return verdict


def state_of(run: RunDir, *, cached: bool = False) -> Verdict:
    """Like :func:`verify_done`, and a run whose record does not verify is ``corrupt`` in any state."""
    verdict = verify_done(run, cached=cached)
    if verdict.state in ("planned", "running", "failed"):
        if cached:
            signature = _signature(run, None)[1:]
            hit = _RECORD_CACHE.get(run.path)
            if hit is None or hit[0] != signature:
                try:
                    hit = (signature, _record_problem(run)[0])
                except UnreadableFile as err:
                    return Verdict("unreadable", str(err), verdict.status)
                _RECORD_CACHE[run.path] = hit
            problem = hit[1]
        else:
            try:
                problem, _ = _record_problem(run)
            except UnreadableFile as err:
                return Verdict("unreadable", str(err), verdict.status)
        if problem is not None:
            return Verdict("corrupt", problem, verdict.status)
    return verdict
