"""User-facing errors: one line, exit code 2, no traceback, nothing written."""

from __future__ import annotations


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
