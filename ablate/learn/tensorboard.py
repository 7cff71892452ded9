"""TensorBoard scalars beside ``telemetry.mcap``: the same keys, one step per iteration.

Written with the ``tensorboard`` package's own event-file writer (no TensorFlow, no
torch SummaryWriter), into the run directory itself, so that

    tensorboard --logdir run_records/<sweep>

lists every run of the sweep under its run id, ``<sweep>-<varied value>-s<seed>-<hash>``:
the runs of one arm sort together, and the run filter (e.g. ``unified``) shows one arm.
Tags are the telemetry keys (``reward/loco``, ``value_loss/arm``, ...), so TensorBoard's
``/`` grouping puts each family in one section. The step is the iteration; the event's
wall time is the real time of the write (TensorBoard's "relative" axis).
"""

from __future__ import annotations

import time
from pathlib import Path
from types import TracebackType

# The event files' name prefix (TensorBoard finds them by it).
EVENT_FILE_PREFIX = "events.out.tfevents."


class ScalarWriter:
    """One event file in ``logdir``; ``write(step, scalars)`` adds one event per iteration."""

    def __init__(self, logdir: Path) -> None:
        from tensorboard.compat.proto import event_pb2, summary_pb2
        from tensorboard.summary.writer.event_file_writer import EventFileWriter

        self._event = event_pb2.Event
        self._summary = summary_pb2.Summary
        self._writer = EventFileWriter(str(logdir), max_queue_size=64, flush_secs=10)
        self._closed = False

    def write(self, step: int, scalars: dict[str, float | int | None]) -> None:
        """One event at ``step``; a ``None`` (undefined) value is left out of it."""
        values = [
            self._summary.Value(tag=key, simple_value=float(value))
            for key, value in sorted(scalars.items())
            if value is not None
        ]
        self._writer.add_event(
            self._event(wall_time=time.time(), step=step, summary=self._summary(value=values))
        )

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._writer.close()

    def __enter__(self) -> ScalarWriter:
        return self

    def __exit__(
        self, t: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def read_scalars(logdir: Path) -> dict[str, list[tuple[int, float]]]:
    """Every scalar tag of the event files in ``logdir`` -> [(step, value)], via TensorBoard's reader."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    accumulator = EventAccumulator(str(logdir), size_guidance={"scalars": 0})
    accumulator.Reload()
    return {
        tag: [(e.step, e.value) for e in accumulator.Scalars(tag)]
        for tag in accumulator.Tags()["scalars"]
    }
