"""ablate.numerics: the platform line that status.json and eval.json carry."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from ablate.numerics import numerics_platform
from tests.helpers import REPO


def test_the_line_names_what_the_bits_depend_on() -> None:
    line = numerics_platform()
    assert f"numpy {np.__version__} SIMD " in line
    assert ", mujoco " in line and ", torch " in line and "(cpu flags " in line
    assert "\n" not in line


def test_it_imports_neither_torch_nor_mujoco() -> None:
    code = (
        "import sys; from ablate.numerics import numerics_platform; numerics_platform(); "
        "print(sorted(m for m in ('torch', 'mujoco', 'numba') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True
    )
    assert out.stdout.strip() == "[]"
