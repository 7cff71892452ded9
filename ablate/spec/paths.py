"""Dotted field paths (``curriculum.levels[3].pos_threshold``): parse, get, set, flatten.

These are the paths of the YAML and of the schema's model tree; errors, diff and check
print them so. Pure stdlib over plain JSON-like data (dicts, lists, scalars).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import Any

from ablate.errors import UserError

Part = str | int

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]|(\.)")


def parse_path(path: str) -> list[Part]:
    """'a.b[3].c' -> ['a', 'b', 3, 'c']; ValueError if malformed."""
    parts: list[Part] = []
    pos = 0
    expect_name = True
    while pos < len(path):
        m = _TOKEN.match(path, pos)
        if m is None:
            raise ValueError(f"malformed field path {path!r} at position {pos}")
        name, index, dot = m.groups()
        if name is not None:
            if not expect_name:
                raise ValueError(f"malformed field path {path!r}: missing '.' before {name!r}")
            parts.append(name)
            expect_name = False
        elif index is not None:
            if expect_name:
                raise ValueError(f"malformed field path {path!r}: index without a field")
            parts.append(int(index))
        else:
            if expect_name:
                raise ValueError(f"malformed field path {path!r}: empty segment")
            expect_name = True
        pos = m.end()
    if not parts or expect_name:
        raise ValueError(f"malformed field path {path!r}")
    return parts


def format_path(parts: list[Part] | tuple[Part, ...]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


class Absent:
    """A field present on one side of a comparison only."""

    def __repr__(self) -> str:
        return "<absent>"


ABSENT = Absent()


def flatten(data: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Leaves of ``data`` as (dotted path, value); lists by index, empty containers as leaves."""
    if isinstance(data, dict) and data:
        for key in sorted(data):
            yield from flatten(data[key], f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(data, list | tuple) and data:
        for i, item in enumerate(data):
            yield from flatten(item, f"{prefix}[{i}]")
    else:
        yield prefix, (list(data) if isinstance(data, tuple) else data)


def flatten_aligned(a: Any, b: Any, prefix: str = "") -> Iterator[tuple[str, Any, Any]]:
    """(path, a value, b value) for every leaf of either side; a missing side is ``ABSENT``.

    Lists of different lengths are compared index by index, the extra items of the longer
    one reported whole (``curriculum.levels[13]: <absent> vs {...}``).
    """
    if isinstance(a, dict) and isinstance(b, dict) and (a or b):
        for key in sorted(set(a) | set(b)):
            path = f"{prefix}.{key}" if prefix else str(key)
            yield from flatten_aligned(a.get(key, ABSENT), b.get(key, ABSENT), path)
    elif isinstance(a, list | tuple) and isinstance(b, list | tuple) and (a or b):
        for i in range(max(len(a), len(b))):
            yield from flatten_aligned(
                a[i] if i < len(a) else ABSENT, b[i] if i < len(b) else ABSENT, f"{prefix}[{i}]"
            )
    else:
        yield prefix, a, b


def get_path(data: Any, parts: list[Part]) -> Any:
    current = data
    for p in parts:
        current = current[p]
    return current


def set_path(
    data: Any, path: str, value: Any, *, new_keys_under: frozenset[str] = frozenset(), file: str
) -> None:
    """Set ``path`` in nested ``data`` in place. The path must exist, except a new key of a
    mapping whose own path is in ``new_keys_under`` (e.g. a reward term under ``rewards.loco``)."""
    try:
        parts = parse_path(path)
    except ValueError as exc:
        raise UserError(str(exc), file=file, field=path) from None
    current = data
    for depth, p in enumerate(parts):
        last = depth == len(parts) - 1
        here = format_path(parts[: depth + 1])
        parent = format_path(parts[:depth])
        if isinstance(p, int):
            if not isinstance(current, list):
                raise UserError(f"'{parent}' is not a list; no index [{p}]", file=file, field=path)
            if p >= len(current):
                raise UserError(
                    f"index [{p}] does not exist: '{parent}' has {len(current)} items",
                    file=file,
                    field=path,
                )
        else:
            if not isinstance(current, dict):
                what = "null" if current is None else type(current).__name__
                raise UserError(
                    f"'{parent}' is {what}, not a mapping; set '{parent}' as a whole",
                    file=file,
                    field=path,
                )
            if p not in current and not (last and parent in new_keys_under):
                allowed = ", ".join(sorted(current)) or "(none)"
                raise UserError(
                    f"field '{here}' does not exist; allowed under '{parent or '(top)'}': {allowed}",
                    file=file,
                    field=path,
                )
        if last:
            current[p] = value
        else:
            current = current[p]
