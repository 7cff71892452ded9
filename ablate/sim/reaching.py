"""Targets and reach outcomes: the paper's eq. (1), vectorised over envs.

Targets live in the body frame, relative to the shoulder, so they move with the
robot. At spawn the end-effector position is recorded; each step

    dist = |ee - target|,  disp = |ee - ee_at_spawn|
    validated     = dist < pos_threshold and disp >= displacement_threshold and steps <= timeout
    position_only = dist < pos_threshold without the displacement (or after the time limit)
    timeout       = steps >= timeout without a reach

and any outcome (or a fall) resamples the target. With orientation on, a reach
also needs the palm within ``orientation_threshold`` of the commanded direction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ablate.sim.compiled_reaching import outcomes_pass
from ablate.sim.linalg import norm
from ablate.spec.schema import (
    PROTOCOL_TARGET_MODE,
    CommandRanges,
    CurriculumLevel,
    EvalProtocol,
    TargetSampling,
    TaskSpec,
)

PALM_DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class TaskLevel:
    """Everything one level (or the evaluation protocol) sets for the task."""

    commands: CommandRanges
    target: TargetSampling
    pos_threshold: float
    displacement_threshold: float
    timeout_steps: int
    use_orientation: bool
    orientation_threshold: float | None
    orientation_cone: float | None
    gripper: bool
    support: float
    azimuth: tuple[float, float]  # rad, the absolute targets' sector (config.task.target_azimuth)

    @staticmethod
    def from_level(level: CurriculumLevel, task: TaskSpec, min_distance: float) -> TaskLevel:
        """``min_distance``: the level's entry of ``derived.target_min_distance``."""
        return TaskLevel(
            commands=level.commands,
            target=level.target.model_copy(update={"min_distance": min_distance}),
            pos_threshold=level.pos_threshold,
            displacement_threshold=level.displacement_threshold,
            timeout_steps=level.timeout_steps,
            use_orientation=level.use_orientation,
            orientation_threshold=level.orientation_threshold,
            orientation_cone=level.orientation_cone,
            gripper=level.gripper,
            support=level.support,
            azimuth=task.target_azimuth,
        )

    @staticmethod
    def from_protocol(protocol: EvalProtocol, mode: str, task: TaskSpec) -> TaskLevel:
        commands = CommandRanges() if mode == "standing" else protocol.walking_command
        return TaskLevel(
            commands=commands,
            target=TargetSampling(
                radius=protocol.target_radius,
                height=protocol.target_height,
                mode=PROTOCOL_TARGET_MODE,
                workspace_radius=protocol.target_radius[1],
                min_distance=protocol.min_target_distance,
            ),
            pos_threshold=protocol.pos_threshold,
            displacement_threshold=protocol.displacement_threshold,
            timeout_steps=protocol.timeout_steps,
            use_orientation=False,
            orientation_threshold=None,
            orientation_cone=None,
            gripper=False,
            support=protocol.support,
            azimuth=task.target_azimuth,
        )


def sample_absolute(
    rng: np.random.Generator, m: int, target: TargetSampling, azimuth: tuple[float, float]
) -> np.ndarray:
    """(m, 3) points on the shell around the shoulder: radius, height and azimuth (rad) ranges."""
    radius = rng.uniform(target.radius[0], target.radius[1], m)
    dz = np.clip(rng.uniform(target.height[0], target.height[1], m), -radius, radius)
    angle = rng.uniform(azimuth[0], azimuth[1], m)
    horizontal = np.sqrt(np.maximum(radius**2 - dz**2, 0.0))
    return np.stack([horizontal * np.cos(angle), horizontal * np.sin(angle), dz], axis=1)


def sample_targets(
    rng: np.random.Generator,
    ee: np.ndarray,
    target: TargetSampling,
    azimuth: tuple[float, float],
) -> np.ndarray:
    """(m, 3) new targets for end-effectors at ``ee`` (m, 3), body frame from the shoulder.

    relative: an offset from the end-effector, length in [min_distance, radius span];
    absolute: on the shell, in the ``azimuth`` sector (rad; ``TaskLevel.azimuth``); mixed:
    each target one or the other, evenly. All are kept in the workspace ball and pushed to
    at least ``min_distance`` from the end-effector.
    """
    m = ee.shape[0]
    min_distance = target.min_distance
    assert min_distance is not None, "TaskLevel.from_level sets the level's derived distance"
    absolute = sample_absolute(rng, m, target, azimuth)
    direction = rng.normal(size=(m, 3))
    direction /= np.maximum(norm(direction, axis=1, keepdims=True), 1e-9)
    span = max(target.radius[1] - target.radius[0], min_distance)
    length = np.asarray(rng.uniform(min_distance, span, m))
    relative = ee + direction * length[:, None]
    share = {"relative": 1.0, "mixed": 0.5, "absolute": 0.0}[target.mode]
    use_relative = np.asarray(rng.uniform(size=m)) < share
    out = np.where(use_relative[:, None], relative, absolute)
    r = norm(out, axis=1, keepdims=True)
    out = np.where(
        r > target.workspace_radius, out * (target.workspace_radius / np.maximum(r, 1e-9)), out
    )
    delta = out - ee
    d = norm(delta, axis=1, keepdims=True)
    away = np.where(d > 1e-9, delta / np.maximum(d, 1e-9), direction)
    return np.where(d < min_distance, ee + away * min_distance, out)


def sample_palm_dirs(rng: np.random.Generator, m: int, level: TaskLevel) -> np.ndarray:
    """(m, 3) commanded palm directions, body frame: palm-down, tilted within the cone."""
    if not level.use_orientation:
        return np.zeros((m, 3))
    cone = level.orientation_cone or 0.0
    tilt = rng.uniform(0.0, cone, m)
    heading = rng.uniform(-np.pi, np.pi, m)
    return np.stack(
        [np.sin(tilt) * np.cos(heading), np.sin(tilt) * np.sin(heading), -np.cos(tilt)], axis=1
    )


@dataclass
class Outcomes:
    """(m,) bool per env: what happened to its target this step."""

    validated: np.ndarray
    position_only: np.ndarray
    timeout: np.ndarray

    @property
    def any(self) -> np.ndarray:
        return self.validated | self.position_only | self.timeout


def palm_angle(palm_dir: np.ndarray, palm_cmd: np.ndarray) -> np.ndarray:
    """(m,) angle, rad, between (m, 3) unit palm directions and the commanded ones."""
    return np.arccos(np.clip((palm_dir * palm_cmd).sum(axis=1), -1.0, 1.0))


def reach_outcomes(
    level: TaskLevel,
    ee: np.ndarray,
    target: np.ndarray,
    ee_at_spawn: np.ndarray,
    steps_since_spawn: np.ndarray,
    palm_dir: np.ndarray,
    palm_cmd: np.ndarray,
) -> tuple[Outcomes, np.ndarray]:
    """Eq. (1) for (m, 3) positions and (m,) step counts; returns outcomes and (m,) distances.

    A target is validated when the hand is within ``pos_threshold`` of it (and, with
    orientation, the palm within ``orientation_threshold`` of the commanded direction),
    having moved at least ``displacement_threshold`` since the target spawned, no later than
    ``timeout_steps``; within but not validated is position-only; not within at
    ``timeout_steps`` is a timeout (``reach_outcomes_reference`` is the same in numpy).
    """
    m = ee.shape[0]
    use_palm = bool(level.use_orientation and level.orientation_threshold is not None)
    angle = palm_angle(palm_dir, palm_cmd) if use_palm else np.zeros(m)
    dist = np.empty(m)
    validated = np.empty(m, dtype=bool)
    position_only = np.empty(m, dtype=bool)
    timeout = np.empty(m, dtype=bool)
    outcomes_pass(
        ee,
        target,
        ee_at_spawn,
        steps_since_spawn,
        float(level.pos_threshold),
        float(level.displacement_threshold),
        int(level.timeout_steps),
        angle,
        use_palm,
        float(level.orientation_threshold or 0.0),
        dist,
        validated,
        position_only,
        timeout,
    )
    return Outcomes(validated, position_only, timeout), dist


def reach_outcomes_reference(
    level: TaskLevel,
    ee: np.ndarray,
    target: np.ndarray,
    ee_at_spawn: np.ndarray,
    steps_since_spawn: np.ndarray,
    palm_dir: np.ndarray,
    palm_cmd: np.ndarray,
) -> tuple[Outcomes, np.ndarray]:
    """``reach_outcomes`` as numpy, the definition its compiled pass is tested against."""
    dist = norm(ee - target, axis=1)
    within = dist < level.pos_threshold
    if level.use_orientation and level.orientation_threshold is not None:
        within &= palm_angle(palm_dir, palm_cmd) < level.orientation_threshold
    displaced = norm(ee - ee_at_spawn, axis=1) >= level.displacement_threshold
    in_time = steps_since_spawn <= level.timeout_steps
    validated = within & displaced & in_time
    position_only = within & ~validated
    timeout = ~within & (steps_since_spawn >= level.timeout_steps)
    return Outcomes(validated, position_only, timeout), dist
