"""Config deltas: what one resolved config changes of another, as dotted paths, and back.

A delta of ``other`` against ``base`` is ``(changes, removed)``: ``changes`` maps a dotted
path (``curriculum.levels[3].pos_threshold``) to the value ``other`` holds there, ``removed``
lists the paths ``base`` holds and ``other`` does not. ``apply_delta(base, *delta)``
rebuilds ``other`` exactly (equal canonical JSON, so ``1`` and ``1.0`` stay apart).
Lists of another length, and mappings with a key that is not a plain name, are replaced
whole. Pure stdlib over JSON-like data.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from typing import Any

from ablate.spec.paths import Part, format_path, parse_path
from ablate.spec.record import canonical_json

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def config_delta(base: Any, other: Any) -> tuple[dict[str, Any], list[str]]:
    """``(changes, removed)`` that turn ``base`` into ``other``; both mappings at the top."""
    if not (isinstance(base, dict) and isinstance(other, dict)):
        raise TypeError("a config delta is taken between two mappings")
    changes: dict[str, Any] = {}
    removed: list[str] = []
    _walk(base, other, [], changes, removed)
    return changes, removed


def _same(a: Any, b: Any) -> bool:
    return canonical_json(a) == canonical_json(b)


def _walk(a: Any, b: Any, parts: list[Part], changes: dict[str, Any], removed: list[str]) -> None:
    if _same(a, b):
        return
    if isinstance(a, dict) and isinstance(b, dict) and all(_NAME.match(k) for k in {*a, *b}):
        for key in sorted({*a, *b}):
            if key not in b:
                removed.append(format_path([*parts, key]))
            elif key not in a:
                changes[format_path([*parts, key])] = copy.deepcopy(b[key])
            else:
                _walk(a[key], b[key], [*parts, key], changes, removed)
        return
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b) and parts:
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _walk(x, y, [*parts, i], changes, removed)
        return
    if not parts:
        raise TypeError("the top-level mapping has a key that is not a plain name")
    changes[format_path(parts)] = copy.deepcopy(b)


class DeltaError(ValueError):
    """A path of a delta that does not fit the config it is applied to (``.path`` names it)."""

    def __init__(self, path: str, message: str) -> None:
        super().__init__(message)
        self.path = path
        self.message = message


def apply_delta(base: Any, changes: Mapping[str, Any], removed: Iterable[str] = ()) -> Any:
    """A copy of ``base`` with ``changes`` set and ``removed`` deleted (in sorted path order).

    A path that does not parse, or that leads through a field ``base`` lacks, raises
    ``DeltaError``: a delta adds a key to a mapping it reaches, never a list item.
    """
    out = copy.deepcopy(base)
    for path in sorted(changes):
        holder, last = _holder(out, path)
        holder[last] = copy.deepcopy(changes[path])
    for path in sorted(removed):
        holder, last = _holder(out, path)
        if isinstance(holder, list) or last not in holder:
            raise DeltaError(path, "names no field of the config it removes from")
        del holder[last]
    return out


def _holder(data: Any, path: str) -> tuple[Any, Part]:
    try:
        parts = parse_path(path)
    except ValueError as exc:
        raise DeltaError(path, str(exc)) from None
    node = data
    for depth, part in enumerate(parts[:-1]):
        node = _step(node, part, path, parts[: depth + 1])
    last = parts[-1]
    if isinstance(last, int):
        if not (isinstance(node, list) and last < len(node)):
            raise DeltaError(path, f"{format_path(parts[:-1])} has no item {last}")
    elif not isinstance(node, dict):
        raise DeltaError(path, f"{format_path(parts[:-1]) or 'the config'} is not a mapping")
    return node, last


def _step(node: Any, part: Part, path: str, reached: list[Part]) -> Any:
    if isinstance(part, int):
        if isinstance(node, list) and part < len(node):
            return node[part]
    elif isinstance(node, dict) and part in node:
        return node[part]
    raise DeltaError(path, f"the config has no field {format_path(reached)}")
