"""Reading a trainer's YAML dump: exactly the Python tags a dump needs, as plain data.

Trainers dump their configs with Python YAML tags that neither ``yaml.safe_load`` nor a
plain loader reads: mjlab / Isaac Lab write ``!!python/tuple`` and ``!!python/name:mod.fn``,
rl-zoo3 writes its hyperparameters as ``!!python/object/apply:collections.OrderedDict``;
mjlab 1.6 also writes ``!!python/object/apply:builtins.slice`` and its own enums as
``!!python/object/apply:mjlab.actuator.actuator.TransmissionType [joint]``.
An adapter names the tags its trainer writes; each becomes plain data (a tuple a list, a
name tag its dotted string, an OrderedDict a dict). ``apply`` names the callables whose
``!!python/object/apply:`` calls a dump may hold (an exact dotted name, or a package prefix
ending in ``.``); each such call becomes the string ``name(arg, ...)`` of its scalar
arguments, never called. Every other Python tag, and every tag
no constructor knows, is refused with one line naming the file, the line and the tag.
Nothing is ever imported, executed or unpickled.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

from ablate.errors import UserError
from ablate.spec.loading import check_expanded_size, read_text_file

__all__ = ["DUMP_TAGS", "MAX_DUMP_BYTES", "load_dump_yaml"]

#: A dump is larger than a sweep (mjlab's env.yaml is ~1,600 lines) but still small.
MAX_DUMP_BYTES = 4 << 20

_PY = "tag:yaml.org,2002:python/"
_TUPLE = _PY + "tuple"
_NAME = _PY + "name:"
_ORDERED_DICT = _PY + "object/apply:collections.OrderedDict"
_APPLY = _PY + "object/apply:"

#: The tags an adapter may allow, by the short name it writes them with.
DUMP_TAGS: dict[str, str] = {
    "python/tuple": _TUPLE,
    "python/name": _NAME,
    "python/object/apply:collections.OrderedDict": _ORDERED_DICT,
}


class _Refused(Exception):
    def __init__(self, tag: str, line: int) -> None:
        self.tag = tag
        self.line = line


def _tuple(loader: yaml.SafeLoader, node: yaml.Node) -> list[Any]:
    return list(loader.construct_sequence(node, deep=True))  # type: ignore[arg-type]


def _name(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> str:
    return suffix


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[Any, Any]:
    # OrderedDict(args[0]): one argument, a list of [key, value] pairs.
    if isinstance(node, yaml.MappingNode):  # the long form: {args: [[...]], ...}
        mapping = loader.construct_mapping(node, deep=True)
        args = mapping.get("args") or [[]]
    else:
        args = loader.construct_sequence(node, deep=True)  # type: ignore[arg-type]
    pairs = args[0] if args else []
    out: dict[Any, Any] = {}
    for pair in pairs:
        if not isinstance(pair, list | tuple) or len(pair) != 2:
            raise _Refused(
                "python/object/apply:collections.OrderedDict (not key-value pairs)",
                node.start_mark.line + 1,
            )
        out[pair[0]] = pair[1]
    return out


def _applies(callable_name: str, apply: frozenset[str]) -> bool:
    return callable_name in apply or any(
        p.endswith(".") and callable_name.startswith(p) for p in apply
    )


def _call_text(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> str:
    """``name(arg, ...)``: a call of scalar arguments as text (a slice's bounds, an enum's value)."""
    args = loader.construct_sequence(node) if isinstance(node, yaml.SequenceNode) else None
    if args is None or not all(a is None or isinstance(a, str | int | float | bool) for a in args):
        raise _Refused(
            _APPLY + suffix + " (arguments other than a list of scalars)", node.start_mark.line + 1
        )
    return f"{suffix}({', '.join(repr(a) for a in args)})"


def _loader(allowed: frozenset[str], apply: frozenset[str] = frozenset()) -> type[yaml.SafeLoader]:
    class DumpLoader(yaml.SafeLoader):
        pass

    if _TUPLE in allowed:
        DumpLoader.add_constructor(_TUPLE, _tuple)
    if _NAME in allowed:
        DumpLoader.add_multi_constructor(_NAME, _name)
    if _ORDERED_DICT in allowed:
        DumpLoader.add_constructor(_ORDERED_DICT, _ordered_dict)

    if apply:

        def apply_call(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Any:
            if not _applies(suffix, apply):
                raise _Refused(_APPLY + suffix, node.start_mark.line + 1)
            return _call_text(loader, suffix, node)

        DumpLoader.add_multi_constructor(_APPLY, apply_call)

    def refuse(loader: yaml.SafeLoader, suffix: str, node: yaml.Node) -> Any:
        raise _Refused(_PY + suffix, node.start_mark.line + 1)

    def unknown(loader: yaml.SafeLoader, node: yaml.Node) -> Any:
        raise _Refused(str(node.tag), node.start_mark.line + 1)

    # multi constructors are tried after exact ones, so an allowed tag still wins
    DumpLoader.add_multi_constructor(_PY, refuse)
    DumpLoader.add_constructor(None, unknown)  # type: ignore[arg-type]
    return DumpLoader


def _short(tag: str) -> str:
    return "!!" + tag.removeprefix("tag:yaml.org,2002:")


def load_dump_yaml(
    path: Path, *, tags: Iterable[str] = (), apply: Iterable[str] = (), what: str = "config dump"
) -> Any:
    """Parse one dump file; ``tags``: the short names (``DUMP_TAGS`` keys) it may hold;
    ``apply``: the callables its ``!!python/object/apply:`` calls may name (``.``-ended: a
    package prefix).

    Returns plain data (dicts, lists, str, int, float, bool, None). A refused tag, a YAML
    syntax error, an oversized or over-deep document is a UserError naming the file.
    """
    tags = tuple(tags)
    allowed = frozenset(DUMP_TAGS[t] for t in tags)
    applied = frozenset(apply)
    path = Path(path)
    text = read_text_file(path, what=what, limit=MAX_DUMP_BYTES)
    try:
        data = yaml.load(text, Loader=_loader(allowed, applied))  # noqa: S506 - a SafeLoader subclass
    except _Refused as exc:
        allowed_text = (
            ", ".join(
                [_short(DUMP_TAGS[t]) for t in sorted(tags)]
                + [
                    f"!!python/object/apply:{a}{'*' if a.endswith('.') else ''}"
                    for a in sorted(applied)
                ]
            )
            or "none"
        )
        raise UserError(
            f"line {exc.line}: tag {_short(exc.tag)} is not read (nothing in a dump is "
            f"executed or unpickled); Python tags allowed in a {what}: {allowed_text}",
            file=str(path),
        ) from None
    except RecursionError:
        raise UserError(f"nests too deep to read as a {what}", file=str(path)) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown position"
        raise UserError(
            f"YAML syntax error at {where}: {exc.problem or exc.context or 'invalid YAML'}",
            file=str(path),
        ) from None
    except yaml.YAMLError as exc:
        raise UserError(f"YAML syntax error: {exc}", file=str(path)) from None
    check_expanded_size(data, file=str(path), what=what)
    return data
