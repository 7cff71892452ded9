"""Fixtures every layer's tests share: the repository root, the G1 model, a throughput cache.

The throughput cache of ``ablate plan``/``launch`` estimates lives in a temp dir for the
session: a test run neither reads a developer's cached calibrations nor leaves its own
behind; the subprocesses the tests start inherit the variable.
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Iterator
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


@pytest.fixture(scope="session", autouse=True)
def _throughput_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    before = os.environ.get("ABLATE_CACHE_DIR")
    os.environ["ABLATE_CACHE_DIR"] = str(tmp_path_factory.mktemp("ablate-cache"))
    yield
    if before is None:
        os.environ.pop("ABLATE_CACHE_DIR", None)
    else:
        os.environ["ABLATE_CACHE_DIR"] = before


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
