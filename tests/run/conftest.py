"""The reference launch the launch and Ray tests compare their interrupted launches with."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from tests.run.helpers import launch_smoke


@pytest.fixture(scope="session")
def reference(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[Path, subprocess.CompletedProcess[str]]:
    """One uninterrupted launch of the smoke sweep: what every interrupted one must equal.

    One worker trains both runs, the second in a reused process; the tests compare them
    with runs trained in fresh processes, on the local pool and on Ray.
    """
    records = tmp_path_factory.mktemp("reference")
    result = launch_smoke(records, "--workers", "1")
    assert result.returncode == 0, result.stdout + result.stderr
    return records, result
