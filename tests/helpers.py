"""What the tests of every layer share: the repository root and where the G1 model is.

The root ``conftest.py`` serves these as fixtures (``repo``, ``g1_mjcf``); module-level
helpers (a subprocess's ``cwd`` default, a config builder) import them from here.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED_G1_MJCF = REPO.parent / "shared" / "robots" / "unitree_g1_23dof" / "g1_23dof.xml"


def ablate(
    *args: str | Path,
    cwd: Path = REPO,
    env: Mapping[str, str] | None = None,
    timeout: float = 300,
) -> subprocess.CompletedProcess[str]:
    """``python -m ablate ARGS`` run to completion, as a user runs it: its exit code, stdout
    and stderr as text. ``env``: variables set over this process's environment."""
    return subprocess.run(
        [sys.executable, "-m", "ablate", *map(str, args)],
        cwd=cwd,
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def g1_mjcf_path() -> Path:
    """Where the G1 model should be: ``$ABLATE_G1_MJCF``, else ../shared (the file may be absent)."""
    from_env = os.environ.get("ABLATE_G1_MJCF")
    return Path(from_env) if from_env else SHARED_G1_MJCF


def require_g1() -> Path:
    """The G1 model's path; skips the calling test, saying where it looked, when it is absent."""
    path = g1_mjcf_path()
    if not path.is_file():
        source = "$ABLATE_G1_MJCF" if os.environ.get("ABLATE_G1_MJCF") else "../shared"
        pytest.skip(f"G1 model not found at {path} (from {source})")
    return path
