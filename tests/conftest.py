"""Fixtures every layer's tests share: the repository root and the G1 model."""

from __future__ import annotations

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
