"""The run record: a resolved config, its hash, where it came from, and which run it is.

``record.json`` = ``{config, config_hash, provenance, run}``. ``config_hash`` is the sha256
of the canonical JSON of ``config`` (sorted keys, no whitespace, floats as Python's
shortest round-tripping ``repr``, NaN refused), with one exception: ``robot.mjcf`` is where
the model file was found on the resolving machine, so it is left out of the hash; the
model's identity, ``robot.mjcf_sha256``, is in it. Records are written atomically and
verified on every read.

No torch, no mujoco: stdlib + pydantic.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
import platform
import re
import socket
import subprocess
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from ablate.errors import UserError
from ablate.io import BrokenFile, RunDir, atomic_write_text, sha256_file
from ablate.spec.loading import MAX_RECORD_BYTES, load_spec, read_json_file, validate_model
from ablate.spec.overrides import canonical
from ablate.spec.schema import RunConfig

__all__ = [
    "RunRecord",
    "RunInfo",
    "Varied",
    "Provenance",
    "GitInfo",
    "canonical_json",
    "config_hash",
    "provenance",
    "make_record",
    "record_json",
    "write_record",
    "read_record",
    "load_spec",
    "LOCATION_FIELDS",
    "is_location",
    "without_locations",
    "hashed_view",
]

# Fields that say where something lies on this machine, not what it is (its sha256 is hashed).
# Besides these, every ``transfer[i].checkpoint`` is a location (see ``is_location``).
LOCATION_FIELDS: tuple[str, ...] = ("robot.mjcf",)
_TRANSFER_CHECKPOINT = re.compile(r"^transfer\[\d+\]\.checkpoint$")


def is_location(path: str) -> bool:
    """Whether the config path ``path`` says where a file lies (left out of hash, lock and diff)."""
    return path in LOCATION_FIELDS or bool(_TRANSFER_CHECKPOINT.match(path))


def without_locations(config: dict[str, Any]) -> dict[str, Any]:
    """A copy of the config dict without its location fields (what ``ablate diff`` compares)."""
    view = copy.deepcopy(config)
    for path in LOCATION_FIELDS:
        section, _, key = path.partition(".")
        if isinstance(view.get(section), dict):
            view[section].pop(key, None)
    for t in view.get("transfer") or []:
        if isinstance(t, dict):
            t.pop("checkpoint", None)
    return view


def hashed_view(config: dict[str, Any]) -> dict[str, Any]:
    """What the config hash (and a lock) covers: no locations, and no sha256 a stage binds at launch.

    A stage transfer is identified by its parent's config hash, which is known at plan time
    and the same on every machine; the parent checkpoint's sha256 is known only after the
    parent has trained, and only per machine, so the record holds it (and training verifies
    it) outside the hash.
    """
    view = without_locations(config)
    for t in view.get("transfer") or []:
        if isinstance(t, dict) and t.get("parent") is not None:
            t.pop("checkpoint_sha256", None)
    return view


VERSIONED_PACKAGES: tuple[str, ...] = (
    "ablate",
    "mujoco",
    "torch",
    "stable-baselines3",
    "gymnasium",
    "numpy",
    "pydantic",
)


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class GitInfo(_Frozen):
    commit: str | None = Field(
        description="HEAD of the ablate checkout; None outside a git checkout"
    )
    dirty: bool | None = Field(
        description="files differ from HEAD (edits or untracked, not ignored, files)"
    )
    diff_sha256: str | None = Field(
        description="sha256 over `git diff HEAD --binary` and the untracked files; None when clean"
    )


class Provenance(_Frozen):
    git: GitInfo
    versions: dict[str, str | None] = Field(
        description="python and package versions; None: not installed"
    )
    platform: str
    host: str
    created_utc: str


class Varied(_Frozen):
    path: str
    value: Any


class RunInfo(_Frozen):
    run_id: str
    sweep: str
    varied: Varied | None = None


class RunRecord(_Frozen):
    config: RunConfig
    config_hash: str
    provenance: Provenance
    run: RunInfo | None = None

    @property
    def run_id(self) -> str | None:
        return self.run.run_id if self.run else None


def canonical_json(obj: Any) -> str:
    """Sorted keys, no whitespace, floats as ``repr`` (exact round trip), NaN/inf refused."""
    return json.dumps(
        obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    )


def config_hash(config: RunConfig | dict[str, Any]) -> str:
    """sha256 hex of the canonical JSON of ``config``'s :func:`hashed_view`."""
    data = config.model_dump(mode="json") if isinstance(config, BaseModel) else config
    return hashlib.sha256(canonical_json(hashed_view(data)).encode("utf-8")).hexdigest()


def _repo_root() -> Path:
    return Path(__file__).resolve().parents[2]


def _git(*args: str) -> bytes | None:
    try:
        out = subprocess.run(
            ["git", *args], cwd=_repo_root(), capture_output=True, timeout=20, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout


@functools.lru_cache(maxsize=1)
def _git_info() -> GitInfo:
    head = _git("rev-parse", "HEAD")
    if head is None:
        return GitInfo(commit=None, dirty=None, diff_sha256=None)
    # Untracked (not ignored) files change what runs as much as edits do, so they count.
    digest = hashlib.sha256(_git("diff", "HEAD", "--binary") or b"")
    untracked = (_git("ls-files", "--others", "--exclude-standard", "-z") or b"").split(b"\0")
    changed = digest.digest() != hashlib.sha256(b"").digest()
    for name in sorted(u for u in untracked if u):
        try:  # streamed, a regular file only: an untracked FIFO or device is no content
            content_sha256 = bytes.fromhex(sha256_file(_repo_root() / name.decode()))
        except (OSError, BrokenFile):
            continue
        changed = True
        digest.update(b"\0untracked\0" + name + b"\0" + content_sha256)
    return GitInfo(
        commit=head.decode().strip(),
        dirty=changed,
        diff_sha256=digest.hexdigest() if changed else None,
    )


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str | None], ...]:
    # importlib.metadata reads dist-info files: no package (torch!) is imported.
    pairs: list[tuple[str, str | None]] = [("python", platform.python_version())]
    pairs += [(p, _version(p)) for p in VERSIONED_PACKAGES]
    return tuple(pairs)


def provenance() -> Provenance:
    """Where and with what this process resolves: git state, versions, platform, host, time."""
    return Provenance(
        git=_git_info(),
        versions=dict(_versions()),
        platform=platform.platform(),
        host=socket.gethostname(),
        created_utc=datetime.now(UTC).isoformat(timespec="seconds"),
    )


def make_record(
    config: RunConfig, *, run: RunInfo | None = None, prov: Provenance | None = None
) -> RunRecord:
    """A record of ``config``: its hash computed, provenance of this process unless given."""
    return RunRecord(
        config=config, config_hash=config_hash(config), provenance=prov or provenance(), run=run
    )


def record_dict(record: RunRecord) -> dict[str, Any]:
    return record.model_dump(mode="json")


def record_json(record: RunRecord) -> str:
    """The bytes of record.json: indented, sorted keys, trailing newline."""
    return (
        json.dumps(
            record_dict(record), indent=2, sort_keys=True, ensure_ascii=False, allow_nan=False
        )
        + "\n"
    )


def write_record(run_dir: Path, record: RunRecord) -> None:
    """Write ``run_dir/record.json`` atomically (complete or absent, never half-written)."""
    if config_hash(record.config) != record.config_hash:
        raise ValueError(
            "record.config_hash does not match record.config; build records with make_record"
        )
    atomic_write_text(RunDir(Path(run_dir)).record, record_json(record))


def record_from_dict(data: Any, *, file: str) -> RunRecord:
    """Verify the hash over the stored config, then validate. Tampering -> UserError."""
    if not isinstance(data, dict):
        raise UserError("is not a run record (top level is not an object)", file=file)
    if "kind" in data:  # ablate.trainers.record: a foreign run's record
        raise UserError(
            f"is the record of a foreign {data['kind']!r} run (imported, not trained by ablate); "
            "diff, show, check and report read it, train and eval do not",
            file=file,
        )
    missing = [k for k in ("config", "config_hash", "provenance") if k not in data]
    if missing:
        raise UserError(
            f"is not a run record: missing {', '.join(missing)}; a record has config, config_hash, provenance, run",
            file=file,
        )
    if not isinstance(data["config"], dict):
        raise UserError("is not an object", file=file, field="config")
    try:
        computed = config_hash(data["config"])
    except ValueError as exc:  # NaN / inf in the config
        raise UserError(f"cannot be hashed: {exc}", file=file, field="config") from None
    if computed != data["config_hash"]:
        raise UserError(
            f"does not match the content of config (recorded {str(data['config_hash'])[:12]}, "
            f"computed {computed[:12]}): the record was changed after it was written; refusing it",
            file=file,
            field="config_hash",
        )
    record: RunRecord = validate_model(RunRecord, data, file=file)
    check_labels(record, data["config"], file=file)
    return record


def check_labels(record: RunRecord, config: dict[str, Any], *, file: str) -> None:
    """The ``run`` section is outside the hash, so it must follow from the hashed config.

    The varied value is the config's value at the varied path, and the run id is the one
    the planner derives from sweep, value, ``config.seed`` and ``config_hash``. A label
    that does not follow (a swapped arm, an edited id) is a UserError naming the field.
    """
    from ablate.spec.paths import get_path, parse_path

    run = record.run
    if run is None or run.varied is None:
        return
    try:
        actual = get_path(config, parse_path(run.varied.path))
    except (ValueError, KeyError, IndexError, TypeError):
        raise UserError(
            f"names {run.varied.path!r}, which is no field of config",
            file=file,
            field="run.varied.path",
        ) from None
    if canonical_json(actual) != canonical_json(run.varied.value):
        raise UserError(
            f"is {run.varied.value!r}, but config.{run.varied.path} is {actual!r}: the run's "
            "label does not follow from its hashed config; refusing it",
            file=file,
            field="run.varied.value",
        )

    if record.config.seed is None:
        raise UserError(
            "is null in a sweep's run; a planned run always has its seed",
            file=file,
            field="config.seed",
        )
    check_run_id(run, record.config.seed, record.config_hash, file=file)


def run_id_for(sweep: str, value: Any, seed: int, config_hash: str) -> str:
    """``<sweep>-<varied-value>-s<seed>-<hash8>``; the value made filename-safe."""
    if isinstance(value, str):
        text = value
    elif isinstance(value, bool) or value is None:
        text = json.dumps(value)
    elif isinstance(value, int | float):
        text = repr(value)
    else:
        text = canonical(value)
    slug = re.sub(r"[^A-Za-z0-9.]+", "_", text).strip("_") or "value"
    return f"{sweep}-{slug[:40]}-s{seed}-{config_hash[:8]}"


def parent_run_id_for(robot: str, config_hash: str) -> str:
    """``<robot>-<hash16>``: a parent stage's run id, a function of its config only."""
    return f"{robot}-{config_hash[:16]}"


def check_run_id(
    run: Any, seed: int, config_hash: str, *, file: str, seed_name: str = "config.seed"
) -> None:
    """The run id is the planner's for sweep, varied value, seed and config hash (UserError else).

    ``run``: a record's ``run`` section (``RunInfo``, or a foreign record's of the same shape).
    """
    expected = run_id_for(run.sweep, run.varied.value, seed, config_hash)
    if run.run_id != expected:
        raise UserError(
            f"is {run.run_id!r}, but sweep, varied value, {seed_name} and config_hash give "
            f"{expected!r}; refusing it",
            file=file,
            field="run.run_id",
        )


def read_record(path: Path) -> RunRecord:
    """Read and verify a record; ``path`` is a run directory or a record.json."""
    path = Path(path)
    file = RunDir(path).record if path.is_dir() else path
    if file.is_symlink():
        raise UserError(
            "is a symbolic link; a record is read only from a regular file in its run directory",
            file=str(file),
        )
    data = read_json_file(file, what="record.json", limit=MAX_RECORD_BYTES)
    return record_from_dict(data, file=str(file))
