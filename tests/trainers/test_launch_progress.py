"""Progress lines and the calibrated estimate of a foreign launch, on real Hydra runs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tests.trainers.foreign_runs import run_hydra, write_hydra_app
from tests.trainers.test_launch_hydra import _states, _sweep

pytest.importorskip("hydra")

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("launch_hydra")]


def test_last_step_is_the_last_step_the_app_logged(tmp_path: Path) -> None:
    from ablate.trainers.metrics import last_step

    run = run_hydra(write_hydra_app(tmp_path / "app"), tmp_path / "run", "steps=7")
    assert last_step(run, "Train/mean_reward") == 6
    assert last_step(run, "Train/no_such_tag") is None
    assert last_step(tmp_path / "app", "Train/mean_reward") is None  # no event file


def test_a_launch_shows_progress_and_estimates_from_its_own_trained_runs(tmp_path: Path) -> None:
    from ablate.trainers.sweep.launch import launch_foreign

    sweep = _sweep(tmp_path / "s", seeds=1)
    # runs of a few seconds, so that the launcher looks at them while they train
    sweep.write_text(sweep.read_text().replace("smoke: {steps: 6}", "smoke: {steps: 20000}"))
    records = tmp_path / "rec"
    lines: list[str] = []
    summary = launch_foreign(sweep, seeds=None, budget="smoke", records=records, workers=2,
                             echo=lines.append, progress_s=0.2)  # fmt: skip
    assert summary.exit_code == 0, summary.lines()
    assert "estimate: 2 runs to train; no calibration yet" in "\n".join(lines), lines
    progress = [ln for ln in lines if ": running " in ln]
    assert progress, lines
    for ln in progress:
        assert re.fullmatch(
            r"hy-0\.[12]-s1-\S+: running \d+ s, Train/mean_reward "
            r"(not logged yet|at step \d+)",
            ln,
        ), ln
    # a run left running (a killed launcher) is estimated from the one that trained
    victim, other = sorted(_states(records, "hy"))
    trained_s = _states(records, "hy")[other]["train_s"]
    (records / "hy" / victim / "foreign_status.json").write_text(json.dumps({"state": "running"}))
    lines.clear()
    again = launch_foreign(sweep, seeds=None, budget="smoke", records=records, workers=2,
                           echo=lines.append)  # fmt: skip
    assert again.trained == [victim]
    assert (
        f"estimate: 1 run to train, about {trained_s:.0f} s on 2 workers (the mean "
        in "\n".join(lines)
    ), lines
