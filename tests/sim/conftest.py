"""The robot fixture: every sim test that takes ``robot`` runs on both."""

from __future__ import annotations

import pytest

from tests.sim.configs import G1_MJCF, ROBOTS


@pytest.fixture(params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> str:
    if request.param == "unitree_g1_23dof" and not G1_MJCF.is_file():
        pytest.skip(f"G1 MJCF absent at {G1_MJCF}")
    return str(request.param)
