"""Training telemetry: ``telemetry.mcap``, one JSON message per iteration on ``/train/iteration``.

The channel carries a JSON schema (every key a number), so Foxglove plots it
directly. Messages are flat; keys:

- ``iteration``, ``env_steps`` (cumulative, summed over envs), ``fps`` (env steps/s
  of this iteration), ``wall_time_s`` (since training began), ``learning_rate``
- ``reward/loco``, ``reward/arm``: mean per-step branch reward over the rollout
- ``reward_terms/<branch>/<term>``: mean per-step weighted term over the rollout
- ``value_loss/<critic>``, ``explained_variance/<critic>``: critic ``unified`` or
  ``loco``/``arm``
- ``value_clip_fraction/<critic>``: share of the update's samples whose value prediction
  the value clip holds (no gradient there), mean over minibatches
- ``policy_loss/<surrogate>``: per-branch ratios name a surrogate by its branch
  (``loco``, ``arm``; none for a frozen branch acting on its mean, which has no ratio); a
  joint ratio names it by the critic whose advantage it uses
- ``approx_kl`` (of the joint ratio), ``clip_fraction``, ``entropy`` (summed over
  branches, mean over samples), ``action_std`` (mean over action dims)
- ``curriculum_level``, ``curriculum_reach_rate`` (the env's window rate that
  drives advancement)
- counts within this iteration: ``targets``, ``validated_reaches``,
  ``position_only_reaches``, ``timeouts``, ``falls``, ``diverged``
- ``validated_reach_rate`` = validated_reaches / targets of this iteration (0 when
  no target ended), ``falls_per_1k_steps`` = falls / env steps of this iteration * 1000

``explained_variance/<critic>`` is ``null`` where it is undefined (the rollout's returns
for that critic are constant); every other value is a finite number: the writer refuses
NaN and infinity, naming the iteration and the key, so the file is valid JSON throughout.

Time: ``log_time`` and ``publish_time`` are the **simulation clock**, not the wall clock:
``SIM_EPOCH_NS`` (2000-01-01T00:00:00Z, fixed) plus the simulated seconds each env has
run at the end of the iteration, ``(iteration + 1) * rollout_steps * policy_dt``. A
viewer (Foxglove) so shows a run as ``iterations * rollout_steps * policy_dt`` seconds
long, starting at that epoch; equal records give equal times. Every value except
``fps`` and ``wall_time_s`` is deterministic given the record.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from types import TracebackType
from typing import IO, Any

from mcap.writer import CompressionType, Writer

from ablate.io import fault_point, fsync_file, open_regular

TOPIC = "/train/iteration"
SCHEMA_NAME = "ablate.TrainIteration"
NONDETERMINISTIC_KEYS = ("fps", "wall_time_s")
# Keys that may be null (undefined), by prefix.
NULLABLE_PREFIXES = ("explained_variance/",)
# The fixed epoch of simulation-clock log times: 2000-01-01T00:00:00Z, in ns since 1970.
SIM_EPOCH_NS = 946_684_800 * 1_000_000_000


def sim_time_ns(sim_seconds: float) -> int:
    """A simulation-clock log time: ``SIM_EPOCH_NS`` plus ``sim_seconds`` (rounded to ns)."""
    return SIM_EPOCH_NS + round(sim_seconds * 1e9)


def nullable(key: str) -> bool:
    return key.startswith(NULLABLE_PREFIXES)


def telemetry_schema(keys: tuple[str, ...]) -> dict[str, Any]:
    """The JSON schema of a ``/train/iteration`` message with exactly ``keys``."""
    return {
        "title": SCHEMA_NAME,
        "type": "object",
        "properties": {
            k: {"type": ["number", "null"]} if nullable(k) else {"type": "number"} for k in keys
        },
        "required": list(keys),
        "additionalProperties": False,
    }


def refuse_non_finite(message: dict[str, Any], where: str) -> None:
    """ValueError naming ``where`` and the key for a NaN or infinity (or a null not allowed)."""
    for key, value in message.items():
        if value is None and nullable(key):
            continue
        if (
            not isinstance(value, int | float)
            or isinstance(value, bool)
            or not math.isfinite(value)
        ):
            raise ValueError(
                f"telemetry of {where}: {key} is {value!r}; every value must be a finite number"
            )


class TelemetryWriter:
    """Append-only per-iteration telemetry; the schema is fixed by the first message's keys."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        # O_NOFOLLOW: a planted symbolic link must not make this write outside the run dir
        fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o666)
        self._file: IO[bytes] = os.fdopen(fd, "wb")
        # small chunks: a killed process loses at most one chunk of messages
        self._writer = Writer(self._file, chunk_size=32 * 1024, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="ablate")
        self._channel: int | None = None
        self._keys: tuple[str, ...] = ()

    def _open_channel(self, keys: tuple[str, ...]) -> int:
        schema = telemetry_schema(keys)
        schema_id = self._writer.register_schema(
            SCHEMA_NAME, "jsonschema", json.dumps(schema, sort_keys=True).encode()
        )
        return self._writer.register_channel(TOPIC, "json", schema_id)

    def write(self, message: dict[str, float | int | None], sim_seconds: float) -> None:
        """Append one iteration's message, logged at ``sim_seconds`` on the simulation clock."""
        where = f"iteration {message.get('iteration')}"
        refuse_non_finite(message, where)
        keys = tuple(sorted(message))
        if self._channel is None:
            self._keys = keys
            self._channel = self._open_channel(keys)
        elif keys != self._keys:
            raise ValueError(f"telemetry of {where}: keys changed: {set(keys) ^ set(self._keys)}")
        stamp = sim_time_ns(sim_seconds)
        data = json.dumps(message, sort_keys=True, allow_nan=False).encode()
        self._writer.add_message(self._channel, log_time=stamp, data=data, publish_time=stamp)

    def close(self) -> None:
        """Finish the file (its summary and footer), fsync it and its folder entry; idempotent."""
        if self._file.closed:
            return
        try:
            self._writer.finish()
            self._file.flush()
            os.fsync(self._file.fileno())
        finally:
            self._file.close()
        fsync_file(self.path)
        fault_point("telemetry.mcap")

    def __enter__(self) -> TelemetryWriter:
        return self

    def __exit__(
        self, t: type[BaseException] | None, e: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def read_telemetry(path: Path) -> list[dict[str, Any]]:
    """All ``/train/iteration`` messages of a telemetry file, in order."""
    from mcap.reader import make_reader

    with os.fdopen(open_regular(path, what="telemetry file"), "rb") as f:  # never a FIFO
        reader = make_reader(f)
        return [json.loads(m.data) for _, _, m in reader.iter_messages(topics=[TOPIC])]
