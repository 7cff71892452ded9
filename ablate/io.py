"""Files on disk: atomic writes and the run-directory layout. stdlib only.

Every layer that writes into a run directory goes through here, so that no
completed file is ever left half-written: content goes to a temporary file in the
same folder, is fsynced, and is renamed over the target.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

RunState = Literal["planned", "running", "done", "failed"]


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


@dataclass(frozen=True)
class RunDir:
    """The layout of one run's directory: ``<records>/<sweep>/<run_id>/``."""

    path: Path

    @property
    def record(self) -> Path:
        return self.path / "record.json"

    @property
    def status(self) -> Path:
        return self.path / "status.json"

    @property
    def telemetry(self) -> Path:
        return self.path / "telemetry.mcap"

    @property
    def checkpoints(self) -> Path:
        return self.path / "checkpoints"

    @property
    def final_checkpoint(self) -> Path:
        return self.checkpoints / "final.safetensors"

    @property
    def init_weights(self) -> Path:
        """sha256 of each module's initial weights, written before the first update."""
        return self.path / "init_weights.json"

    @property
    def eval_json(self) -> Path:
        return self.path / "eval.json"

    @property
    def eval_mcap(self) -> Path:
        return self.path / "eval.mcap"

    @property
    def traceback(self) -> Path:
        return self.path / "traceback.txt"

    @property
    def lock(self) -> Path:
        return self.path / ".run.lock"

    def read_status(self) -> dict[str, Any] | None:
        try:
            return json.loads(self.status.read_text())
        except FileNotFoundError:
            return None

    def write_status(self, state: RunState, **fields: Any) -> None:
        """Replace status.json atomically; ``fields`` add progress (iteration, fps, level, reason, ...)."""
        current = self.read_status() or {}
        current.update(fields)
        current["state"] = state
        current["updated_unix"] = time.time()
        atomic_write_json(self.status, current)
