"""Files on disk: atomic writes, the run-directory layout and status. stdlib only.

Every layer that writes into a run directory goes through here, so that no
completed file is ever left half-written: content goes to a temporary file in the
same folder, is fsynced, and is renamed over the target. Files that belong together are
written as a set (:func:`write_files`: all on disk before any is renamed in) or as a
folder swapped in whole (:func:`replace_dir`: the report). A write the filesystem refuses
(a full disk, a read-only mount, no permission) is a ``FileFault``: one line, no traceback.

A run directory is written only inside itself: a target that is a symbolic link, or
lies under one, is refused (:func:`confined`), so a planted link cannot make ablate
write outside its records dir.

Fault injection (the tests' crash suite): ``ABLATE_FAULT=<boundary>`` makes the process
that crosses ``<boundary>`` SIGKILL itself (and, in a launch worker, its launcher: a power
cut at that point) right after the write. Boundaries are the written file's name
(``final.safetensors``, ``telemetry.mcap``, ``eval.json``, ...), ``status.json:<state>``
for status writes; ``<boundary>#k`` stops at the k-th crossing instead of the first.
"""

from __future__ import annotations

import dataclasses
import glob
import hashlib
import json
import os
import secrets
import shutil
import signal
import stat
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from ablate.errors import FileFault, UserError

RunState = Literal["planned", "running", "done", "failed"]
RUN_STATES: tuple[str, ...] = ("planned", "running", "done", "failed")

#: status.json is small; anything bigger is not one of ours.
STATUS_MAX_BYTES = 1 << 20
#: record.json: a resolved config and its provenance are tens of KB
RECORD_MAX_BYTES = 4 << 20

# --------------------------------------------------------------------------- fault injection

FAULT_ENV = "ABLATE_FAULT"
#: pids a fault also kills (a launch worker puts its launcher here).
FAULT_ALSO_KILL: list[int] = []
_crossings: dict[str, int] = {}


def fault_point(boundary: str) -> None:
    """Stop here, with SIGKILL, when ``$ABLATE_FAULT`` names ``boundary`` (see the module doc)."""
    wanted = os.environ.get(FAULT_ENV)
    if not wanted:
        return
    name, _, nth = wanted.partition("#")
    if name != boundary:
        return
    _crossings[boundary] = _crossings.get(boundary, 0) + 1
    if _crossings[boundary] != (int(nth) if nth else 1):
        return
    for pid in FAULT_ALSO_KILL:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    os.kill(os.getpid(), signal.SIGKILL)


# --------------------------------------------------------------------------- writes
#
# Every write below turns the OSError a full disk, a read-only filesystem or a missing
# permission raises into a FileFault (ablate.errors): one line naming the path, what was
# being written and what to do; nothing half-written stays behind. Files are created with
# mode 0o666 and folders with 0o777, less the user's umask (0644 and 0755 under the usual
# 022), so the team sharing a records dir can read it.


def _fsync_dir(folder: Path) -> None:
    dir_fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def make_dirs(folder: Path) -> None:
    """``mkdir -p folder`` (mode 0o777 less the umask); a FileFault naming where it failed."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FileFault.of(exc, doing=f"create the directory {folder}") from None


def _new_file(folder: Path, name: str) -> tuple[int, Path]:
    """A fresh ``.<name>.<random>.tmp`` in ``folder``, open for writing: (fd, path).

    Not ``tempfile.mkstemp``: its files are 0600 whatever the umask; these get 0o666 less it.
    """
    while True:
        tmp = folder / f".{name}.{secrets.token_hex(4)}.tmp"
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0)
            return os.open(tmp, flags, 0o666), tmp
        except FileExistsError:
            continue


def _write_temp(folder: Path, name: str, data: bytes) -> Path:
    """``data`` in a fresh fsynced temporary file beside ``folder / name``; removed on failure."""
    fd, tmp = _new_file(folder, name)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        _unlink_quietly(tmp)
        raise
    return tmp


def _unlink_quietly(path: Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def atomic_write_bytes(path: Path, data: bytes, *, boundary: str | None = None) -> None:
    make_dirs(path.parent)
    try:
        tmp = _write_temp(path.parent, path.name, data)
        try:
            os.replace(tmp, path)
        except BaseException:
            _unlink_quietly(tmp)
            raise
        _fsync_dir(path.parent)
    except OSError as exc:
        raise FileFault.of(exc, doing=f"write {path.name}", path=path) from None
    fault_point(boundary or path.name)


def json_bytes(obj: Any) -> bytes:
    """The bytes ablate writes for a JSON document: indented, keys sorted, no NaN, a newline."""
    return (json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n").encode("utf-8")


def atomic_write_text(path: Path, text: str, *, boundary: str | None = None) -> None:
    atomic_write_bytes(path, text.encode("utf-8"), boundary=boundary)


def atomic_write_json(path: Path, obj: Any, *, boundary: str | None = None) -> None:
    atomic_write_bytes(path, json_bytes(obj), boundary=boundary)


def write_files(folder: Path, files: Mapping[str, bytes]) -> None:
    """Write ``files`` (name -> bytes) into ``folder`` as a set, in their order.

    Every file goes to a temporary one first; only when all are on disk are they renamed
    over their targets, in order (put the file that binds the others last). A full disk or
    any other fault while writing leaves ``folder`` as it was. Each name is a fault boundary.
    """
    make_dirs(folder)
    for name in files:  # what a writer killed between its renames left
        for stale in folder.glob(f".{glob.escape(name)}.*.tmp"):
            if stale.is_file() and not stale.is_symlink():
                _unlink_quietly(stale)
    temps: dict[str, Path] = {}
    try:
        try:
            for name, data in files.items():
                temps[name] = _write_temp(folder, name, data)
        except OSError as exc:
            name = next(n for n in files if n not in temps)
            raise FileFault.of(exc, doing=f"write {name}", path=folder / name) from None
        for name, tmp in list(temps.items()):
            try:
                os.replace(tmp, folder / name)
                _fsync_dir(folder)
            except OSError as exc:
                raise FileFault.of(exc, doing=f"write {name}", path=folder / name) from None
            del temps[name]
            fault_point(name)
    finally:
        for tmp in temps.values():
            _unlink_quietly(tmp)


def replace_dir(target: Path, files: Mapping[str, bytes], *, what: str) -> bool:
    """Make ``target`` a directory holding exactly ``files`` (name -> bytes), swapped in whole.

    The files are written into a temporary directory beside ``target``, fsynced, and the
    two directories are exchanged (``renameat2(RENAME_EXCHANGE)`` where the filesystem has
    it, else two renames, between which ``target`` is briefly absent), then the old one is
    removed: a reader sees the old set or the new one, never a mixture, and a failure leaves
    the old set in place. ``target`` already holding exactly these bytes is left untouched
    (nothing written: a read-only disk is no obstacle). Returns whether it wrote.
    ``what`` names the set in a FileFault (``"the report"``).
    """
    if target.is_symlink():
        raise UserError(
            f"is a symbolic link (to {os.readlink(target)}); ablate writes {what} in place of "
            "no link: remove it",
            file=str(target),
        )
    if target.exists() and not target.is_dir():
        raise UserError(
            f"is not a directory; ablate writes {what} there: remove it", file=str(target)
        )
    if _holds_exactly(target, files):
        return False
    parent = target.parent
    make_dirs(parent)
    _remove_stale(parent, target.name)
    staging = parent / f".{target.name}.{secrets.token_hex(4)}.tmp"
    try:
        try:
            staging.mkdir()
            for name, data in files.items():
                with open(staging / name, "wb") as f:
                    f.write(data)
                    f.flush()
                    os.fsync(f.fileno())
            _fsync_dir(staging)
        except OSError as exc:
            raise FileFault.of(exc, doing=f"write {what}", path=target) from None
        try:
            if not target.exists():
                os.rename(staging, target)
            elif not _exchange(staging, target):
                old = parent / f".{target.name}.{secrets.token_hex(4)}.old"
                os.rename(target, old)
                try:
                    os.rename(staging, target)
                except OSError:
                    os.rename(old, target)  # the old set back in place
                    raise
                staging = old
            _fsync_dir(parent)
        except OSError as exc:
            raise FileFault.of(exc, doing=f"swap in {what}", path=target) from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)  # the new set on failure, else the old one
    return True


def _holds_exactly(folder: Path, files: Mapping[str, bytes]) -> bool:
    if not folder.is_dir():
        return False
    try:
        present = {p.name for p in folder.iterdir()}
        if present != set(files):
            return False
        return all(
            (folder / n).is_file() and (folder / n).read_bytes() == data
            for n, data in files.items()
        )
    except OSError:
        return False  # unreadable: rewritten (or the write says why not)


def _remove_stale(parent: Path, name: str) -> None:
    """Staging folders a killed writer left beside ``parent / name``."""
    try:
        stale = [p for p in parent.iterdir() if p.name.startswith(f".{name}.")]
    except OSError:
        return
    for p in stale:
        if p.suffix in (".tmp", ".old") and p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); False where the system cannot."""
    import ctypes
    import errno

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_int,
        ctypes.c_char_p,
        ctypes.c_uint,
    ]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


@contextmanager
def undone_on_fault(*folders: Path) -> Iterator[list[Path]]:
    """Remove, on an OSError (a full disk) inside the block, each of ``folders`` that did not
    exist when it began: what the block first wrote goes, the records dir is as it was.

    Yields the list of those folders; the block adds any it learns of later (deepest
    are removed first).
    """
    new = [f for f in folders if not f.exists()]
    try:
        yield new
    except OSError:
        for folder in sorted(new, key=lambda p: len(p.parts), reverse=True):
            shutil.rmtree(folder, ignore_errors=True)
        raise


def check_records_dir(records: Path) -> None:
    """A FileFault (exit 2) now, before any work, where ``records`` or a folder above it is a
    file: ``--records`` must name a directory (or where one is to be created)."""
    import errno

    for candidate in (records, *records.parents):
        if candidate.is_file():
            raise FileFault(
                errno.ENOTDIR,
                os.strerror(errno.ENOTDIR),
                str(candidate),
                f"use {records} as the records directory",
            )


def check_writable(folder: Path, *, doing: str) -> None:
    """A FileFault now, before any work, where ``folder`` cannot be written (read-only
    filesystem, no permission); where it can, the write itself still says what went wrong."""
    import errno

    try:
        if os.statvfs(folder).f_flag & os.ST_RDONLY:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(folder))
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OSError(errno.EACCES, os.strerror(errno.EACCES), str(folder))
    except OSError as exc:
        raise FileFault.of(exc, doing=doing) from None


def fsync_file(path: Path) -> None:
    """Flush a file written by other means (an mcap writer) and its folder entry to disk."""
    fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
    _fsync_dir(path.parent)


def sha256_file(path: Path) -> str:
    """sha256 of a regular file's bytes, streamed (UnreadableFile for a FIFO, a device, ...)."""
    h = hashlib.sha256()
    with os.fdopen(open_regular(path, what="file"), "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# --------------------------------------------------------------------------- confinement


def link_in(root: Path, target: Path) -> Path | None:
    """The first symbolic link on the way from ``root`` (exclusive) down to ``target`` (inclusive)."""
    try:
        rel = target.relative_to(root)
    except ValueError:
        return target
    current = root
    for part in rel.parts:
        current = current / part
        if current.is_symlink():
            return current
    return None


def confined(root: Path, target: Path) -> Path:
    """``target`` if ablate may write it: inside ``root``, no ``..``, no symbolic link on the way.

    A UserError names the offending path (and where a link points) otherwise.
    """
    if ".." in target.parts or ".." in root.parts:
        raise UserError(
            "contains '..'; ablate writes only inside its records dir, give the run directory itself",
            file=str(target),
        )
    link = link_in(root, target)
    if link is not None:
        if link == target and not target.is_symlink():
            raise UserError(f"lies outside {root}; ablate writes only inside it", file=str(target))
        raise UserError(
            f"is a symbolic link (to {os.readlink(link)}); ablate follows no links out of a run "
            "directory: remove it",
            file=str(link),
        )
    return target


# --------------------------------------------------------------------------- run directories


# --------------------------------------------------------------------------- reads


class BrokenFile(UserError):
    """A file that is not what it should be: too big, truncated, edited, replaced, unreadable."""


class UnreadableFile(BrokenFile):
    """A file whose bytes the system will not give as a regular file's: a FIFO, a device, a
    socket, a directory, permission denied, an I/O error. Its content is unknown, not wrong."""


def _kind(mode: int) -> str | None:
    """What a file of this mode is, where it is not a regular file (None where it is one)."""
    if stat.S_ISREG(mode):
        return None
    kinds = (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISLNK, "a symbolic link"),
    )
    return next((name for test, name in kinds if test(mode)), "not a regular file")


def _unreadable(path: Path, exc: OSError, what: str) -> UnreadableFile:
    if isinstance(exc, PermissionError):
        return UnreadableFile(
            f"cannot be read: permission denied; ablate needs read access to the {what}",
            file=str(path),
        )
    return UnreadableFile(f"cannot be read as a {what} ({exc.strerror})", file=str(path))


def open_regular(path: Path, *, what: str, links: bool = True) -> int:
    """A file descriptor open for reading on ``path``, which must be a regular file.

    UnreadableFile (one line naming the file and what it is) for a FIFO, a device, a socket
    or a directory, and for permission denied; FileNotFoundError passes through. Nothing that
    is not a regular file is opened (opening a device can act); the open itself is
    O_NONBLOCK, so a FIFO swapped in after the check cannot block it, and the descriptor is
    checked again. ``links=False``: a symbolic link is refused too (O_NOFOLLOW).
    """
    try:
        mode = (os.stat if links else os.lstat)(path).st_mode
        kind = _kind(mode)
        if kind is None:
            nofollow = 0 if links else os.O_NOFOLLOW
            fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC | nofollow)
            kind = _kind(os.fstat(fd).st_mode)
            if kind is None:
                os.set_blocking(fd, True)
                return fd
            os.close(fd)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise _unreadable(path, exc, what) from None
    raise UnreadableFile(f"is {kind}; a {what} is a regular file", file=str(path))


def read_bounded(path: Path, *, limit: int, what: str, links: bool = True) -> bytes:
    """The bytes of the regular file ``path``, at most ``limit`` of them; never blocks.

    Reads ``limit + 1`` bytes at most whatever the file's size says (a file that grows, or
    one whose stat lies, cannot make it read more): BrokenFile when there are more than
    ``limit``. UnreadableFile for what :func:`open_regular` refuses; FileNotFoundError when
    absent.
    """
    fd = open_regular(path, what=what, links=links)
    try:
        size = os.fstat(fd).st_size
        if size > limit:
            raise BrokenFile(
                f"is {size:,} bytes; a {what} is at most {limit:,} bytes", file=str(path)
            )
        chunks: list[bytes] = []
        left = limit + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    except OSError as exc:
        raise _unreadable(path, exc, what) from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > limit:
        raise BrokenFile(
            f"holds more than {limit:,} bytes; a {what} is at most {limit:,} bytes", file=str(path)
        )
    return data


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def read_small_json(path: Path, *, limit: int, what: str) -> Any:
    """Parse a JSON file ablate wrote; BrokenFile (one line naming it) when it is not one,
    UnreadableFile when it cannot be read (:func:`read_bounded`); FileNotFoundError when absent."""
    try:
        is_link = path.is_symlink()
    except OSError as exc:  # its folder cannot be searched
        raise _unreadable(path, exc, what) from None
    if is_link:
        raise BrokenFile(
            f"is a symbolic link (to {os.readlink(path)}); ablate reads no links in a run directory",
            file=str(path),
        )
    data = read_bounded(path, limit=limit, what=what, links=False)
    try:
        return json.loads(data.decode("utf-8"), parse_constant=_refuse_constant)
    except (UnicodeDecodeError, ValueError) as exc:
        why = str(exc).splitlines()[0]
        raise BrokenFile(f"is not a readable {what} ({why})", file=str(path)) from None


def peek_json(path: Path, *, limit: int = RECORD_MAX_BYTES, what: str = "JSON file") -> Any:
    """A run-dir JSON file's content where it can be read as one, None otherwise (absent,
    unreadable, a link, too big, not JSON). For views and orderings that go on past one bad
    file; whatever decides verifies the file instead (:func:`ablate.rundir.verify.verify_done`)."""
    try:
        return read_small_json(path, limit=limit, what=what)
    except (OSError, BrokenFile):
        return None


_STATUS_INTS = ("iteration", "iterations", "attempt", "level", "pid", "env_steps_total")
_STATUS_NUMBERS = (
    "fps",
    "updated_unix",
    "started_unix",
    "setup_s",
    "train_s",
    "setup_cpu_s",
    "train_cpu_s",
)
_STATUS_TEXTS = (
    "reason",
    "host",
    "parent",
    "config_hash",
    "checkpoint_sha256",
    "reused_from",
    "numerics",
)


@dataclass(frozen=True)
class RunStatus:
    """A run's status.json, read: what the launcher, the trainer and reuse wrote of its state.

    Every field but ``state`` is None where the file does not say it. ``state`` is None only
    in :meth:`RunDir.read_status_lenient`'s answer for a status.json absent or unreadable.
    Keys ablate does not know are kept on disk (:meth:`RunDir.write_status` rewrites the
    file's own mapping) and not read here.
    """

    state: RunState | None
    reason: str | None = None
    iteration: int | None = None  # iterations trained so far
    iterations: int | None = None  # the budget's
    fps: float | None = None
    level: int | None = None  # curriculum level
    attempt: int | None = None  # launches that have started it, this one included
    host: str | None = None  # where the running attempt runs
    #: the platform whose floating point the training ran on (ablate.numerics): the same
    #: record and seed give the same bits only on the same platform
    numerics: str | None = None
    pid: int | None = None
    started_unix: float | None = None
    updated_unix: float | None = None
    #: a child of a parent stage: the parent's run dir, relative to the records dir
    parent: str | None = None
    #: a child waiting for its parent: its size, for progress before its record exists
    env_steps_total: int | None = None
    #: done: the manifest, the record's hash and each artifact's sha256 by relative path
    config_hash: str | None = None
    artifacts: Mapping[str, str] | None = None
    checkpoint_sha256: str | None = None
    #: done: sha256 of record.json's bytes when the run finished, so that its provenance and
    #: run section (which config_hash does not cover) cannot change unseen afterwards
    record_sha256: str | None = None
    #: done: seconds to the first update and in all; what the wall-time estimate reads
    setup_s: float | None = None
    train_s: float | None = None
    #: done: the same two spans in CPU seconds of the training process (all its threads);
    #: below the wall time where other work shared the cores
    setup_cpu_s: float | None = None
    train_cpu_s: float | None = None
    #: done by reuse: the donor's run dir, relative to the records dir
    reused_from: str | None = None

    @classmethod
    def from_json(cls, data: Any, *, file: str) -> RunStatus:
        """The status that ``data`` (a parsed status.json) says; BrokenFile naming the field."""
        if not isinstance(data, dict):
            raise BrokenFile(f"is not a JSON object (got {type(data).__name__})", file=file)
        state = data.get("state", "planned")
        if state not in RUN_STATES:
            raise BrokenFile(
                f"is {state!r}; allowed: {', '.join(RUN_STATES)}", file=file, field="state"
            )
        for key in _STATUS_INTS:
            value = data.get(key)
            if value is not None and (type(value) is not int or value < 0):
                raise BrokenFile(
                    f"is {value!r}; allowed: an integer >= 0 or absent", file=file, field=key
                )
        for key in _STATUS_NUMBERS:
            value = data.get(key)
            if value is not None and (type(value) not in (int, float)):
                raise BrokenFile(f"is {value!r}; allowed: a number", file=file, field=key)
        for key in _STATUS_TEXTS:
            value = data.get(key)
            if value is not None and not isinstance(value, str):
                raise BrokenFile(f"is {value!r}; allowed: text", file=file, field=key)
        artifacts = data.get("artifacts")
        if artifacts is not None and not (
            isinstance(artifacts, dict)
            and all(isinstance(k, str) and isinstance(v, str) for k, v in artifacts.items())
        ):
            raise BrokenFile("is not a mapping of file -> sha256", file=file, field="artifacts")
        known = {f.name for f in dataclasses.fields(cls)} - {"state"}
        return cls(state=state, **{k: v for k, v in data.items() if k in known})


@dataclass(frozen=True)
class RunDir:
    """The layout of one run's directory: ``<records>/<sweep>/<run_id>/``."""

    path: Path

    @property
    def records_dir(self) -> Path:
        """``<records>``: a sweep's runs and its parents (``_parents/``) lie two levels down."""
        return self.path.parent.parent

    @property
    def record(self) -> Path:
        return self.path / "record.json"

    @property
    def status(self) -> Path:
        return self.path / "status.json"

    @property
    def telemetry(self) -> Path:
        return self.path / "telemetry.mcap"

    @property
    def checkpoints(self) -> Path:
        return self.path / "checkpoints"

    @property
    def final_checkpoint(self) -> Path:
        return self.checkpoints / "final.safetensors"

    @property
    def init_weights(self) -> Path:
        """sha256 of each module's initial weights, written before the first update."""
        return self.path / "init_weights.json"

    @property
    def eval_json(self) -> Path:
        return self.path / "eval.json"

    @property
    def eval_mcap(self) -> Path:
        return self.path / "eval.mcap"

    @property
    def traceback(self) -> Path:
        return self.path / "traceback.txt"

    @property
    def lock(self) -> Path:
        return self.path / ".run.lock"

    #: every name ablate reads or writes in a run directory; none may be a symbolic link
    NAMES: tuple[str, ...] = (
        "record.json",
        "status.json",
        "telemetry.mcap",
        "checkpoints",
        "eval.json",
        "eval.mcap",
        "eval_render.png",
        "traceback.txt",
        "worker.log",
        ".run.lock",
    )

    def check_links(self) -> None:
        """UserError naming the first symbolic link among the run's files (nothing is written)."""
        if ".." in self.path.parts:
            confined(self.path, self.path)
        for name in self.NAMES:
            target = self.path / name
            if target.is_symlink():
                confined(self.path, target)
        if self.checkpoints.is_dir() and not self.checkpoints.is_symlink():
            for entry in self.checkpoints.iterdir():
                if entry.is_symlink():
                    confined(self.path, entry)

    def output(self, target: Path) -> Path:
        """``target`` (a path in this run directory) if ablate may write it; see :func:`confined`."""
        return confined(self.path, target)

    def read_status(self) -> RunStatus | None:
        """status.json, checked for shape; None when absent; BrokenFile when unreadable."""
        data = self._status_json()
        return None if data is None else RunStatus.from_json(data, file=str(self.status))

    def read_state(self) -> RunState | None:
        """The run's state; None when status.json is absent; BrokenFile when unreadable."""
        status = self.read_status()
        return None if status is None else status.state

    def read_status_lenient(self) -> RunStatus:
        """status.json as far as it can be read: state None when absent or broken (to be rewritten)."""
        try:
            return self.read_status() or RunStatus(state=None)
        except BrokenFile:
            return RunStatus(state=None)

    def _status_json(self) -> Any:
        try:
            return read_small_json(self.status, limit=STATUS_MAX_BYTES, what="status.json")
        except FileNotFoundError:
            return None

    def write_status(self, state: RunState, **fields: Any) -> None:
        """Replace status.json atomically; ``fields`` are :class:`RunStatus` fields to set.

        The file's other keys stay as they were (an absent or broken file starts afresh).
        """
        unknown = set(fields) - {f.name for f in dataclasses.fields(RunStatus)}
        if unknown:
            raise TypeError(f"not RunStatus fields: {', '.join(sorted(unknown))}")
        try:
            current = self._status_json()
            RunStatus.from_json(current, file=str(self.status))
        except BrokenFile:  # absent, broken or unreadable (a FIFO in its place): written afresh
            current = {}
        if state != "done":  # a manifest describes a done run's files, nothing else
            current.pop("artifacts", None)
            current.pop("config_hash", None)
        current.update(fields)
        current["state"] = state
        current["updated_unix"] = time.time()
        atomic_write_json(self.output(self.status), current, boundary=f"status.json:{state}")

    def artifact_paths(self) -> list[Path]:
        """What a done run's manifest binds: every checkpoint and the telemetry."""
        checkpoints = sorted(p for p in self.checkpoints.iterdir() if p.is_file())
        return [*checkpoints, self.telemetry]

    def write_done(self, config_hash: str, **fields: Any) -> None:
        """Mark the run done, last: the manifest binds its record (config hash and the file's
        sha256) and each artifact's sha256.

        The artifacts must be complete and closed (fsynced) before this is called.
        """
        for path in [self.checkpoints, *self.artifact_paths()]:
            self.output(path)
        if not self.final_checkpoint.is_file():
            raise RuntimeError(f"{self.final_checkpoint} is missing; a run without it is not done")
        artifacts = {str(p.relative_to(self.path)): sha256_file(p) for p in self.artifact_paths()}
        self.write_status(
            "done",
            config_hash=config_hash,
            artifacts=artifacts,
            record_sha256=sha256_file(self.record),
            **fields,
        )
