"""The metrics of an imported study, read from each run's own directory.

- ``TAG:REDUCTION`` (``--metric``): a TensorBoard scalar tag, reduced over its points in
  step order: ``last``, ``max``, ``min``, ``mean`` or ``mean_last:K`` (the mean of the last
  K points). Event files (``events.out.tfevents.*``) are found anywhere under the run
  directory and read with the ``tensorboard`` package's event reader (no TensorFlow); a
  tag logged in two of its folders is refused as ambiguous.
- ``FILE:KEY`` (``--metric-json``): the number at the dotted ``KEY`` of a JSON file
  relative to the run directory (``eval.json:final.reward``).

Each value is one finite float per run; anything else is a UserError naming the run.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.spec.loading import read_json_file

EVENT_PREFIX = "events.out.tfevents."
_REDUCTION = re.compile(r"^(.+):(last|max|min|mean|mean_last:(\d+))$")
REDUCTIONS = "last, max, min, mean, mean_last:K"


@dataclass(frozen=True)
class TbMetric:
    tag: str
    reduction: str
    k: int | None = None


@dataclass(frozen=True)
class JsonMetric:
    file: str
    key: str


def parse_tb_metric(text: str) -> TbMetric:
    m = _REDUCTION.match(text)
    if m is None:
        raise UserError(
            f"is {text!r}; a TensorBoard metric is TAG:REDUCTION, REDUCTION one of {REDUCTIONS}",
            file="--metric",
        )
    tag, reduction, k = m.group(1), m.group(2), m.group(3)
    if k is not None:
        if int(k) < 1:
            raise UserError(f"is {text!r}; mean_last:K needs K >= 1", file="--metric")
        return TbMetric(tag, "mean_last", int(k))
    return TbMetric(tag, reduction)


def parse_json_metric(text: str) -> JsonMetric:
    file, sep, key = text.rpartition(":")
    if not sep or not file or not key or Path(file).is_absolute() or ".." in Path(file).parts:
        raise UserError(
            f"is {text!r}; a JSON metric is FILE:KEY, FILE relative to the run directory "
            "(eval.json:final.reward)",
            file="--metric-json",
        )
    return JsonMetric(file, key)


def _reduce(points: list[float], metric: TbMetric) -> float:
    if metric.reduction == "last":
        return points[-1]
    if metric.reduction == "max":
        return max(points)
    if metric.reduction == "min":
        return min(points)
    if metric.reduction == "mean":
        return sum(points) / len(points)
    assert metric.k is not None
    tail = points[-metric.k :]
    return sum(tail) / len(tail)


def tb_value(run_dir: Path, metric: TbMetric) -> tuple[float, dict[str, str]]:
    """(the reduced value, {event file: sha256}) of ``metric`` in ``run_dir``."""
    from ablate.trainers.common import sha256_file

    files = sorted(p for p in Path(run_dir).rglob(EVENT_PREFIX + "*") if p.is_file())
    if not files:
        raise UserError(f"holds no TensorBoard event file ({EVENT_PREFIX}*)", file=str(run_dir))
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    found: dict[Path, list[tuple[int, float]]] = {}
    for folder in sorted({f.parent for f in files}):
        acc = EventAccumulator(str(folder), size_guidance={"scalars": 0})
        acc.Reload()
        if metric.tag in acc.Tags()["scalars"]:
            found[folder] = [(e.step, e.value) for e in acc.Scalars(metric.tag)]
    if not found:
        raise UserError(
            f"has no TensorBoard scalar {metric.tag!r} in its event files", file=str(run_dir)
        )
    if len(found) > 1:
        raise UserError(
            f"logs {metric.tag!r} in {len(found)} folders ("
            + ", ".join(str(f.relative_to(run_dir)) for f in found)
            + "); which one the study means is ambiguous",
            file=str(run_dir),
        )
    folder, points = next(iter(found.items()))
    points.sort(key=lambda p: p[0])
    value = _reduce([v for _, v in points], metric)
    if not math.isfinite(value):
        raise UserError(f"gives {value} for {metric.tag!r}", file=str(run_dir))
    used = {f.relative_to(run_dir).as_posix(): sha256_file(f) for f in files if f.parent == folder}
    return float(value), used


def last_step(run_dir: Path, tag: str) -> int | None:
    """The highest step logged for ``tag`` in any event file under ``run_dir`` so far (a run
    still writing them: a record cut mid-write is left out), or None when none has it."""
    files = sorted(p for p in Path(run_dir).rglob(EVENT_PREFIX + "*") if p.is_file())
    if not files:
        return None
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    steps: list[int] = []
    for folder in sorted({f.parent for f in files}):
        acc = EventAccumulator(str(folder), size_guidance={"scalars": 0})
        acc.Reload()
        if tag in acc.Tags()["scalars"]:
            steps += [e.step for e in acc.Scalars(tag)]
    return max(steps) if steps else None


def json_value(run_dir: Path, metric: JsonMetric) -> tuple[float, dict[str, str]]:
    from ablate.trainers.common import sha256_file

    path = Path(run_dir) / metric.file
    data: Any = read_json_file(path, what="JSON metric file")
    node = data
    for part in metric.key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise UserError(f"has no key {metric.key!r}", file=str(path))
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, int | float) or not math.isfinite(node):
        raise UserError(f"is {node!r}, not a finite number", file=str(path), field=metric.key)
    return float(node), {metric.file: sha256_file(path)}


def metric_value(
    run_dir: Path, name: str, json_metrics: Sequence[str]
) -> tuple[float, dict[str, str]]:
    """The value of the analysis metric ``name`` in ``run_dir`` (a ``FILE:KEY`` JSON value when
    ``name`` is one of ``json_metrics``, else a ``TAG:REDUCTION`` TensorBoard scalar) and the
    files it was read from; UserError naming the file when it cannot be read."""
    if name in json_metrics:
        return json_value(run_dir, parse_json_metric(name))
    return tb_value(run_dir, parse_tb_metric(name))
