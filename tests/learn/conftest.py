"""Training tests run on one torch thread (the machine is shared; results do not depend on it)."""

from __future__ import annotations

import pytest
import torch as th


@pytest.fixture(autouse=True)
def _single_thread() -> None:
    th.set_num_threads(1)
