"""Per-iteration telemetry of a sweep as one CSV, for spreadsheets and pandas.

One row per run and iteration, in plan order: ``run_id``, ``value`` (the varied value,
the arm), ``seed``, ``state``, then every telemetry key (``ablate/learn/telemetry.py``)
in sorted order; a key a run does not log (``value_loss/unified`` in a per_branch run)
is empty. Values are written as Python's ``repr`` of the logged float, so nothing is
rounded.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RECORD_MAX_BYTES, RunDir, atomic_write_text, read_small_json

FIXED_COLUMNS = ("run_id", "value", "seed", "state")


def _identity(run: RunDir) -> tuple[Any, Any]:
    record = read_small_json(run.record, limit=RECORD_MAX_BYTES, what="record.json")
    varied = (record.get("run") or {}).get("varied") or {}
    return varied.get("value"), record["config"].get("seed")


def telemetry_csv(runs: list[RunDir]) -> str:
    """The CSV text of ``runs``' telemetry (runs without a telemetry file are skipped)."""
    from ablate.learn.telemetry import read_telemetry

    rows: list[dict[str, Any]] = []
    keys: set[str] = set()
    for run in runs:
        if not run.telemetry.is_file():
            continue
        value, seed = _identity(run)
        state = run.read_state()
        for message in read_telemetry(run.telemetry):
            keys.update(message)
            text = value if isinstance(value, str) else json.dumps(value)
            rows.append(
                {"run_id": run.path.name, "value": text, "seed": seed, "state": state, **message}
            )
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=[*FIXED_COLUMNS, *sorted(keys)], lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    return out.getvalue()


def export_csv(runs: list[RunDir], out: Path) -> int:
    """Write the CSV atomically; returns the number of data rows."""
    text = telemetry_csv(runs)
    rows = text.count("\n") - 1
    if rows <= 0:
        raise UserError(
            "no run of this sweep has telemetry yet; launch it first", file=str(out.parent)
        )
    atomic_write_text(out, text)
    return rows
