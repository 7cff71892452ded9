"""numpy's summation orders, for the compiled passes that must give numpy's bits.

``np.add.reduce`` over a row adds pairwise where the row is the contiguous inner loop
(below 8 elements that is left to right from -0.0; from 8, eight running sums combined as a
tree, then the rest) and as a run of whole-column adds where the other axis is innermost.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _pairwise(x: np.ndarray) -> float:  # pragma: no cover - compiled
    """numpy's pairwise sum of a 1-d array (``add.reduce``'s order), for up to 128 elements."""
    n = x.shape[0]
    if n == 0:
        return 0.0  # an empty reduction is add's identity
    if n > 128:
        raise ValueError("numpy splits a row of over 128 elements in two: not reproduced")
    if n < 8:
        res = -0.0
        for i in range(n):
            res += x[i]
        return res
    r0, r1, r2, r3 = x[0], x[1], x[2], x[3]
    r4, r5, r6, r7 = x[4], x[5], x[6], x[7]
    i = 8
    while i < n - (n % 8):
        r0 += x[i]
        r1 += x[i + 1]
        r2 += x[i + 2]
        r3 += x[i + 3]
        r4 += x[i + 4]
        r5 += x[i + 5]
        r6 += x[i + 6]
        r7 += x[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += x[i]
        i += 1
    return res


@numba.njit(cache=True, inline="always")
def _row_sum(x: np.ndarray, sequential: bool) -> float:  # pragma: no cover - compiled
    """``add.reduce`` over one row as numpy orders it: a row of an array whose envs are the
    contiguous axis is summed as a run of whole-column adds, left to right; otherwise the
    row is the inner loop, summed pairwise (the two agree below 8 elements)."""
    if sequential:
        res = 0.0
        for j in range(x.shape[0]):
            res += x[j]
        return res
    return _pairwise(x)


@numba.njit(cache=True, inline="always")
def _envs_inner(x: np.ndarray) -> bool:  # pragma: no cover - compiled
    """Whether numpy's reduction over axis 1 of (m, k) ``x`` runs with the envs innermost."""
    return x.shape[0] > 1 and x.strides[0] < x.strides[1]
