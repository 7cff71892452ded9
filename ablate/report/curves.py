"""Learning curves from ``telemetry.mcap``: one JSON message per iteration on ``/train/iteration``.

The report needs a few series per run (reward per branch, validated reach rate,
curriculum level) and the final values of the training-time metrics; this module reads
them into numpy arrays of shape (iterations,) and aligns runs on their iteration index.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ablate.errors import UserError
from ablate.io import open_regular

TOPIC = "/train/iteration"

# Series the figures and the training-time table show: name -> (label, telemetry key);
# the keys are those of ablate/learn/telemetry.py.
CURVES: dict[str, tuple[str, str]] = {
    "reward_loco": ("training reward per step, loco branch", "reward/loco"),
    "reward_arm": ("training reward per step, arm branch", "reward/arm"),
    "validated_reach_rate": ("validated reach rate (training)", "validated_reach_rate"),
    "curriculum_level": ("curriculum level", "curriculum_level"),
}
# The range a series can take; a t-band over 3 seeds easily spills past it, and the
# figures clip what they draw to it (the numbers in report.json are not clipped).
CURVE_RANGE: dict[str, tuple[float | None, float | None]] = {
    "validated_reach_rate": (0.0, 1.0),
    "curriculum_level": (0.0, None),
}
# Per-iteration counts, summed over training for the training-time table.
COUNTERS: dict[str, tuple[str, str]] = {
    "validated_reaches": ("validated reaches (training, total)", "validated_reaches"),
    "position_only_reaches": ("position-only reaches (training, total)", "position_only_reaches"),
    "timeouts": ("timeouts (training, total)", "timeouts"),
    "falls": ("falls (training, total)", "falls"),
}


@dataclass(frozen=True)
class RunCurves:
    iteration: np.ndarray  # (T,) int
    series: dict[str, np.ndarray]  # name -> (T,) float; only the series the telemetry has
    keys: dict[str, str]  # name -> the telemetry key it came from

    def final(self, name: str) -> float | None:
        s = self.series.get(name)
        return float(s[-1]) if s is not None and s.size else None

    def total(self, name: str) -> float | None:
        s = self.series.get(name)
        return float(np.nansum(s)) if s is not None and s.size else None


def read_messages(path: Path) -> list[dict[str, Any]]:
    """Every ``/train/iteration`` message of an MCAP file, in log order."""
    from mcap.reader import make_reader

    try:
        with os.fdopen(open_regular(path, what="telemetry file"), "rb") as f:
            reader = make_reader(f)
            return [json.loads(m.data) for _, _, m in reader.iter_messages(topics=[TOPIC])]
    except FileNotFoundError:
        raise UserError("does not exist; was the run trained?", file=str(path)) from None
    except UserError:
        raise  # not a regular file, permission denied: already one line naming it
    except Exception as exc:  # a truncated or foreign file: say which
        raise UserError(
            f"is not a readable telemetry MCAP ({type(exc).__name__}: {exc})", file=str(path)
        ) from None


def read_curves(path: Path) -> RunCurves:
    msgs = read_messages(path)
    keys: set[str] = set().union(*(m.keys() for m in msgs)) if msgs else set()
    iteration = np.array([m.get("iteration", i) for i, m in enumerate(msgs)], dtype=np.int64)
    series: dict[str, np.ndarray] = {}
    used: dict[str, str] = {}
    for name, (_, k) in {**CURVES, **COUNTERS}.items():
        if k not in keys:
            continue
        series[name] = np.array([float(m.get(k, np.nan)) for m in msgs], dtype=np.float64)
        used[name] = k
    return RunCurves(iteration, series, used)


def band(
    curves: list[RunCurves], name: str, alpha: float = 0.05
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Iterations (T,), mean, lower and upper 95% t-band over seeds, on the iterations all runs share."""
    from scipy import stats as sps

    have = [c for c in curves if name in c.series]
    if not have:
        return None
    t = min(c.iteration.size for c in have)
    stack = np.stack([c.series[name][:t] for c in have])  # (seeds, T)
    mean = stack.mean(axis=0)
    n = stack.shape[0]
    if n > 1:
        half = sps.t.ppf(1 - alpha / 2, n - 1) * stack.std(axis=0, ddof=1) / np.sqrt(n)
    else:
        half = np.zeros_like(mean)
    return have[0].iteration[:t], mean, mean - half, mean + half
