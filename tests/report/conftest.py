"""The ``make_sweep`` fixture: a sweep of real records with known evaluation results."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from tests.report.helpers import make_run


@pytest.fixture
def make_sweep(tmp_path: Path):
    """``make_sweep(values)``: values maps arm -> list of standing validated_reach_rate per seed."""

    def build(values: dict[str, list[float]], **kw: Any) -> Path:
        for arm, vals in values.items():
            for seed, v in enumerate(vals):
                make_run(tmp_path, arm, seed, standing={"validated_reach_rate": v}, **kw)
        return tmp_path

    return build
