"""The foreign record: a run ablate did not train, resolved into a frozen, hashed record of its kind.

``record.json`` of a foreign run (written only by ``ablate import``; ``diff`` and ``show``
build the same record in memory from a run directory) is::

    {"kind": "hydra", "foreign_version": 1,
     "config": {...}, "derived": {...}, "seed_path": "seed",
     "ignored": [{"path": "hydra.run", "reason": "..."}],
     "config_hash": "<sha256>", "provenance": {...}, "run": {run_id, sweep, varied} | null}

``kind`` is the trainer (an ``ADAPTER_MODULES`` key); an ablate record has no ``kind``
key, which is how every reader tells the two apart (:func:`is_foreign_data`).

``config_hash`` is sha256 of the canonical JSON (``ablate.spec.record.canonical_json``:
sorted keys, no whitespace, floats as ``repr``, NaN and infinity refused) of
``{kind, config without the ignored paths, derived, seed_path, ignored paths}``: the
ignored fields (locations, labels) are stored and shown but left out of the hash, as
ablate leaves ``robot.mjcf`` out of its own; the adapter's declarations (which paths are
ignored, where the seed is) are hashed, so a record whose ignored list was edited no longer
verifies. ``provenance`` is outside the hash (as ablate's): ``source`` (the run directory
or file read, absolute), ``dump_sha256`` {relative path: sha256} of every dump file read,
``git`` and ``versions`` where the trainer dumped them, ``extra`` (adapter-specific:
Hydra's overrides, W&B's program and args, ...), ``read_utc``.

``run`` labels an imported run (``<records>/<sweep>/<run_id>/record.json``): like ablate's
labels it is outside the hash and must follow from it: the varied value is the config's
value at the varied path and the run id is ``ablate.spec.record.run_id_for(sweep, value,
seed, config_hash)``. Records are written atomically and verified on every read.

stdlib + pydantic; no torch, no trainer package.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from ablate.errors import UserError
from ablate.io import atomic_write_text
from ablate.spec.loading import MAX_RECORD_BYTES, read_json_file, validate_model
from ablate.spec.paths import ABSENT
from ablate.spec.record import RunInfo, canonical_json
from ablate.trainers.base import ForeignDump, IgnoredField

__all__ = [
    "FOREIGN_VERSION",
    "RECORD_FILE",
    "as_dump",
    "check_foreign_labels",
    "foreign_from_dict",
    "hashed_view",
    "ForeignProvenance",
    "ForeignRecord",
    "IgnoredEntry",
    "foreign_config_hash",
    "foreign_record_json",
    "is_foreign_data",
    "make_foreign_record",
    "read_foreign_record",
    "seed_of",
    "subtree",
    "under",
    "without_paths",
    "write_foreign_record",
]

FOREIGN_VERSION = 1
RECORD_FILE = "record.json"


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class IgnoredEntry(_Frozen):
    path: str = Field(description="a config path (and everything under it) left out of the hash")
    reason: str = Field(description="why it is a location or label, not configuration")


class ForeignProvenance(_Frozen):
    source: str = Field(description="the run directory (or config file) read, absolute")
    dump_sha256: dict[str, str] = Field(description="relative path -> sha256 of every file read")
    git: dict[str, Any] | None = Field(
        None, description="what the trainer dumped of its git state (commit, diff files' sha256)"
    )
    versions: dict[str, str | None] = Field(
        default_factory=dict, description="package versions where the trainer dumped them"
    )
    extra: dict[str, Any] = Field(
        default_factory=dict, description="adapter-specific: Hydra's overrides, W&B's program, ..."
    )
    read_utc: str = Field(description="when ablate read the run")


class ForeignRecord(_Frozen):
    """A foreign run's record; build it with :func:`make_foreign_record`, read it with
    :func:`read_foreign_record`."""

    kind: str
    foreign_version: int = FOREIGN_VERSION
    config: dict[str, Any]
    derived: dict[str, Any] = Field(default_factory=dict)
    seed_path: str | None = None
    ignored: tuple[IgnoredEntry, ...] = ()
    config_hash: str
    provenance: ForeignProvenance
    run: RunInfo | None = None

    @property
    def run_id(self) -> str | None:
        return self.run.run_id if self.run else None

    @property
    def ignored_paths(self) -> tuple[str, ...]:
        return tuple(i.path for i in self.ignored)

    @property
    def seed(self) -> Any:
        """The value at ``seed_path`` (None where unset or where the adapter knows no seed)."""
        return seed_of(self.config, self.seed_path)

    def hashed_view(self) -> dict[str, Any]:
        """What ``config_hash`` covers (see the module docstring)."""
        return hashed_view(self.kind, self.config, self.derived, self.seed_path, self.ignored_paths)


# --------------------------------------------------------------------------- paths
# Foreign keys are anything a trainer writes ("hydra/env", "Train/mean_reward"), so paths
# are the strings ``ablate.spec.paths.flatten_aligned`` prints (``a.b[3].c``), matched as
# prefixes at a '.' or '[' boundary, never parsed back into parts.


def under(path: str, root: str) -> bool:
    """Whether ``path`` is ``root`` or lies under it."""
    return path == root or path.startswith(root + ".") or path.startswith(root + "[")


def _children(data: Any, prefix: str) -> Iterator[tuple[str, Any, Any]]:
    if isinstance(data, dict):
        for key, value in data.items():
            yield f"{prefix}.{key}" if prefix else str(key), key, value
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield f"{prefix}[{i}]", i, value


def subtree(data: Any, path: str) -> Any:
    """The value at ``path`` in ``data``, or ``ABSENT``."""

    def walk(node: Any, prefix: str) -> Any:
        for here, _, value in _children(node, prefix):
            if here == path:
                return value
            if path.startswith(here + ".") or path.startswith(here + "["):
                found = walk(value, here)
                if found is not ABSENT:
                    return found
        return ABSENT

    return walk(data, "")


def seed_of(config: dict[str, Any], seed_path: str | None) -> Any:
    """The seed at ``seed_path`` (None: the path is unknown, absent, or holds null)."""
    if seed_path is None:
        return None
    value = subtree(config, seed_path)
    return None if value is ABSENT else value


def without_paths(data: Any, paths: Iterable[str]) -> Any:
    """A copy of ``data`` without the subtrees at ``paths``."""
    drop = frozenset(paths)

    def walk(node: Any, prefix: str) -> Any:
        if isinstance(node, dict):
            return {k: walk(v, here) for here, k, v in _children(node, prefix) if here not in drop}
        if isinstance(node, list):
            # a list item is never dropped alone: indices would shift under the hash
            return [walk(v, here) for here, _, v in _children(node, prefix)]
        return node

    return walk(data, "")


# --------------------------------------------------------------------------- hash


def hashed_view(
    kind: str,
    config: dict[str, Any],
    derived: dict[str, Any],
    seed_path: str | None,
    ignored: Iterable[str],
) -> dict[str, Any]:
    paths = sorted(ignored)
    return {
        "kind": kind,
        "config": without_paths(config, paths),
        "derived": derived,
        "seed_path": seed_path,
        "ignored": paths,
    }


def foreign_config_hash(
    kind: str,
    config: dict[str, Any],
    derived: dict[str, Any],
    seed_path: str | None,
    ignored: Iterable[str],
) -> str:
    """sha256 hex of the canonical JSON of the hashed view; ValueError on NaN or infinity."""
    view = hashed_view(kind, config, derived, seed_path, ignored)
    return hashlib.sha256(canonical_json(view).encode("utf-8")).hexdigest()


def _finite(data: Any, *, file: str, path: str = "") -> None:
    try:
        canonical_json(data)
    except ValueError:
        raise UserError(
            "holds NaN or infinity, which a record cannot hash (canonical JSON is finite)",
            file=file,
            field=path or None,
        ) from None


# --------------------------------------------------------------------------- build


def make_foreign_record(
    dump: ForeignDump, *, source: Path, run: RunInfo | None = None
) -> ForeignRecord:
    """The record of ``dump`` read from ``source``; ``run``: an imported run's labels.

    ``dump.provenance`` keys ``dump_sha256``, ``git``, ``versions`` become their fields;
    every other key goes to ``provenance.extra``.
    """
    file = str(source)
    _finite(dump.config, file=file, path="config")
    _finite(dump.derived, file=file, path="derived")
    prov = dict(dump.provenance)
    provenance = ForeignProvenance(
        source=str(Path(source).resolve()),
        dump_sha256=dict(prov.pop("dump_sha256", {})),
        git=prov.pop("git", None),
        versions=dict(prov.pop("versions", {}) or {}),
        extra=_jsonable(prov),
        read_utc=datetime.now(UTC).isoformat(timespec="seconds"),
    )
    ignored = tuple(IgnoredEntry(path=i.path, reason=i.reason) for i in dump.ignored)
    config = _jsonable(dump.config)
    derived = _jsonable(dump.derived)
    digest = foreign_config_hash(
        dump.kind, config, derived, dump.seed_path, (i.path for i in ignored)
    )
    return ForeignRecord(
        kind=dump.kind,
        config=config,
        derived=derived,
        seed_path=dump.seed_path,
        ignored=ignored,
        config_hash=digest,
        provenance=provenance,
        run=run,
    )


def _jsonable(data: Any) -> Any:
    """Plain JSON data (tuples as lists), as the record stores and hashes it."""
    return json.loads(json.dumps(data, allow_nan=False))


def as_dump(record: ForeignRecord) -> ForeignDump:
    """The dump a record was made from (for re-labelling a record without re-reading its source)."""
    return ForeignDump(
        kind=record.kind,
        config=record.config,
        derived=record.derived,
        seed_path=record.seed_path,
        ignored=tuple(IgnoredField(i.path, i.reason) for i in record.ignored),
        provenance={
            "dump_sha256": record.provenance.dump_sha256,
            "git": record.provenance.git,
            "versions": record.provenance.versions,
            **record.provenance.extra,
        },
    )


# --------------------------------------------------------------------------- write / read


def foreign_record_json(record: ForeignRecord) -> str:
    """The bytes of a foreign record.json: indented, sorted keys, trailing newline."""
    data = record.model_dump(mode="json")
    return json.dumps(data, indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False) + "\n"


def write_foreign_record(run_dir: Path, record: ForeignRecord) -> Path:
    """Write ``run_dir/record.json`` atomically (complete or absent); returns its path."""
    digest = foreign_config_hash(
        record.kind, record.config, record.derived, record.seed_path, record.ignored_paths
    )
    if digest != record.config_hash:
        raise ValueError(
            "record.config_hash does not match; build records with make_foreign_record"
        )
    path = Path(run_dir) / RECORD_FILE
    atomic_write_text(path, foreign_record_json(record))
    return path


def is_foreign_data(data: Any) -> bool:
    """Whether parsed record.json content is a foreign record (it has ``kind``; ablate's has none)."""
    return isinstance(data, dict) and "kind" in data


def foreign_from_dict(data: Any, *, file: str) -> ForeignRecord:
    """Verify the hash over the stored content, then validate. Tampering -> UserError."""
    if not isinstance(data, dict):
        raise UserError("is not a run record (top level is not an object)", file=file)
    missing = [k for k in ("kind", "config", "config_hash", "provenance") if k not in data]
    if missing:
        raise UserError(
            f"is not a foreign run record: missing {', '.join(missing)}; a foreign record has "
            "kind, config, derived, seed_path, ignored, config_hash, provenance, run",
            file=file,
        )
    record: ForeignRecord = validate_model(ForeignRecord, data, file=file)
    if record.foreign_version != FOREIGN_VERSION:
        raise UserError(
            f"is {record.foreign_version}; this ablate reads foreign records of version "
            f"{FOREIGN_VERSION}; re-import the run",
            file=file,
            field="foreign_version",
        )
    try:
        computed = foreign_config_hash(
            record.kind, record.config, record.derived, record.seed_path, record.ignored_paths
        )
    except ValueError as exc:
        raise UserError(f"cannot be hashed: {exc}", file=file, field="config") from None
    if computed != record.config_hash:
        raise UserError(
            f"does not match the content of kind, config, derived, seed_path and ignored "
            f"(recorded {record.config_hash[:12]}, computed {computed[:12]}): the record was "
            "changed after it was written; refusing it",
            file=file,
            field="config_hash",
        )
    check_foreign_labels(record, file=file)
    return record


def check_foreign_labels(record: ForeignRecord, *, file: str) -> None:
    """An imported run's labels follow from its hashed config (as ablate's own: check_labels)."""
    from ablate.spec.record import check_run_id

    run = record.run
    if run is None or run.varied is None:
        return
    actual = subtree(record.config, run.varied.path)
    if actual is ABSENT:
        raise UserError(
            f"names {run.varied.path!r}, which is no field of config",
            file=file,
            field="run.varied.path",
        )
    if canonical_json(actual) != canonical_json(run.varied.value):
        raise UserError(
            f"is {run.varied.value!r}, but config.{run.varied.path} is {actual!r}: the run's "
            "label does not follow from its hashed config; refusing it",
            file=file,
            field="run.varied.value",
        )
    seed = record.seed
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise UserError(
            f"is {seed!r} in an imported study's run; an imported run always has an integer seed",
            file=file,
            field=f"config.{record.seed_path}",
        )
    check_run_id(run, seed, record.config_hash, file=file, seed_name="seed")


def read_foreign_record(path: Path) -> ForeignRecord:
    """Read and verify a foreign record; ``path`` is a run directory or its record.json."""
    path = Path(path)
    file = path / RECORD_FILE if path.is_dir() else path
    if file.is_symlink():
        raise UserError(
            "is a symbolic link; a record is read only from a regular file in its run directory",
            file=str(file),
        )
    data = read_json_file(file, what="record.json", limit=MAX_RECORD_BYTES)
    return foreign_from_dict(data, file=str(file))
