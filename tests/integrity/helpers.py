"""What the integrity tests share: the CLI run in-process, a tree snapshot, fabricated runs."""

from __future__ import annotations

import hashlib
import os
import stat
from pathlib import Path
from typing import Any

from typer.testing import CliRunner

from ablate.cli import app
from ablate.errors import UserError

#: Lock files hold no content: taking a run's lock (to look at it safely) may create one.
LOCK_FILES = (".run.lock", ".materialize.lock")


def tree(root: Path) -> dict[str, Any]:
    """Every entry under ``root``: file -> (sha256, mtime_ns), link -> its target, a FIFO or
    device -> its type and inode (lock files aside)."""
    out: dict[str, Any] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + [f for f in filenames if f not in LOCK_FILES]:
            p = Path(dirpath) / name
            rel = str(p.relative_to(root))
            if p.is_symlink():
                out[rel] = ("link", os.readlink(p))
            elif p.is_dir():
                out[rel] = ("dir",)
            elif not p.is_file():  # a planted FIFO or device: its identity, never its bytes
                st = p.stat()
                out[rel] = ("special", stat.S_IFMT(st.st_mode), st.st_ino, st.st_mtime_ns)
            else:
                out[rel] = (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
    return out


def run_cli(args: list[str]) -> tuple[int, str, str]:
    """(exit code, stdout, stderr) as ``python -m ablate ARGS`` would give them."""
    result = CliRunner().invoke(app, args, catch_exceptions=True)
    exc = result.exception
    if isinstance(exc, UserError):
        return exc.exit_code, result.stdout, f"ablate: error: {exc}\n"
    if exc is not None and not isinstance(exc, SystemExit):
        import traceback

        raise AssertionError("".join(traceback.format_exception(type(exc), exc, exc.__traceback__)))
    return result.exit_code, result.stdout, ""


def fabricated_records(records: Path) -> Path:
    """A records dir with a verified sweep critic_only: 3 + 3 done, evaluated runs."""
    from tests.report.helpers import make_run

    for arm in ("unified", "per_branch"):
        for seed in range(3):
            make_run(records, arm, seed, standing={"validated_reach_rate": 0.5 + 0.1 * seed})
    return records
