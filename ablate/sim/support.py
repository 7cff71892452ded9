"""The curriculum's body support: a spring-damper holding the pelvis up and upright.

Like a hand held out to an infant, it carries part of the weight while standing is
learned, and later levels fade it to zero. It is a world-frame wrench on the base
body (``xfrc_applied``), recomputed each control step and held over its substeps.
Gains are ``config.support`` at strength 1, scaled by robot mass / ``support.reference_mass``
(50 kg by default), times the
level's (or the evaluation's) ``support`` strength.
"""

from __future__ import annotations

import numpy as np

from ablate.sim.compiled_controls import support_wrench
from ablate.spec.schema import SupportSpec


class PelvisSupport:
    """Computes the (m, 6) support wrench for a strength in [0, 1]."""

    def __init__(self, spec: SupportSpec, total_mass: float, nominal_height: float) -> None:
        scale = total_mass / spec.reference_mass
        self.k_height = spec.height_stiffness * scale
        self.d_height = spec.height_damping * scale
        self.k_upright = spec.upright_stiffness * scale
        self.d_upright = spec.upright_damping * scale
        self.nominal_height = nominal_height

    def wrench(
        self,
        strength: float,
        height: np.ndarray,
        vz: np.ndarray,
        rot: np.ndarray,
        ang_vel_body: np.ndarray,
    ) -> np.ndarray:
        """(m, 6) force then torque, world frame, at the base body's centre of mass.

        height, vz: (m,); rot: (m, 3, 3) world from body; ang_vel_body: (m, 3).
        """
        m = height.shape[0]
        out = np.zeros((m, 6))
        if strength <= 0.0:
            return out
        # only push up: the support holds, it never pulls the robot down onto the floor
        out[:, 2] = np.maximum(
            self.k_height * (self.nominal_height - height) - self.d_height * vz, 0.0
        )
        up = rot[:, :, 2]  # body z axis in the world
        # torque along up x ez rotates up towards ez (magnitude sin(tilt))
        tilt_axis = np.empty((m, 3))
        tilt_axis[:, 0] = up[:, 1]
        np.negative(up[:, 0], out=tilt_axis[:, 1])
        tilt_axis[:, 2] = 0.0
        omega_world = np.matmul(rot, ang_vel_body[:, :, None])[:, :, 0]
        omega_world[:, 2] = 0.0  # yaw is the robot's own business
        out[:, 3:] = self.k_upright * tilt_axis - self.d_upright * omega_world
        out *= strength
        return out

    def wrench_into(
        self,
        strength: float,
        height: np.ndarray,
        vz: np.ndarray,
        rot: np.ndarray,
        ang_vel_body: np.ndarray,
        out: np.ndarray,
    ) -> None:
        """``wrench``'s (m, 6) values written into ``out`` (a view of the batch's
        ``xfrc_applied`` rows), the same bits, in one compiled pass (strength > 0)."""
        omega_world = np.matmul(rot, ang_vel_body[:, :, None])[:, :, 0]
        support_wrench(
            float(strength),
            self.k_height,
            self.d_height,
            self.k_upright,
            self.d_upright,
            self.nominal_height,
            height,
            vz,
            rot,
            omega_world,
            out,
        )
