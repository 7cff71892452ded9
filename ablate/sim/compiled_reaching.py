"""Eq. (1)'s outcomes of every env's target in one compiled pass, ``reach_outcomes``' bits.

``reaching.reach_outcomes`` defines them in numpy (two row norms, comparisons, masks);
this forms each value the same way (``sqrt`` of the three squares summed left to right from
-0.0, numpy's order for three elements) in one call. The palm angle's ``arccos`` stays
numpy's (its vector code differs from the C library's in the last bit). A test holds the
two to the same outcomes and distances.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def outcomes_pass(  # pragma: no cover - compiled
    ee, target, ee_at_spawn, steps, pos_threshold, displacement_threshold, timeout_steps,
    palm_angle, use_palm, orientation_threshold, dist, validated, position_only, timeout,
):  # fmt: skip
    for i in range(ee.shape[0]):
        d0, d1, d2 = ee[i, 0] - target[i, 0], ee[i, 1] - target[i, 1], ee[i, 2] - target[i, 2]
        dist[i] = np.sqrt(((-0.0 + d0 * d0) + d1 * d1) + d2 * d2)
        within = dist[i] < pos_threshold
        if use_palm:
            within = within and palm_angle[i] < orientation_threshold
        s0 = ee[i, 0] - ee_at_spawn[i, 0]
        s1 = ee[i, 1] - ee_at_spawn[i, 1]
        s2 = ee[i, 2] - ee_at_spawn[i, 2]
        displaced = np.sqrt(((-0.0 + s0 * s0) + s1 * s1) + s2 * s2) >= displacement_threshold
        ok = within and displaced and steps[i] <= timeout_steps
        validated[i] = ok
        position_only[i] = within and not ok
        timeout[i] = (not within) and steps[i] >= timeout_steps
