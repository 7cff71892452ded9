"""Editing spec mappings: merge, set one dotted path, validate, with errors naming the field.

A sweep's base, budgets, ``--set`` items, varied values and a parent stage are all
overrides of a run-spec mapping (``RunSpec.model_dump(mode="json")``). Each step is
validated against :class:`RunSpec` at once, so an error names the file and the dotted path
that caused it, not a later one.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from ablate.errors import UserError
from ablate.spec.loading import validation_message
from ablate.spec.paths import parse_path, set_path
from ablate.spec.schema import RunSpec

# Mappings whose keys are names (reward terms), where an override may add a key.
NAME_KEYED: frozenset[str] = frozenset({"rewards.loco", "rewards.arm"})


def spec_dump(spec: RunSpec) -> dict[str, Any]:
    return spec.model_dump(mode="json")


def validated(data: dict[str, Any], *, file: str, field_prefix: str) -> dict[str, Any]:
    """Validate a spec mapping; errors name ``file`` and ``field_prefix`` + the spec path."""
    try:
        return spec_dump(RunSpec.model_validate(data))
    except ValidationError as err:
        path, msg = validation_message(err, RunSpec)
        full = f"{field_prefix}.{path}" if field_prefix else path
        raise UserError(msg, file=file, field=full) from None


def deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``over`` merged in, mapping by mapping (neither is changed)."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def override(
    data: dict[str, Any],
    path: str,
    value: Any,
    *,
    file: str,
    field_prefix: str,
    label: str | None = None,
) -> dict[str, Any]:
    """``data`` with ``path`` set to ``value``, validated; errors name ``label`` (default prefix.path)."""
    out = copy.deepcopy(data)
    if label is None:
        label = f"{field_prefix}.{path}" if field_prefix else path
    try:
        set_path(out, path, value, new_keys_under=NAME_KEYED, file=file)
    except UserError as err:
        raise UserError(err.message, file=file, field=label) from None
    try:
        return spec_dump(RunSpec.model_validate(out))
    except ValidationError as err:
        sub, msg = validation_message(err, RunSpec)
        # an error inside the overridden value is the override's; elsewhere, its own path
        raise UserError(
            msg, file=file, field=label if sub.startswith(path) or sub == "(top level)" else sub
        ) from None


def canonical(value: Any) -> str:
    """One text per JSON value (sorted keys, no spaces): equal values, equal texts."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def path_problem(path: str) -> str | None:
    """Why ``path`` cannot be varied or overridden (malformed, or the seed); None when it can."""
    try:
        parts = parse_path(path)
    except ValueError as exc:
        return str(exc)
    if parts[0] == "seed":
        return "the seed is not a field to vary or override here; use seeds: (or --seeds N)"
    return None


def under(path: str, root: str) -> bool:
    """Whether dotted ``path`` is ``root`` or lies inside it."""
    return path == root or path.startswith(root + ".") or path.startswith(root + "[")


def leaf(data: dict[str, Any], path: str) -> Any:
    """The value at dotted ``path`` in ``data`` (the path exists: it was validated)."""
    current: Any = data
    for p in parse_path(path):
        current = current[p]
    return current


def relocate(spec: dict[str, Any], spec_dir: Path) -> dict[str, Any]:
    """Relative paths inside an extended spec are relative to that spec's own folder."""
    robot = spec.get("robot") or {}
    mjcf = robot.get("mjcf")
    if isinstance(mjcf, str) and not Path(mjcf).is_absolute() and not mjcf.startswith(("$", "~")):
        robot["mjcf"] = str((spec_dir / mjcf).resolve())
    for t in spec.get("transfer") or []:
        ckpt = t.get("checkpoint")
        if (
            isinstance(ckpt, str)
            and not Path(ckpt).is_absolute()
            and not ckpt.startswith(("$", "~"))
        ):
            t["checkpoint"] = str((spec_dir / ckpt).resolve())
    return spec


def parse_set(item: str) -> tuple[str, Any]:
    """``'ppo.gamma=0.98'`` -> ``('ppo.gamma', 0.98)``; the value is read as YAML."""
    path, sep, text = item.partition("=")
    path = path.strip()
    if not sep or not path:
        raise UserError(f"'{item}' is not PATH=VALUE (e.g. --set ppo.gamma=0.98)", file="--set")
    try:
        value = yaml.safe_load(text) if text.strip() else ""
    except yaml.YAMLError:
        raise UserError(f"value {text!r} is not valid YAML", file="--set", field=path) from None
    return path, value
