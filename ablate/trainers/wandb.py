"""The W&B adapter: a run directory ``wandb/<offline-run|run>-<date>-<id>/``.

Two forms are read, whichever the directory holds:
- ``files/config.yaml`` (``wandb_version: 1``, then every key as ``{value: ..., desc: ...}``)
  and ``files/wandb-metadata.json`` (program, args, git, python, host): what W&B writes
  when it syncs a run to its server.
- ``run-<id>.wandb``, the transaction log every run writes (W&B 0.32 writes no
  ``files/config.yaml`` in offline mode, only this log): a LevelDB-format log of protobuf
  ``Record`` messages, decoded with W&B's own message definitions (``pip install
  'ablate[wandb]'``); the config is the run record's, with every later config update and
  removal applied in order; program, args and git come from the environment record.
  Protobuf messages are data: nothing is executed or unpickled.

Ignored: ``_wandb`` (W&B's runtime labels: its version, start time, telemetry; the
version is in provenance). Seed: a top-level ``seed``, else the shallowest field named
``seed``. What it cannot see: anything the script did not pass to ``wandb.config`` (W&B
records what it is given, not the trainer's defaults).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.spec.loading import read_json_file
from ablate.trainers.base import ForeignDump, IgnoredField
from ablate.trainers.common import dump_sha256, find_seed, require_mapping, sha256_file
from ablate.trainers.dump_yaml import MAX_DUMP_BYTES, load_dump_yaml

IGNORED = (
    IgnoredField(
        "_wandb",
        "W&B's runtime labels (its version, start time, telemetry); the version is in provenance",
    ),
)

#: The transaction log's header: ":W&B", magic 0xBEE1, version 0 (W&B's datastore format).
LOG_HEADER = b":W&B\xe1\xbe\x00"
_BLOCK = 32768
_FULL, _FIRST, _MIDDLE, _LAST = 1, 2, 3, 4
#: A transaction log holds the run's history too; the config is in its first records, but
#: the whole log is read, so it is bounded (a larger run: read its synced files/ instead).
MAX_LOG_BYTES = 256 << 20


class WandbAdapter:
    kind = "wandb"

    def detect(self, run_dir: Path) -> bool:
        root = Path(run_dir)
        if not root.is_dir():
            return False
        return (root / "files" / "config.yaml").is_file() or any(root.glob("run-*.wandb"))

    def read(self, run_dir: Path) -> ForeignDump:
        root = Path(run_dir)
        if (root / "files" / "config.yaml").is_file():
            config, provenance = _read_files(root)
        else:
            logs = sorted(root.glob("run-*.wandb"))
            if len(logs) != 1:
                raise UserError(
                    f"holds {len(logs)} run-*.wandb transaction logs and no files/config.yaml; "
                    "a W&B run directory holds one",
                    file=str(root),
                )
            config, provenance = _read_log(logs[0])
            provenance["dump_sha256"] = {logs[0].name: sha256_file(logs[0])}
        return ForeignDump(
            kind=self.kind,
            config=config,
            seed_path=find_seed(config, exclude=["_wandb"]),
            ignored=tuple(i for i in IGNORED if i.path in config),
            provenance=provenance,
        )


def _read_files(root: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    path = root / "files" / "config.yaml"
    raw = require_mapping(load_dump_yaml(path, what="W&B config"), file=path, what="W&B config")
    config: dict[str, Any] = {}
    for key, entry in raw.items():
        if key == "wandb_version":
            continue
        if not isinstance(entry, dict) or "value" not in entry:
            raise UserError(
                "is not {value: ..., desc: ...}; W&B's config.yaml holds every key so",
                file=str(path),
                field=key,
            )
        config[key] = entry["value"]
    read = [path]
    provenance: dict[str, Any] = {}
    meta_path = root / "files" / "wandb-metadata.json"
    if meta_path.is_file():
        meta = require_mapping(
            read_json_file(meta_path, what="W&B metadata", limit=MAX_DUMP_BYTES),
            file=meta_path,
            what="W&B metadata",
        )
        read.append(meta_path)
        git = meta.get("git")
        if isinstance(git, dict):
            provenance["git"] = {k: git.get(k) for k in ("commit", "remote") if k in git}
        provenance["versions"] = {"python": _str(meta.get("python"))}
        provenance |= {k: meta[k] for k in ("program", "args", "codePath") if k in meta}
    wandb_section = config.get("_wandb")
    if isinstance(wandb_section, dict) and "cli_version" in wandb_section:
        provenance.setdefault("versions", {})["wandb"] = _str(wandb_section["cli_version"])
    provenance["dump_sha256"] = dump_sha256(root, read)
    return config, provenance


def _str(value: Any) -> str | None:
    return None if value is None else str(value)


def log_records(path: Path) -> list[bytes]:
    """The payloads of a W&B transaction log (LevelDB log format: 32 KiB blocks of
    ``crc32 u32, length u16, type u8`` chunks; a record is FULL, or FIRST MIDDLE* LAST)."""
    size = path.stat().st_size
    if size > MAX_LOG_BYTES:
        raise UserError(
            f"is {size:,} bytes; a transaction log is read up to {MAX_LOG_BYTES:,} bytes "
            "(read the synced run's files/config.yaml instead)",
            file=str(path),
        )
    data = path.read_bytes()
    if not data.startswith(LOG_HEADER):
        raise UserError("is not a W&B transaction log (no :W&B header)", file=str(path))
    out: list[bytes] = []
    pending: bytes | None = None
    pos = len(LOG_HEADER)
    while pos + 7 <= len(data):
        left = _BLOCK - pos % _BLOCK
        if left < 7:  # a block's tail too short for a header is padding
            pos += left
            continue
        _crc, length, kind = struct.unpack("<IHB", data[pos : pos + 7])
        if kind == 0 and length == 0:
            pos += left
            continue
        chunk = data[pos + 7 : pos + 7 + length]
        if len(chunk) < length:
            break  # a run still writing: its last chunk is incomplete
        pos += 7 + length
        if kind == _FULL:
            out.append(chunk)
        elif kind == _FIRST:
            pending = chunk
        elif kind in (_MIDDLE, _LAST) and pending is not None:
            pending += chunk
            if kind == _LAST:
                out.append(pending)
                pending = None
        else:
            raise UserError(f"has a chunk of unknown type {kind} at byte {pos}", file=str(path))
    return out


def _apply(config: dict[str, Any], update: Any, *, file: Path) -> None:
    keys = list(update.nested_key) or [update.key]
    try:
        value = json.loads(update.value_json)
    except ValueError:
        raise UserError(
            f"holds a config value that is not JSON for {'.'.join(keys)}", file=str(file)
        ) from None
    node = config
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value


def _remove(config: dict[str, Any], item: Any) -> None:
    keys = list(item.nested_key) or [item.key]
    node: Any = config
    for k in keys[:-1]:
        node = node.get(k) if isinstance(node, dict) else None
    if isinstance(node, dict):
        node.pop(keys[-1], None)


def _read_log(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    try:
        from google.protobuf.message import DecodeError
        from wandb.proto import wandb_internal_pb2 as pb
    except ImportError:
        raise UserError(
            "is a W&B transaction log, read with W&B's message definitions; install them "
            "with pip install 'ablate[wandb]' (or read a synced run's files/config.yaml)",
            file=str(path),
        ) from None
    config: dict[str, Any] = {}
    provenance: dict[str, Any] = {}
    seen_run = False
    for payload in log_records(path):
        record = pb.Record()  # type: ignore[attr-defined]
        try:
            record.ParseFromString(payload)
        except DecodeError:
            raise UserError("holds a record that is not a W&B message", file=str(path)) from None
        which = record.WhichOneof("record_type")
        if which == "run" and not seen_run:
            seen_run = True
            for item in record.run.config.update:
                _apply(config, item, file=path)
            tel = record.run.telemetry
            provenance["versions"] = {
                "wandb": tel.cli_version or None,
                "python": tel.python_version or None,
            }
            if record.run.git.commit:
                provenance["git"] = {
                    "commit": record.run.git.commit,
                    "remote": record.run.git.remote_url,
                }
            provenance["wandb_run_id"] = record.run.run_id
        elif which == "config":
            for item in record.config.update:
                _apply(config, item, file=path)
            for item in record.config.remove:
                _remove(config, item)
        elif which == "environment":
            env = record.environment
            if env.program:
                provenance["program"] = env.program
                provenance["args"] = list(env.args)
            if env.git.commit and "git" not in provenance:
                provenance["git"] = {"commit": env.git.commit, "remote": env.git.remote_url}
    if not seen_run:
        raise UserError("holds no run record; is the run's log complete?", file=str(path))
    return config, provenance


ADAPTER = WandbAdapter()
