"""``ablate bench launch``: how close a launch comes to perfect packing of its runs on its workers.

The ideal wall time of a sweep is the sum of its run times divided by the workers;
the ratio wall / ideal is the launcher's overhead (scheduling gaps, planning, process
start-up), measured in one run on this machine. Two ideals are reported: with run
time as the trainer's wall time (strict: process start-up and imports count as
overhead) and as the worker process's whole life.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any


def bench_launch(sweep: Path, *, budget: str, seeds: int, workers: int) -> dict[str, Any]:
    from ablate.run.launch import LaunchOptions, launch

    with tempfile.TemporaryDirectory(prefix="ablate-bench-launch-") as records:
        started = time.monotonic()
        summary = launch(
            LaunchOptions(
                sweep=sweep,
                seeds=seeds,
                budget=budget,
                workers=workers,
                records=Path(records),
                allow_dirty=True,
                quiet=True,
            )
        )
        wall_total = time.monotonic() - started
    ran = summary.ran
    train = [r.train_seconds or 0.0 for r in ran]
    process = [r.worker_seconds or 0.0 for r in ran]
    ideal_train = sum(train) / workers
    ideal_process = sum(process) / workers
    return {
        "runs": len(ran),
        "failed": len(summary.failed),
        "workers": workers,
        "budget": budget,
        "run_train_seconds": [round(t, 2) for t in train],
        "run_process_seconds": [round(t, 2) for t in process],
        "wall_s_schedule": round(summary.wall_s, 2),
        "wall_s_total": round(wall_total, 2),
        "ideal_s_train": round(ideal_train, 2),
        "ideal_s_process": round(ideal_process, 2),
        "ratio_schedule_vs_train": round(summary.wall_s / ideal_train, 3) if ideal_train else None,
        "ratio_schedule_vs_process": round(summary.wall_s / ideal_process, 3)
        if ideal_process
        else None,
        "ratio_total_vs_train": round(wall_total / ideal_train, 3) if ideal_train else None,
        "target_ratio": 1.15,
    }
