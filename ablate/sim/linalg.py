"""Row norms for the step's small arrays, bit-identical to numpy's (numpy only).

``np.linalg.norm(x, axis=k)`` of a real array is ``sqrt(add.reduce(x * x, axis=k))``; its
dispatch and argument checks cost several times that arithmetic on (n_envs, 3) arrays,
and the step takes a dozen norms.
"""

from __future__ import annotations

import numpy as np


def norm(x: np.ndarray, axis: int, keepdims: bool = False) -> np.ndarray:
    """``np.linalg.norm(x, axis=axis, keepdims=keepdims)`` for a real float array, the same
    ufuncs in the same order, so the same bits."""
    squares = x * x
    # two calls, not keepdims=keepdims: numpy's stubs type only a literal keepdims
    if keepdims:
        return np.sqrt(np.add.reduce(squares, axis=axis, keepdims=True))
    return np.sqrt(np.add.reduce(squares, axis=axis))
