"""What the trainer tests share: a dump's leaves by dotted path, less its ignored paths."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ablate.trainers.base import ForeignDump
from tests.helpers import REPO, ablate


def leaves(tree: Any, prefix: str = "") -> dict[str, Any]:
    """Every leaf of a JSON tree by dotted path (list items by index; {} and [] are leaves)."""
    if isinstance(tree, dict) and tree:
        out: dict[str, Any] = {}
        for key, value in tree.items():
            out.update(leaves(value, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if isinstance(tree, list) and tree:
        out = {}
        for index, value in enumerate(tree):
            out.update(leaves(value, f"{prefix}.{index}"))
        return out
    return {prefix: tree}


def _is_ignored(path: str, dump: ForeignDump) -> bool:
    return any(path == f.path or path.startswith(f.path + ".") for f in dump.ignored)


def compared_leaves(dump: ForeignDump) -> dict[str, Any]:
    """``config`` and ``derived`` (as ``derived.*``) leaves that are not ignored."""
    found = {**leaves(dump.config), **leaves(dump.derived, "derived")}
    return {p: v for p, v in found.items() if not _is_ignored(p, dump)}


def differing(a: ForeignDump, b: ForeignDump) -> set[str]:
    """The compared paths whose values differ (or that only one dump has)."""
    left, right = compared_leaves(a), compared_leaves(b)
    return {p for p in left.keys() | right.keys() if left.get(p, ...) != right.get(p, ...)}


def assert_refused_before_anything(
    sweep: Path, records: Path, needle: str, env: dict[str, str]
) -> None:
    """``plan`` and ``launch`` of ``sweep`` each refuse it in one line naming ``needle``,
    exit 2, no traceback, and write no records dir."""
    for command in ("plan", "launch"):
        done = ablate(command, sweep, "--budget", "smoke", "--records", records, env=env)
        assert done.returncode == 2, done.stdout + done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0] and "Traceback" not in done.stderr, lines
        assert not records.exists()


def sigkill_launch_when(args: list[str], env: dict[str, str], ready: Callable[[], bool]) -> None:
    """Start ``python -m ablate ARGS`` and SIGKILL it once ``ready()`` (polled every 0.2 s,
    240 s at most); fails when the launch ended before it could be killed."""
    launcher = subprocess.Popen([sys.executable, "-m", "ablate", *args], cwd=REPO, env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and launcher.poll() is None:
            if ready():
                break
            time.sleep(0.2)
        assert launcher.poll() is None, "the launch ended before it could be killed"
        launcher.send_signal(signal.SIGKILL)
        launcher.wait(timeout=30)
    finally:
        if launcher.poll() is None:
            launcher.kill()
