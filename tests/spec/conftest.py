"""Fixtures of the spec tests: the G1 model (from ../shared, never copied) in the environment."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def g1_env(g1_mjcf: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """$ABLATE_G1_MJCF pointing at the G1 model (skipped when it is absent)."""
    monkeypatch.setenv("ABLATE_G1_MJCF", str(g1_mjcf))
    return g1_mjcf
