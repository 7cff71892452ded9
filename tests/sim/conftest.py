"""The robot fixture: every sim test that takes ``robot`` runs on both."""

from __future__ import annotations

import pytest

from tests.helpers import require_g1
from tests.sim.configs import ROBOTS


@pytest.fixture(params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> str:
    if request.param == "unitree_g1_23dof":
        require_g1()
    return str(request.param)
