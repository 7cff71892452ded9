"""``ablate bench launch``: how close a launch comes to perfect packing of its runs on its workers.

The ideal wall time of a sweep is the sum of its run times divided by the workers;
wall / ideal is the launcher's overhead (planning, worker start-up, scheduling gaps,
shutdown), measured in one run on this machine. A run's time is the trainer's own wall
time (``train_seconds``: strict, worker start-up counts as overhead); the time a worker
slot was held per run (``slot_seconds``: claim, journal, training) gives a second ideal.
The load average is reported too: on a shared machine it says how far to trust the ratio.
"""

from __future__ import annotations

import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ablate.rundir.analysis_journal import Design


def bench_launch(
    sweep: Path,
    *,
    budget: str,
    seeds: int,
    workers: int,
    design: Callable[[Any], Design],
    sets: tuple[str, ...] = (),
) -> dict[str, Any]:
    """``design``: what the launch journals (:attr:`ablate.run.launch.LaunchOptions.design`)."""
    from ablate.run.launch import LaunchOptions, launch

    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="ablate-bench-launch-") as records:
        started = time.monotonic()
        summary = launch(
            LaunchOptions(
                sweep=sweep,
                seeds=seeds,
                budget=budget,
                sets=sets,
                workers=workers,
                records=Path(records),
                allow_dirty=True,
                quiet=True,
                design=design,
            )
        )
        wall = time.monotonic() - started
    ran = summary.ran
    train = [r.train_seconds or 0.0 for r in ran]
    slot = [r.worker_seconds or 0.0 for r in ran]
    ideal_train = sum(train) / workers
    ideal_slot = sum(slot) / workers
    return {
        "runs": len(ran),
        "failed": len(summary.failed),
        "workers": workers,
        "budget": budget,
        "sets": list(sets),
        "cpu_count": os.cpu_count(),
        "load_average_before": round(load_before, 2),
        "load_average_after": round(os.getloadavg()[0], 2),
        "run_train_seconds": [round(t, 3) for t in train],
        "run_slot_seconds": [round(t, 3) for t in slot],
        "wall_s": round(wall, 3),
        "ideal_s": round(ideal_train, 3),
        "ideal_s_slot": round(ideal_slot, 3),
        "ratio": round(wall / ideal_train, 3) if ideal_train else None,
        "ratio_slot": round(wall / ideal_slot, 3) if ideal_slot else None,
        "target_ratio": 1.15,
    }
