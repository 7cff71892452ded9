"""User-facing errors, one line each: bad input (``UserError``, exit 2) and the filesystem
refusing a read or write (``FileFault``, exit 1, or 2 for a path of the wrong kind).
"""

from __future__ import annotations

import errno
from pathlib import Path


class UserError(Exception):
    """Bad input, as data: ``message`` (what is wrong, what is allowed), ``file`` and ``field``.

    ``str(err)`` is the one line a user sees, ``file: field: message`` without the parts
    that are ``None``. Code that re-raises under another file or field reads the parts,
    never the rendered line.
    """

    exit_code = 2

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None) -> None:
        self.message = message
        self.file = file
        self.field = field
        super().__init__(": ".join([*(p for p in (file, field) if p), message]))


#: errno values that mean the path given is the wrong kind of thing (a bad argument: exit 2);
#: every other one is the environment refusing (disk full, read-only, no permission: exit 1)
_BAD_PATH_ERRNOS = frozenset(
    {errno.ENOTDIR, errno.EISDIR, errno.ENOENT, errno.ENAMETOOLONG, errno.ELOOP}
)

_WHAT_TO_DO = {
    errno.ENOSPC: "free space on that disk (or give --records a folder on another), then run "
    "the command again",
    errno.EDQUOT: "free space within your disk quota (or give --records a folder on another "
    "disk), then run the command again",
    errno.EROFS: "its filesystem is mounted read-only: remount it read-write, or work on a "
    "writable copy",
    errno.EACCES: "the user running ablate lacks permission there: fix its owner or mode "
    "(chown/chmod), or run as a user who has it",
    errno.EPERM: "the filesystem does not permit this: fix its owner or mode (chown/chmod), or "
    "run as a user who may",
    errno.ENOTDIR: "it is a file, where ablate needs a directory: give a directory",
    errno.EISDIR: "it is a directory where a file belongs: remove it or give another path",
    errno.ENOENT: "it does not exist: give an existing path",
    errno.EIO: "the disk reported an I/O error: check the disk, then run the command again",
}


class FileFault(OSError):
    """The filesystem refused a read or write at one of ablate's boundaries, as one line.

    An ``OSError`` (``errno``, ``strerror``, ``filename`` as the original's), so code that
    tolerates an optional file (a cache) still does; ``doing`` says what ablate was doing
    (``"write status.json"``). ``exit_code``: 2 where the path given is the wrong kind of
    thing (a file for a directory), 1 where the environment refused (disk full, read-only
    filesystem, no permission). ``str(err)``: ``path: cannot DOING (strerror); what to do``.
    """

    def __init__(
        self, errno_: int | None, strerror: str | None, filename: str | None, doing: str
    ) -> None:
        super().__init__(errno_, strerror, filename)
        self.doing = doing

    @classmethod
    def of(cls, exc: OSError, *, doing: str, path: object | None = None) -> FileFault:
        """``exc`` at ``path`` (default: the path ``exc`` names) while ablate was ``doing``."""
        if isinstance(exc, FileFault):
            return exc
        where = exc.filename if path is None else path
        if exc.errno == errno.ENOTDIR and where is not None:
            where = _file_on_the_way(Path(str(where)))
        return cls(
            exc.errno, exc.strerror or str(exc), None if where is None else str(where), doing
        )

    def __reduce__(self) -> tuple[type, tuple[object, ...]]:  # crosses process boundaries
        return type(self), (self.errno, self.strerror, self.filename, self.doing)

    @property
    def exit_code(self) -> int:
        return 2 if self.errno in _BAD_PATH_ERRNOS else 1

    @property
    def message(self) -> str:
        advice = _WHAT_TO_DO.get(self.errno or 0)
        return f"cannot {self.doing} ({self.strerror})" + (f"; {advice}" if advice else "")

    def __str__(self) -> str:
        return self.message if self.filename is None else f"{self.filename}: {self.message}"


def _file_on_the_way(path: Path) -> Path:
    """The file among ``path`` and its parents that stands where a directory must (ENOTDIR)."""
    for candidate in (path, *path.parents):
        if candidate.is_file():
            return candidate
    return path
