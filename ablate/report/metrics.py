"""The report's name for the benchmark metric catalogue, defined in ``ablate.metric_catalogue``.

The catalogue lives below spec, because a sweep's analysis section validates its metric
names against it; report modules may import it from either place.
"""

from ablate.metric_catalogue import (
    BENCHMARK_METRICS,
    DEFAULT_SECONDARY,
    HEADLINE,
    METRIC_BY_KEY,
    MODES,
    MetricDef,
    all_metric_names,
    metric_def,
)

__all__ = [
    "BENCHMARK_METRICS",
    "DEFAULT_SECONDARY",
    "HEADLINE",
    "METRIC_BY_KEY",
    "MODES",
    "MetricDef",
    "all_metric_names",
    "metric_def",
]
