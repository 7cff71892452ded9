"""The benchmark metrics a report can test: names (``MODE.KEY`` of ``eval.json``), labels, ranges.

Stdlib only, below spec: the sweep's ``analysis`` section (``ablate.spec.analysis``)
validates its metric names against this list on the plan/lock/check path, and the report
reads labels and ranges from it.
"""

from __future__ import annotations

from dataclasses import dataclass

MODES = ("standing", "walking")


@dataclass(frozen=True)
class MetricDef:
    key: str  # field of one mode in eval.json
    label: str  # Table II's row name
    higher_is_better: bool
    percent: bool = False  # a rate in [0, 1]
    modes: tuple[str, ...] = MODES
    # a count of the mode (an eval.json key) per 1,000 of its env steps (``steps``, summed
    # over the protocol's envs), derived by the report: a count alone means another thing
    # at every evaluation.n_envs
    per_1k_of: str | None = None

    @property
    def bounds(self) -> tuple[float, float | None]:
        """The values the metric can take: rates [0, 1]; every other benchmark metric >= 0."""
        return (0.0, 1.0) if self.percent else (0.0, None)


BENCHMARK_METRICS: tuple[MetricDef, ...] = (
    MetricDef("validated_reach_rate", "Validated reach rate", True, percent=True),
    MetricDef("position_only_rate", "Position-only rate", True, percent=True),
    MetricDef("mean_time_to_reach_steps", "Avg. time-to-reach (steps)", False),
    MetricDef("validated_per_1k_steps", "Validated / 1K steps", True),
    MetricDef("timeout_rate", "Timeout rate", False, percent=True),
    MetricDef("mean_displacement_m", "Avg. displacement (m)", True),
    MetricDef("arm_action_magnitude", "Arm action magnitude", True),
    MetricDef("falls_per_1k_steps", "Falls / 1K steps", False, per_1k_of="falls"),
    MetricDef("falls", "Falls (total over the mode's env steps)", False),
    MetricDef(
        "velocity_tracking_error_xy_mps", "Velocity tracking error (m/s)", False, modes=("walking",)
    ),
    MetricDef(
        "velocity_tracking_error_yaw_radps",
        "Yaw-rate tracking error (rad/s)",
        False,
        modes=("walking",),
    ),
    MetricDef(
        "velocity_tracking_error_xy_cycle_mps",
        "Velocity tracking error, gait-cycle mean (m/s)",
        False,
        modes=("walking",),
    ),
    MetricDef(
        "velocity_tracking_error_yaw_cycle_radps",
        "Yaw-rate tracking error, gait-cycle mean (rad/s)",
        False,
        modes=("walking",),
    ),
)
METRIC_BY_KEY = {m.key: m for m in BENCHMARK_METRICS}

# The paper's headline: the confirmatory family when a sweep's analysis names none.
HEADLINE = ("standing.validated_reach_rate",)
# The rates and speeds the paper's finding rests on; beyond the headline, exploratory.
DEFAULT_SECONDARY = tuple(
    f"{mode}.{key}"
    for mode in MODES
    for key in (
        "validated_reach_rate",
        "mean_time_to_reach_steps",
        "validated_per_1k_steps",
        "timeout_rate",
    )
    if f"{mode}.{key}" not in HEADLINE
)


def all_metric_names() -> list[str]:
    return [f"{mode}.{m.key}" for mode in MODES for m in BENCHMARK_METRICS if mode in m.modes]


def metric_def(name: str) -> MetricDef | None:
    """The definition of ``MODE.KEY``, or None when there is no such benchmark metric."""
    mode, _, key = name.partition(".")
    m = METRIC_BY_KEY.get(key)
    return m if m is not None and mode in m.modes else None
