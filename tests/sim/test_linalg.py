"""The step's row norm is numpy's, bit for bit, on every layout the step hands it."""

from __future__ import annotations

import numpy as np
import pytest

from ablate.sim.linalg import norm


@pytest.mark.parametrize("shape, axis", [((64, 3), 1), ((5, 3), 1), ((64, 2, 2), 2), ((1, 3), 1)])
@pytest.mark.parametrize("keepdims", [False, True])
def test_norm_is_numpys_bit_for_bit(shape: tuple[int, ...], axis: int, keepdims: bool) -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.standard_normal(shape) * 10.0 ** rng.integers(-150, 150, shape)
        # a strided view as well: the step takes norms of column slices
        for a in (x, np.concatenate([x, x], axis=-1)[..., ::2]):
            expected = np.linalg.norm(a, axis=axis, keepdims=keepdims)
            assert norm(a, axis, keepdims).tobytes() == expected.tobytes()
    special = np.array([[np.nan, 0.0, 1.0], [np.inf, 1.0, 0.0], [-0.0, 0.0, -0.0]])
    assert norm(special, 1).tobytes() == np.linalg.norm(special, axis=1).tobytes()
