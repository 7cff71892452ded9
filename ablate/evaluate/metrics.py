"""Metric accounting of the standardized benchmark (the paper's Sec. IV-A), env-free.

Pure numpy: the evaluation loop feeds one :class:`ModeAccumulator` per mode with the
per-step arrays it measured, so the accounting can be tested on scripted trajectories
and is the same whatever produced them. Shapes: ``n`` envs (the protocol uses 1).

Definitions, each a protocol field (``ablate.spec.schema.EvalProtocol``):

* ``dist = |ee - target|`` and ``disp = |ee - ee_at_spawn|``, body frame, after the step.
* ``steps_since_spawn`` counts policy steps since the target spawned, 1 on the first step.
* validated: ``dist < pos_threshold`` and ``disp >= displacement_threshold`` and
  ``steps_since_spawn <= timeout_steps``.
* position-only: ``dist < pos_threshold`` without the displacement condition (Table II's
  "position-only rate" includes the validated reaches; the counts keep both apart).
* timeout: ``steps_since_spawn >= timeout_steps`` without a position reach.
* a fall ends the target too; it counts as a target (so falling never improves a rate).
* any outcome resamples the target. Rates divide by all ended targets; the one still
  open when the steps run out is reported as ``targets_open_at_end`` and not counted.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Any

import numpy as np

NONE, VALIDATED, POSITION_ONLY, TIMEOUT, FALL = 0, 1, 2, 3, 4
OUTCOME_NAMES = {
    NONE: "none",
    VALIDATED: "validated",
    POSITION_ONLY: "position_only",
    TIMEOUT: "timeout",
    FALL: "fall",
}


@dataclass(frozen=True)
class ReachCriteria:
    pos_threshold: float
    displacement_threshold: float
    timeout_steps: int

    @classmethod
    def from_protocol(cls, protocol: Any) -> ReachCriteria:
        return cls(
            float(protocol.pos_threshold),
            float(protocol.displacement_threshold),
            int(protocol.timeout_steps),
        )


def classify(
    dist: np.ndarray,
    disp: np.ndarray,
    steps_since_spawn: np.ndarray,
    fell: np.ndarray,
    criteria: ReachCriteria,
) -> np.ndarray:
    """Outcome code per env, (n,) int8, from (n,) arrays; a fall takes precedence over everything."""
    dist = np.asarray(dist, dtype=np.float64)
    disp = np.asarray(disp, dtype=np.float64)
    steps = np.asarray(steps_since_spawn)
    fell = np.asarray(fell, dtype=bool)
    reached = dist < criteria.pos_threshold
    validated = (
        reached & (disp >= criteria.displacement_threshold) & (steps <= criteria.timeout_steps)
    )
    out = np.full(dist.shape, NONE, dtype=np.int8)
    out[~reached & (steps >= criteria.timeout_steps)] = TIMEOUT
    out[reached] = POSITION_ONLY
    out[validated] = VALIDATED
    out[fell] = FALL
    return out


def target_sequence_sha256(targets: np.ndarray) -> str:
    """sha256 of a target sequence (k, 3) as little-endian float64 bytes, row by row."""
    a = np.ascontiguousarray(np.asarray(targets, dtype="<f8").reshape(-1, 3))
    return hashlib.sha256(a.tobytes()).hexdigest()


def _error_sums(err: np.ndarray) -> tuple[float, float]:
    """Of velocity errors (k, 3) ``[vx, vy, vyaw]``: the summed xy norms and |yaw| errors."""
    return float(np.linalg.norm(err[:, :2], axis=1).sum()), float(np.abs(err[:, 2]).sum())


class ModeAccumulator:
    """Accumulates one evaluation mode's outcomes and per-step magnitudes over ``n_envs`` envs."""

    def __init__(
        self, mode: str, criteria: ReachCriteria, n_envs: int = 1, window_steps: int = 1
    ) -> None:
        self.mode = mode
        self.criteria = criteria
        self.n_envs = n_envs
        self.steps = 0  # env steps, summed over envs
        self.counts = {"validated": 0, "position_only_unvalidated": 0, "timeouts": 0, "falls": 0}
        self._open = np.zeros(n_envs, dtype=bool)
        self._reach_steps: list[int] = []
        self._reach_disp: list[float] = []
        self._arm_norm_sum = 0.0
        self._vel_err_xy_sum = 0.0
        self._vel_err_yaw_sum = 0.0
        self._vel_steps = 0
        # the cycle-averaged error: each env's signed error summed over its open window
        self.window_steps = window_steps
        self._win_sum = np.zeros((n_envs, 3))
        self._win_len = np.zeros(n_envs, dtype=np.int64)
        self._win_err_xy_sum = 0.0
        self._win_err_yaw_sum = 0.0
        self._windows = 0
        self._targets_by_fall = 0

    def spawn(self, env_ids: np.ndarray) -> None:
        """Targets spawned in ``env_ids`` (k,) at the start or after an outcome."""
        self._open[np.asarray(env_ids, dtype=np.intp)] = True

    def close(self, env_ids: np.ndarray) -> None:
        """Targets in ``env_ids`` (k,) that end without an outcome (their episode's time limit): not counted."""
        self._open[np.asarray(env_ids, dtype=np.intp)] = False

    def step(
        self,
        dist: np.ndarray,
        disp: np.ndarray,
        steps_since_spawn: np.ndarray,
        fell: np.ndarray,
        arm_action: np.ndarray,
        command: np.ndarray | None = None,
        base_velocity: np.ndarray | None = None,
        episode_started: np.ndarray | None = None,
    ) -> np.ndarray:
        """Account one step; returns the outcome per env (n,) int8 (see :func:`classify`).

        ``arm_action`` (n, a_arm) are the arm actions applied this step; ``command`` and
        ``base_velocity`` (n, 3) are ``[vx, vy, vyaw]`` commanded and measured in the body
        frame, given when tracking is scored (walking); ``episode_started`` (n,) bool marks
        the envs whose command and velocity are already a new episode's (reset this step),
        whose open tracking window is dropped. Envs with an outcome have their target
        closed; call :meth:`spawn` for them when the new target appears.
        """
        out = classify(dist, disp, steps_since_spawn, fell, self.criteria)
        n = out.shape[0]
        self.steps += n
        counted = self._open & (out != NONE)
        for code, key in (
            (VALIDATED, "validated"),
            (POSITION_ONLY, "position_only_unvalidated"),
            (TIMEOUT, "timeouts"),
        ):
            self.counts[key] += int(np.sum(counted & (out == code)))
        # Falls are counted whether or not a target was open: a fall is a fall.
        self.counts["falls"] += int(np.sum(out == FALL))
        v = counted & (out == VALIDATED)
        self._reach_steps.extend(int(s) for s in np.asarray(steps_since_spawn)[v])
        self._reach_disp.extend(float(d) for d in np.asarray(disp, dtype=np.float64)[v])
        self._targets_by_fall += int(np.sum(counted & (out == FALL)))
        self._open[out != NONE] = False
        arm = np.asarray(arm_action, dtype=np.float64).reshape(n, -1)
        self._arm_norm_sum += float(np.linalg.norm(arm, axis=1).sum())
        if command is not None and base_velocity is not None:
            err = np.asarray(command, dtype=np.float64) - np.asarray(
                base_velocity, dtype=np.float64
            )
            xy, yaw = _error_sums(err)
            self._vel_err_xy_sum += xy
            self._vel_err_yaw_sum += yaw
            self._vel_steps += n
            self._track_windows(err, episode_started)
        return out

    def _track_windows(self, err: np.ndarray, episode_started: np.ndarray | None) -> None:
        """Add one step's signed errors (n, 3) to each env's window; score the full ones."""
        if episode_started is not None:
            cut = np.asarray(episode_started, dtype=bool)
            self._win_sum[cut] = 0.0
            self._win_len[cut] = 0
        self._win_sum += err
        self._win_len += 1
        full = self._win_len >= self.window_steps
        if full.any():
            xy, yaw = _error_sums(self._win_sum[full] / self.window_steps)
            self._win_err_xy_sum += xy
            self._win_err_yaw_sum += yaw
            self._windows += int(full.sum())
            self._win_sum[full] = 0.0
            self._win_len[full] = 0

    def result(self) -> dict[str, Any]:
        """The mode's metrics (the eval.json fields) and the counts behind every rate."""
        c = self.counts
        by_fall = self._targets_by_fall
        targets = c["validated"] + c["position_only_unvalidated"] + c["timeouts"] + by_fall
        position = c["validated"] + c["position_only_unvalidated"]

        def rate(k: int) -> float | None:
            return k / targets if targets else None

        r: dict[str, Any] = {
            "steps": self.steps,
            "targets": targets,
            "targets_open_at_end": int(self._open.sum()),
            "targets_ended_by_fall": by_fall,
            "validated": c["validated"],
            "position_reaches": position,
            "position_only_unvalidated": c["position_only_unvalidated"],
            "timeouts": c["timeouts"],
            "falls": c["falls"],
            "validated_reach_rate": rate(c["validated"]),
            "position_only_rate": rate(position),
            "timeout_rate": rate(c["timeouts"]),
            "mean_time_to_reach_steps": float(np.mean(self._reach_steps))
            if self._reach_steps
            else None,
            "validated_per_1k_steps": c["validated"] / self.steps * 1000 if self.steps else None,
            "mean_displacement_m": float(np.mean(self._reach_disp)) if self._reach_disp else None,
            "arm_action_magnitude": self._arm_norm_sum / self.steps if self.steps else None,
        }
        if self._vel_steps:
            r["velocity_tracking_error_xy_mps"] = self._vel_err_xy_sum / self._vel_steps
            r["velocity_tracking_error_yaw_radps"] = self._vel_err_yaw_sum / self._vel_steps
            r["tracking_windows"] = self._windows
            r["tracking_window_steps"] = self.window_steps
            if self._windows:
                w = self._windows
                r["velocity_tracking_error_xy_cycle_mps"] = self._win_err_xy_sum / w
                r["velocity_tracking_error_yaw_cycle_radps"] = self._win_err_yaw_sum / w
        return r
