"""What the tests of every layer share: the repository root and where the G1 model is.

The root ``conftest.py`` serves these as fixtures (``repo``, ``g1_mjcf``); module-level
helpers (a subprocess's ``cwd`` default, a config builder) import them from here.
"""

from __future__ import annotations

import atexit
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SHARED_G1_MJCF = REPO.parent / "shared" / "robots" / "unitree_g1_23dof" / "g1_23dof.xml"
SWEEPS = REPO / "sweeps"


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


def fixed_design_sweep(folder: Path, name: str = "critic_only") -> Path:
    """``sweeps/<name>.yaml`` as a fixed design (``analysis.sequential`` removed), written to
    ``folder/<name>.yaml`` beside a copy of ``sweeps/parents``.

    Its runs are the shipped sweep's, hash for hash (the analysis is not part of a run's
    config), so a test that launches it with ``--seeds N`` trains what the shipped sweep
    plans; the shipped sequential sweep itself refuses ``--seeds``.
    """
    data = yaml.safe_load((SWEEPS / f"{name}.yaml").read_text())
    data.get("analysis", {}).pop("sequential", None)
    shutil.copytree(SWEEPS / "parents", folder / "parents", dirs_exist_ok=True)
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _fixed_critic_only() -> Path:
    folder = Path(tempfile.mkdtemp(prefix="ablate-fixed-sweep-"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    return fixed_design_sweep(folder)


#: sweeps/critic_only.yaml as a fixed design, for the tests that launch or plan it with
#: ``--seeds`` (one copy per test process, removed when it exits).
FIXED_CRITIC_ONLY = _fixed_critic_only()
