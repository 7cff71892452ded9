"""Reading user files: YAML safe-loaded, validation errors as one line with the dotted path.

Every way a user's file can be wrong (missing, unreadable, binary, YAML syntax, duplicate
key, unknown field, wrong type, out of range) becomes one ``UserError`` naming the file,
the field path, what is wrong and what is allowed.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError
from pydantic_core import PydanticCustomError

from ablate.errors import UserError
from ablate.io import RECORD_MAX_BYTES, read_bounded
from ablate.spec.schema import RunSpec


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key written twice (PyYAML would silently keep the last).

    Merge keys (``<<: *base``) behave as YAML defines them: the merged mappings' keys come
    first, a key written in the mapping itself overrides them, and of several merged
    mappings the first that holds a key gives it. Only keys written explicitly twice in
    one mapping are refused.
    """


_MERGE_TAG = "tag:yaml.org,2002:merge"


#: where a sweep named without its file is looked for (relative: run from the repository root)
SWEEPS_DIR = Path("sweeps")
YAML_SUFFIXES = (".yaml", ".yml")


def sweep_file_for(target: str | Path, sweeps_dir: Path = SWEEPS_DIR) -> Path:
    """The file a sweep argument names: a shipped sweep's name (``critic_only``) is
    ``sweeps/critic_only.yaml``; anything else is the path it says."""
    path = Path(target)
    shipped = sweeps_dir / f"{target}.yaml"
    if path.suffix not in YAML_SUFFIXES and shipped.is_file():
        return shipped
    return path


def _construct_mapping(
    loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False
) -> dict[Any, Any]:
    seen: set[Any] = set()
    for key_node, _ in node.value:
        if key_node.tag == _MERGE_TAG:
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            given_twice = key in seen
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, f"a key is a {type(key).__name__}, not a scalar", key_node.start_mark
            ) from None
        if given_twice:
            raise yaml.constructor.ConstructorError(
                None, None, f"key '{key}' is given twice", key_node.start_mark
            )
        seen.add(key)
    # merged pairs first, then the mapping's own: a later pair wins, as the spec says
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        out[loader.construct_object(key_node, deep=deep)] = loader.construct_object(
            value_node, deep=deep
        )
    return out


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)

#: Size bounds, checked before any parsing: a spec or sweep is a few KB; its expanded
#: form (anchors and aliases followed) a few thousand values, a few levels deep.
MAX_YAML_BYTES = 256 * 1024
MAX_YAML_VALUES = 100_000
MAX_YAML_DEPTH = 32
MAX_JSON_BYTES = 256 << 20
MAX_RECORD_BYTES = RECORD_MAX_BYTES


def read_text_file(path: Path, *, what: str = "file", limit: int = MAX_JSON_BYTES) -> str:
    """The file's text, or a UserError saying why it cannot be had (``limit``: most bytes).

    Read through :func:`ablate.io.read_bounded`: a regular file only (a FIFO, a device, a
    socket or a directory is refused, naming what it is, and never blocks), at most
    ``limit`` bytes whatever its size says. Those refusals are BrokenFile (UnreadableFile
    where the system will not give the bytes), UserErrors naming the file.
    """
    name = str(path)
    try:
        data = read_bounded(path, limit=limit, what=what)
    except FileNotFoundError:
        raise UserError(f"no such {what}", file=name) from None
    except OSError as exc:  # ENOTDIR, ELOOP: a path that cannot lead to a file
        raise UserError(f"cannot read {what}: {exc.strerror}", file=name) from None
    if b"\0" in data:
        raise UserError(f"is a binary file, expected a {what} (UTF-8 text)", file=name)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(
            f"is not UTF-8 text (undecodable byte at offset {exc.start}: a binary file?); expected a {what}",
            file=name,
        ) from None


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number ablate writes")


def read_json_file(
    path: Path, *, what: str = "JSON file", hint: str = "", limit: int = MAX_JSON_BYTES
) -> Any:
    """Parse a JSON file, or a UserError naming the file and where the JSON breaks (``hint`` appended).

    NaN and Infinity are refused: ablate never writes them.
    """
    text = read_text_file(path, what=what, limit=limit)
    try:
        return json.loads(text, parse_constant=_no_constant)
    except ValueError as exc:
        if not isinstance(exc, json.JSONDecodeError):
            raise UserError(
                f"is not valid JSON ({exc})" + (f"; {hint}" if hint else ""), file=str(path)
            ) from None
        where = f"line {exc.lineno}, column {exc.colno}: {exc.msg}"
        raise UserError(
            f"is not valid JSON ({where})" + (f"; {hint}" if hint else ""), file=str(path)
        ) from None


def load_yaml(path: Path, *, what: str = "YAML file") -> dict[str, Any]:
    """Safe-load a YAML mapping. Empty files and non-mapping documents are refused."""
    text = read_text_file(path, what=what, limit=MAX_YAML_BYTES)
    try:
        data = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except RecursionError:
        raise UserError(
            f"nests too deep to read; a {what} is at most {MAX_YAML_DEPTH} levels deep",
            file=str(path),
        ) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "unknown position"
        problem = exc.problem or exc.context or "invalid YAML"
        raise UserError(f"YAML syntax error at {where}: {problem}", file=str(path)) from None
    except yaml.YAMLError as exc:
        raise UserError(f"YAML syntax error: {exc}", file=str(path)) from None
    if data is None:
        raise UserError(
            f"is empty; expected a {what} holding a mapping (write {{}} for all defaults)",
            file=str(path),
        )
    if not isinstance(data, dict):
        raise UserError(
            f"top level is a {type(data).__name__}, expected a mapping of field: value",
            file=str(path),
        )
    check_expanded_size(data, file=str(path), what=what)
    return data


def check_expanded_size(data: Any, *, file: str, what: str) -> None:
    """Refuse data whose expanded form (aliases followed) exceeds the bounds, before validation.

    Walks at most ``MAX_YAML_VALUES`` values, so a billion-laughs document costs nothing.
    """
    count = 0
    stack: list[tuple[Any, int]] = [(data, 1)]
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > MAX_YAML_VALUES:
            raise UserError(
                f"expands (anchors and aliases followed) to more than {MAX_YAML_VALUES:,} values; "
                f"a {what} holds far fewer",
                file=file,
            )
        if depth > MAX_YAML_DEPTH:
            raise UserError(
                f"nests more than {MAX_YAML_DEPTH} levels deep; a {what} needs far fewer",
                file=file,
            )
        if isinstance(value, dict):
            stack.extend((v, depth + 1) for v in value.values())
            count += len(value)  # the keys
        elif isinstance(value, list):
            stack.extend((v, depth + 1) for v in value)


def dotted(loc: tuple[int | str, ...]) -> str:
    """('curriculum', 'levels', 3, 'pos_threshold') -> 'curriculum.levels[3].pos_threshold'."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _model_at(model: type[BaseModel], loc: tuple[int | str, ...]) -> type[BaseModel] | None:
    """The model class reached by walking ``loc`` from ``model`` (None where it is not a model)."""
    import typing

    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        if not (isinstance(current, type) and issubclass(current, BaseModel)):
            return None
        field = current.model_fields.get(part)
        if field is None:
            return None
        ann = field.annotation
        # Unwrap Optional / tuple[...] / Union to the first BaseModel inside.
        stack, found = [ann], None
        while stack:
            t = stack.pop(0)
            if isinstance(t, type) and issubclass(t, BaseModel):
                found = t
                break
            stack.extend(typing.get_args(t))
        current = found if found is not None else ann
    return current if isinstance(current, type) and issubclass(current, BaseModel) else None


_TYPE_TAGS = {
    "float",
    "int",
    "str",
    "bool",
    "none",
    "list",
    "tuple",
    "dict",
    "literal",
    "constrained-float",
}


def _clean_loc(loc: tuple[int | str, ...]) -> tuple[int | str, ...]:
    """Drop pydantic's union-member tags (``'float'``, ``'function-after[...]'``) from a location."""
    out: list[int | str] = []
    for part in loc:
        if isinstance(part, str) and (part in _TYPE_TAGS or not part.replace("_", "a").isalnum()):
            continue
        out.append(part)
    return tuple(out)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


#: the error type of :func:`field_error`
FIELD_ERROR = "ablate_field"


def field_error(field: str, message: str) -> PydanticCustomError:
    """A model validator's error about ``field`` (dotted, from that model), to raise.

    Carries the field and the message as data: :func:`validation_message` reports them as
    they are, where pydantic's own location would name the validator, not the field.
    """
    return PydanticCustomError(FIELD_ERROR, "{message}", {"field": field, "message": message})


def validation_message(err: ValidationError, model: type[BaseModel]) -> tuple[str, str]:
    """(dotted field path, one-line message) for the first error of ``err``."""
    first = err.errors()[0]
    loc = _clean_loc(tuple(first["loc"]))
    path = dotted(loc) or "(top level)"
    kind = first["type"]
    if kind == FIELD_ERROR:
        ctx = first["ctx"]  # the field is relative to the model that raised it, at ``loc``
        path = f"{dotted(loc)}.{ctx['field']}" if loc else ctx["field"]
        msg = ctx["message"]
    elif kind == "extra_forbidden":
        parent = _model_at(model, loc[:-1])
        allowed = ", ".join(parent.model_fields) if parent else "see the schema"
        msg = f"unknown field '{loc[-1]}'; allowed: {allowed}"
    else:
        msg = first["msg"]
        msg = msg[0].lower() + msg[1:]
        if msg.startswith("value error, "):
            msg = msg[len("value error, ") :]
        if kind not in ("missing", "value_error") and "input" in first:
            msg += f", got {_short(first['input'])}"
    more = len(err.errors()) - 1
    if more:
        msg += f" (and {more} more error{'s' if more > 1 else ''})"
    return path, msg


def validate_model(model: type[BaseModel], data: Any, *, file: str, prefix: str = "") -> Any:
    """``model.model_validate(data)``; a ValidationError becomes one UserError line."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        path, msg = validation_message(err, model)
        if prefix:
            path = f"{prefix}.{path}" if path != "(top level)" else prefix
        raise UserError(msg, file=file, field=path) from None


def load_spec(path: Path) -> RunSpec:
    """Read a run-spec YAML. Bad input -> UserError naming the file and the dotted field path."""
    data = load_yaml(path, what="run-spec YAML file")
    return validate_model(RunSpec, data, file=str(path))


def with_file(err: UserError, file: str) -> UserError:
    """The same error, naming ``file`` (resolution knows field paths, not files)."""
    if err.file is not None:
        return err
    return UserError(err.message, file=file, field=err.field)
