"""What a step writes before its physics, compiled: the controls and the support's wrench.

As numpy, the controls and the support's ``wrench`` are ~20 small calls per step (a clip,
slices, products, two column writes, a concatenate; maxima, negations, scaled sums). Each
value here is formed as they formed it (``nominal + scale * action`` after the clip;
``max(k (h0 - h) - d vz, 0)``, ``k_up tilt - d_up omega``, times the strength), so the
controls and the wrench keep their bits; the pinned rollouts, whose first levels hold the
support, check both. The wrench's one matrix product stays numpy's (its summation order
is BLAS's).
"""

from __future__ import annotations

import numba


@numba.njit(cache=True)
def write_controls(  # pragma: no cover - compiled
    actions, clip, split, applied_loco, applied_arm, zero_loco, zero_arm, actuators_loco,
    actuators_arm, nominal_loco, nominal_arm, scale, ctrl, clipped, applied,
):  # fmt: skip
    """Clip (n, a) ``actions`` into ``clipped``; write the applied joints' controls into
    ``ctrl`` and the applied actions (loco then arm, zero where a branch is zeroed) into
    ``applied`` (n, applied_loco + applied_arm)."""
    n, a = actions.shape
    lo, hi = -clip, clip
    for i in range(n):
        for j in range(a):
            v = actions[i, j]
            # np.clip's order: the lower bound first, NaN passed through
            if v < lo:
                v = lo
            if v > hi:
                v = hi
            clipped[i, j] = v
        for j in range(applied_loco):
            u = 0.0 if zero_loco else clipped[i, j]
            applied[i, j] = u
            ctrl[i, actuators_loco[j]] = nominal_loco[j] + scale * u
        for j in range(applied_arm):
            u = 0.0 if zero_arm else clipped[i, split + j]
            applied[i, applied_loco + j] = u
            ctrl[i, actuators_arm[j]] = nominal_arm[j] + scale * u


@numba.njit(cache=True)
def support_wrench(  # pragma: no cover - compiled
    strength, k_height, d_height, k_upright, d_upright, nominal_height, height, vz, rot,
    omega_world, out,
):  # fmt: skip
    """(m, 6) world force then torque into ``out``; ``omega_world`` (m, 3) is R w."""
    for i in range(height.shape[0]):
        f = k_height * (nominal_height - height[i]) - d_height * vz[i]
        # np.maximum(f, 0.0): f where f >= 0 or NaN
        if f < 0.0:
            f = 0.0
        out[i, 0] = 0.0 * strength
        out[i, 1] = 0.0 * strength
        out[i, 2] = f * strength
        # up = rot[:, :, 2]; tilt axis (up_y, -up_x, 0); yaw left to the robot
        out[i, 3] = (k_upright * rot[i, 1, 2] - d_upright * omega_world[i, 0]) * strength
        out[i, 4] = (k_upright * -rot[i, 0, 2] - d_upright * omega_world[i, 1]) * strength
        out[i, 5] = (k_upright * 0.0 - d_upright * 0.0) * strength
