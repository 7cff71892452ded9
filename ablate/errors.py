"""User-facing errors: one line, exit code 2, no traceback, nothing written."""

from __future__ import annotations


class UserError(Exception):
    """Bad input. ``str(err)`` is the whole message: file, field path, what is wrong, what is allowed."""

    exit_code = 2

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None) -> None:
        parts = [p for p in (file, field) if p]
        prefix = ": ".join(parts)
        super().__init__(f"{prefix}: {message}" if prefix else message)
        self.file = file
        self.field = field
