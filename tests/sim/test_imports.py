"""sim/ is mujoco + numpy: importing every module under ``ablate.sim`` imports no torch and no
stable-baselines3 (the SB3 ``VecEnv`` adapter is ``ablate.learn.sb3_env``).

Measured in a fresh interpreter, so that nothing this test process imported counts.
"""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import pytest

import ablate.sim
from tests.helpers import REPO


@pytest.mark.slow
def test_importing_everything_under_ablate_sim_imports_no_torch_and_no_sb3() -> None:
    modules = sorted(m.name for m in pkgutil.iter_modules(ablate.sim.__path__))
    assert {"batch_env", "gym_env", "model", "step_report"} <= set(modules)  # the listing works
    assert "vec_env" not in modules
    names = [f"ablate.sim.{m}" for m in modules]
    probe = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module(name)\n"
        "    heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'stable_baselines3'))\n"
        "    assert not heavy, f'{name} imported {heavy[:3]}'\n"
        "print(len(sys.modules))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr[-2000:]


@pytest.mark.slow
def test_the_probe_sees_torch_where_it_is_imported() -> None:
    # the check above could pass vacuously if the probe never saw torch; the adapter imports it
    probe = (
        "import sys, ablate.learn.sb3_env\n"
        "assert 'torch' in sys.modules and 'stable_baselines3' in sys.modules\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr[-2000:]
