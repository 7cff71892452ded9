"""sim/ is mujoco + numpy: no sim module imports torch, but for the SB3 VecEnv adapter.

``vec_env.py`` subclasses stable-baselines3's ``VecEnv`` (SB3 imports torch) and
``gym_env.py`` wraps it; they are the exceptions until the adapter moves out of sim/.
Measured in a fresh interpreter, so that nothing this test process imported counts.
"""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import ablate.sim
from tests.helpers import REPO

SB3_ADAPTER = {"vec_env", "gym_env"}


def test_every_sim_module_but_the_sb3_adapter_imports_no_torch() -> None:
    modules = sorted(m.name for m in pkgutil.iter_modules(ablate.sim.__path__))
    assert SB3_ADAPTER < set(modules) and "model" in modules  # the listing works
    torch_free = [f"ablate.sim.{m}" for m in modules if m not in SB3_ADAPTER]
    probe = (
        "import importlib, sys\n"
        f"for name in {torch_free!r}:\n"
        "    importlib.import_module(name)\n"
        "    heavy = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'stable_baselines3'))\n"
        "    assert not heavy, f'{name} imported {heavy[:3]}'\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr[-2000:]
