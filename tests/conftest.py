"""Fixtures every layer's tests share: the repository root and the G1 model."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from tests.helpers import REPO, require_g1


@pytest.fixture(scope="session")
def repo() -> Path:
    """The repository root (where ``sweeps/`` and ``pyproject.toml`` are)."""
    return REPO


@pytest.fixture
def g1_mjcf() -> Path:
    """The G1 MJCF: ``$ABLATE_G1_MJCF``, else ../shared; the test is skipped when it is absent."""
    return require_g1()


@pytest.fixture(scope="session")
def reference(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[Path, subprocess.CompletedProcess[str]]:
    """One uninterrupted launch of the smoke sweep: what every interrupted one must equal.

    One worker trains both runs, the second in a reused process; the tests compare them
    with runs trained in fresh processes (the launch, Ray, fault-injection and tamper
    tests), on the local pool and on Ray.
    """
    from tests.run.helpers import launch_smoke

    records = tmp_path_factory.mktemp("reference")
    result = launch_smoke(records, "--workers", "1")
    assert result.returncode == 0, result.stdout + result.stderr
    return records, result
