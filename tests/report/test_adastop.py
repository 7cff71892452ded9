"""ablate's sequential rule beside AdaStop on the same per-seed values (scripts/compare_adastop.py)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from ablate.report.sequential import apply_looks
from tests.helpers import REPO

pytest.importorskip("adastop", reason="adastop (the dev extra) is not installed")


def _script():
    spec = importlib.util.spec_from_file_location(
        "compare_adastop", REPO / "scripts" / "compare_adastop.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_both_rules_agree_on_a_null_and_on_a_large_effect() -> None:
    script = _script()
    for i, (name, mx, my, sd) in enumerate(script.CASES[:2]):
        rng = np.random.default_rng(1000 + i)
        x = rng.standard_normal(script.LOOKS[-1]) * sd + mx
        y = rng.standard_normal(script.LOOKS[-1]) * sd + my
        ours = apply_looks(x, y, script.LOOKS, "obrien_fleming", alpha=script.ALPHA)[-1]
        theirs, used = script.adastop_looks(x, y, seed=i)
        if my == mx:
            assert ours.decision == "none" and ours.seeds_per_arm == script.LOOKS[-1], name
            assert theirs == "equal" and used == script.LOOKS[-1], name
        else:
            assert ours.decision == "efficacy" and ours.seeds_per_arm < script.LOOKS[-1], name
            assert theirs == "smaller" and used < script.LOOKS[-1], name
