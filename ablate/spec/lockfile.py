"""The lock file's format: its schema, its strict reader and its writer.

A lock (version 3) holds every planned run's resolved config without repeating it per run:
``base`` is the resolved config (its hashed view: no location, no launch-bound sha256) of
the first run of the first plan; each plan says what its first run changes of ``base``
(``changes``, ``removed``: :mod:`ablate.spec.delta`), each varied value what its arm
changes of that, and each run only its ``value`` and ``seed`` (a run config is its arm's
with its seed; ``changes`` of its own only where a run differs in more). A run's config
hash and run id are not written: they are computed from the config the lock rebuilds, so a
changed default relocks as the changed field in ``base`` and one ``runs_sha256`` per plan
(sha256 of its runs' ``[run_id, config_hash]`` pairs in order), not a line per run. A
plan's parent stage is ``parent_base`` plus its own delta, locked with its config hash
(which its runs' ``transfer[0].parent`` name). Every config the lock implies is rebuilt on
reading; each parent must have its locked hash, each plan's runs their ``runs_sha256``.

Reading is strict: one ``UserError`` naming the lock file and the field for a duplicate
JSON key, an unknown or missing field, a value of the wrong type, a run or budget locked
twice, a hash that does not match; an older ``lock_version`` asks for a relock.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictInt,
    StrictStr,
    StringConstraints,
    model_validator,
)

from ablate.errors import UserError
from ablate.spec.delta import DeltaError, apply_delta
from ablate.spec.loading import field_error, read_text_file, validate_model
from ablate.spec.paths import format_path
from ablate.spec.record import (
    canonical_json,
    config_hash,
    hashed_view,
    parent_run_id_for,
    run_id_for,
)

LOCK_VERSION = 3
#: the largest lock file read (each run is one line of about 50 bytes)
MAX_LOCK_BYTES = 64 << 20

Sha256 = Annotated[str, StringConstraints(strict=True, pattern=r"^[0-9a-f]{64}$")]
Paths = tuple[StrictStr, ...]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class LockedValue(_Model):
    """One arm: what its config changes of its plan's first run."""

    value: Any = Field(description="the varied value, as the run record holds it")
    changes: dict[StrictStr, Any]
    removed: Paths


class LockedRun(_Model):
    value: Any
    seed: StrictInt
    changes: dict[StrictStr, Any] = Field(default_factory=dict)
    removed: Paths = ()


class LockedParent(_Model):
    config_hash: Sha256
    changes: dict[StrictStr, Any]
    removed: Paths


class LockedPlan(_Model):
    budget: StrictStr | None
    changes: dict[StrictStr, Any]
    removed: Paths
    parent: LockedParent | None
    values: tuple[LockedValue, ...] = Field(min_length=1)
    runs_sha256: Sha256
    runs: tuple[LockedRun, ...]

    @model_validator(mode="after")
    def _each_run_once(self) -> LockedPlan:
        values: dict[str, int] = {}
        for i, v in enumerate(self.values):
            value = canonical_json(v.value)
            if value in values:
                raise field_error(
                    f"values[{i}]", f"value {value} is locked twice (also values[{values[value]}])"
                )
            values[value] = i
        runs: dict[tuple[str, int], int] = {}
        for i, r in enumerate(self.runs):
            run = (canonical_json(r.value), r.seed)
            if run[0] not in values:
                raise field_error(f"runs[{i}].value", f"{run[0]} is none of the plan's values")
            if run in runs:
                raise field_error(
                    f"runs[{i}]",
                    f"seed {r.seed} of value {run[0]} is locked twice (also runs[{runs[run]}]); "
                    "a lock holds each run once",
                )
            runs[run] = i
        return self


class LockFile(_Model):
    lock_version: StrictInt
    sweep: StrictStr
    sweep_file: StrictStr
    analysis_hash: Sha256
    analysis: dict[StrictStr, Any]
    plans: tuple[LockedPlan, ...] = Field(min_length=1)
    parent_base: dict[StrictStr, Any] | None
    base: dict[StrictStr, Any]

    @model_validator(mode="after")
    def _each_budget_once(self) -> LockFile:
        seen: dict[str | None, int] = {}
        for i, plan in enumerate(self.plans):
            if plan.budget in seen:
                raise field_error(
                    f"plans[{i}].budget",
                    f"budget {plan.budget!r} is locked twice (also plans[{seen[plan.budget]}])",
                )
            seen[plan.budget] = i
            if plan.parent is not None and self.parent_base is None:
                raise field_error(f"plans[{i}].parent", "is given, but parent_base is null")
        return self


PARENT = object()  # the value of a parent stage's entry


@dataclass(frozen=True)
class LockedEntry:
    """One config the lock implies: a run's (``value``, ``seed``) or a plan's parent stage.

    ``run_id`` and ``config_hash`` are those of ``config`` (computed, verified against the
    plan's ``runs_sha256`` or the parent's locked hash).
    """

    budget: str | None
    value: Any  # PARENT for a parent stage
    seed: int | None
    run_id: str
    config_hash: str
    config: dict[str, Any]


class _Repeated(dict[str, Any]):
    """A parsed JSON object that named ``key`` twice (the later value was kept)."""

    key: str = ""


def _object(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            repeated = _Repeated(pairs)
            repeated.key = key
            return repeated
        out[key] = value
    return out


def _first_repeated(data: Any, parts: list[str | int]) -> tuple[list[str | int], str] | None:
    if isinstance(data, _Repeated):
        return parts, data.key
    items: Iterator[tuple[str | int, Any]]
    if isinstance(data, dict):
        items = iter(data.items())
    elif isinstance(data, list):
        items = enumerate(data)
    else:
        return None
    for key, value in items:
        found = _first_repeated(value, [*parts, key])
        if found is not None:
            return found
    return None


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number ablate writes")


def _parse(text: str, file: str, relock: str) -> Any:
    try:
        doc = json.loads(text, object_pairs_hook=_object, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        where = f"line {exc.lineno}, column {exc.colno}: {exc.msg}"
        raise UserError(f"is not valid JSON ({where}); {relock}", file=file) from None
    except ValueError as exc:
        raise UserError(f"is not valid JSON ({exc}); {relock}", file=file) from None
    found = _first_repeated(doc, [])
    if found is not None:
        parts, key = found
        raise UserError(
            "is given twice in one JSON object; a lock names each field once",
            file=file,
            field=format_path([*parts, key]) if parts else key,
        )
    return doc


def _check_version(doc: Any, file: str, relock: str) -> None:
    if not isinstance(doc, dict):
        raise UserError(
            f"is not an ablate lock (a JSON object with lock_version {LOCK_VERSION}); {relock}",
            file=file,
        )
    version = doc.get("lock_version")
    if version == LOCK_VERSION and type(version) is int:
        return
    if "lock_version" not in doc:
        problem = "is missing"
    elif type(version) is not int:
        problem = f"must be an integer, got {json.dumps(version)}"
    elif version < LOCK_VERSION:
        problem = f"{version} is an older lock format"
    else:
        problem = f"{version} was written by a newer ablate"
    raise UserError(
        f"{problem}; this ablate reads lock version {LOCK_VERSION}; {relock}",
        file=file,
        field="lock_version",
    )


def read_lock(path: Path, *, sweep_path: Path) -> tuple[LockFile, list[LockedEntry]]:
    """The lock at ``path`` and every config it implies, verified; or one ``UserError``."""
    file = str(path)
    relock = f"relock with `ablate lock {sweep_path}`"
    text = read_text_file(path, what="lock file", limit=MAX_LOCK_BYTES)
    try:
        return _read(text, file, relock)
    except RecursionError:  # parsing, walking and hashing recurse as deep as the JSON nests
        raise UserError(f"nests too deep to be a lock file; {relock}", file=file) from None


def _read(text: str, file: str, relock: str) -> tuple[LockFile, list[LockedEntry]]:
    doc = _parse(text, file, relock)
    _check_version(doc, file, relock)
    lock: LockFile = validate_model(LockFile, doc, file=file)
    edited = f"the lock was edited by hand; {relock}"
    analysis_sha = hashlib.sha256(canonical_json(lock.analysis).encode()).hexdigest()
    if analysis_sha != lock.analysis_hash:
        raise UserError(
            f"does not match the analysis the lock holds (sha256 {analysis_sha[:12]}): {edited}",
            file=file,
            field="analysis_hash",
        )
    return lock, _entries(lock, file, edited)


def _applied(base: dict[str, Any], entry: Any, field: str, file: str) -> dict[str, Any]:
    try:
        return apply_delta(base, entry.changes, entry.removed)
    except DeltaError as err:
        where = "removed" if err.path in entry.removed else "changes"
        raise UserError(
            f"{err.path!r}: {err.message}", file=file, field=f"{field}.{where}"
        ) from None


def runs_sha256(runs: list[tuple[str, str]]) -> str:
    """sha256 hex of the canonical JSON of a plan's ``[run_id, config_hash]`` pairs, in order."""
    return hashlib.sha256(canonical_json([list(r) for r in runs]).encode()).hexdigest()


def _entries(lock: LockFile, file: str, edited: str) -> list[LockedEntry]:
    out: list[LockedEntry] = []
    for pi, plan in enumerate(lock.plans):
        at = f"plans[{pi}]"
        if plan.parent is not None and lock.parent_base is not None:
            parent = _applied(lock.parent_base, plan.parent, f"{at}.parent", file)
            digest = config_hash(parent)
            if digest != plan.parent.config_hash:
                raise UserError(
                    f"does not match the config the lock gives it (sha256 {digest[:12]}): {edited}",
                    file=file,
                    field=f"{at}.parent.config_hash",
                )
            robot = parent.get("robot")
            robot = robot.get("name") if isinstance(robot, dict) else None
            if not isinstance(robot, str):  # the parent's run id is named by its robot
                raise UserError(
                    f"is missing from the parent's config: {edited}",
                    file=file,
                    field="parent_base.robot.name",
                )
            out.append(
                LockedEntry(
                    plan.budget,
                    PARENT,
                    None,
                    parent_run_id_for(robot, digest),
                    digest,
                    hashed_view(parent),
                )
            )
        first = _applied(lock.base, plan, at, file)
        arms = {
            canonical_json(v.value): _applied(first, v, f"{at}.values[{vi}]", file)
            for vi, v in enumerate(plan.values)
        }
        planned: list[LockedEntry] = []
        for ri, run in enumerate(plan.runs):
            config = dict(arms[canonical_json(run.value)], seed=run.seed)
            if run.changes or run.removed:
                config = _applied(config, run, f"{at}.runs[{ri}]", file)
            digest = config_hash(config)
            planned.append(  # a location written into a lock by hand is not compared
                LockedEntry(
                    plan.budget,
                    run.value,
                    run.seed,
                    run_id_for(lock.sweep, run.value, run.seed, digest),
                    digest,
                    hashed_view(config),
                )
            )
        actual = runs_sha256([(e.run_id, e.config_hash) for e in planned])
        if actual != plan.runs_sha256:
            raise UserError(
                f"does not match the runs the lock gives (sha256 {actual[:12]}): {edited}",
                file=file,
                field=f"{at}.runs_sha256",
            )
        out.extend(planned)
    return out


def render_lock(doc: dict[str, Any]) -> str:
    """The lock's JSON text: two-space indents, a list of scalars on one line, a run per line."""
    return _render(doc, ()) + "\n"


def _inline(value: Any) -> str:
    return json.dumps(value, separators=(", ", ": "), allow_nan=False)


def _render(value: Any, at: tuple[str | int, ...]) -> str:
    pad, end = "  " * (len(at) + 1), "  " * len(at)
    if isinstance(value, dict) and value:
        items = [f"{pad}{json.dumps(k)}: {_render(v, (*at, k))}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + end + "}"
    one_run_a_line = len(at) == 3 and at[0] == "plans" and at[2] == "runs"
    if (
        isinstance(value, list)
        and value
        and (one_run_a_line or any(isinstance(v, dict | list) and v for v in value))
    ):
        items = [
            pad + (_inline(v) if one_run_a_line else _render(v, (*at, i)))
            for i, v in enumerate(value)
        ]
        return "[\n" + ",\n".join(items) + "\n" + end + "]"
    return _inline(value)
