"""Helpers for the launch tests: the real CLI in real processes, on the smoke budget.

Every launch here trains for real (``ablate.learn.train.train_run``), on
``sweeps/critic_only.yaml --budget smoke --seeds 1`` as a fixed design (its sequential
design fixes the seeds; ``tests.helpers.FIXED_CRITIC_ONLY``, the same runs hash for hash):
its parent stage, then two runs (unified, per_branch), of a few seconds each. ``--allow-dirty`` because a developer's tree is dirty; the
dirty-tree refusal has its own test on a throwaway git checkout.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.helpers import FIXED_CRITIC_ONLY, REPO, ablate

SWEEP = FIXED_CRITIC_ONLY
SMOKE = ["--budget", "smoke", "--seeds", "1"]  # the parent stage and 2 runs


def start_ablate(*args: str | Path, log: Path) -> subprocess.Popen[bytes]:
    """``python -m ablate ARGS`` in the background, stdout to ``log``, stderr to ``log``.err."""
    with open(log, "wb") as out, open(log.with_suffix(".err"), "wb") as err:
        return subprocess.Popen(
            [sys.executable, "-m", "ablate", *map(str, args)], cwd=REPO, stdout=out, stderr=err
        )


def read_json_log(log: Path) -> dict[str, Any]:
    """The JSON summary a background ``launch --json`` printed."""
    text = log.read_text()
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        raise AssertionError(f"not JSON:\n{text}\n{log.with_suffix('.err').read_text()}") from None


def ablate_on_tty(*args: str | Path, timeout: float = 300) -> tuple[int, str]:
    """``python -m ablate ARGS`` with stdout on a pseudo-terminal: (exit code, what it drew)."""
    import pty
    import select

    master, slave = pty.openpty()
    env = {**os.environ, "COLUMNS": "120", "TERM": "xterm"}
    process = subprocess.Popen(
        [sys.executable, "-m", "ablate", *map(str, args)],
        cwd=REPO,
        stdout=slave,
        stderr=slave,
        stdin=subprocess.DEVNULL,
        env=env,
    )
    os.close(slave)
    chunks = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.1)
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:  # the child closed the terminal
                break
            if not data:
                break
            chunks.append(data)
        elif process.poll() is not None:
            break
    os.close(master)
    return process.wait(timeout=10), b"".join(chunks).decode("utf-8", "replace")


def launch_smoke(records: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return ablate("launch", SWEEP, *SMOKE, "--records", records, "--allow-dirty", *extra)


def launch_json(result: subprocess.CompletedProcess[str]) -> dict[str, Any]:
    try:
        return json.loads(result.stdout)
    except json.JSONDecodeError:
        raise AssertionError(f"not JSON:\n{result.stdout}\n{result.stderr}") from None


def run_dirs(records: Path, sweep: str = "critic_only") -> dict[str, Path]:
    """Run id -> run directory, from disk."""
    return {p.name: p for p in sorted((records / sweep).iterdir()) if (p / "record.json").exists()}


def by_value(records: Path, sweep: str = "critic_only") -> dict[str, Path]:
    """Varied value -> run directory (run ids read ``<sweep>-<value>-s<seed>-<hash>``)."""
    return {name.split("-")[1]: path for name, path in run_dirs(records, sweep).items()}


def status(run: Path) -> dict[str, Any]:
    return json.loads((run / "status.json").read_text())


def snapshot(run: Path) -> dict[str, tuple[str, int]]:
    """Every file of a run directory: relative path -> (sha256, mtime_ns)."""
    out = {}
    for f in sorted(run.rglob("*")):
        if f.is_file():
            out[str(f.relative_to(run))] = (
                hashlib.sha256(f.read_bytes()).hexdigest(),
                f.stat().st_mtime_ns,
            )
    return out


def trained_tensors(run: Path) -> dict[str, bytes]:
    """The final checkpoint's tensors and metadata, as bytes: equal iff the training was."""
    from safetensors import safe_open

    with safe_open(str(run / "checkpoints" / "final.safetensors"), "np") as f:
        out = {k: f.get_tensor(k).tobytes() for k in f.keys()}  # noqa: SIM118
        out["__metadata__"] = json.dumps(f.metadata(), sort_keys=True).encode()
    return out


def assert_same_training(run: Path, reference_run: Path) -> None:
    """``run`` trained to the same bytes as ``reference_run`` (same record, same code)."""
    code = [
        json.loads((r / "record.json").read_text())["provenance"]["git"]
        for r in (run, reference_run)
    ]
    same_code = (
        code[0]["commit"] == code[1]["commit"] and code[0]["diff_sha256"] == code[1]["diff_sha256"]
    )
    note = "" if same_code else " (but the code changed in between: provenance.git differs)"
    assert trained_tensors(run) == trained_tensors(reference_run), (
        f"{run.name} trained to other weights than the reference{note}"
    )
    # Checkpoints carry no timestamps: equal training gives equal files, byte for byte.
    checkpoints = sorted(p.name for p in (reference_run / "checkpoints").iterdir())
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == checkpoints
    for name in checkpoints:
        a, b = (r / "checkpoints" / name for r in (run, reference_run))
        assert a.read_bytes() == b.read_bytes(), f"{run.name}: {name} differs in bytes{note}"


def wait_for(
    predicate: Callable[[], bool], what: str, timeout: float = 180, tick: float = 0.02
) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(tick)


def started_training(run: Path) -> bool:
    """The trainer has begun: status running and telemetry opened (partial outputs exist)."""
    try:
        return status(run).get("state") == "running" and (run / "telemetry.mcap").exists()
    except (FileNotFoundError, json.JSONDecodeError):
        return False


def kill(pid: int) -> None:
    os.kill(pid, signal.SIGKILL)
