"""A foreign sweep on mjlab's Cartpole task (CPU, smoke budget): planned, launched with its
own ``train``, audited from each run's params/env.yaml and agent.yaml, reported."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers import REPO, ablate
from tests.trainers.conftest import mjlab_train_command

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("launch_mjlab")]

TRAIN = mjlab_train_command()
if TRAIN is None:
    pytest.skip(
        "mjlab is not installed (scripts/bootstrap.sh makes .venv-mjlab)", allow_module_level=True
    )


EXAMPLE = REPO / "sweeps" / "examples" / "mjlab_cartpole_entropy.yaml"


def test_the_example_mjlab_sweep_launches_audits_and_reports_at_its_smoke_budget(
    tmp_path: Path,
) -> None:
    sweep = tmp_path / "mj.yaml"
    text = EXAMPLE.read_text()
    assert "command: [../../.venv-mjlab/bin/train]" in text
    sweep.write_text(text.replace("../../.venv-mjlab/bin/train", str(TRAIN)))
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--seeds", "2", "--records", records,
                  "--workers", "2", "--json", timeout=1800)  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"done"}, summary
    out = records / "mjlab_cartpole_entropy"
    plan = json.loads((out / "plan.json").read_text())
    for run in plan["runs"]:
        record = json.loads((out / run["run_id"] / "record.json").read_text())
        assert record["kind"] == "mjlab"
        assert record["config"]["agent"]["algorithm"]["entropy_coef"] == run["value"]
        assert record["config"]["env"]["episode_length_s"] == 0.2
        assert record["config"]["agent"]["seed"] == run["seed"]
        assert record["config"]["env"]["scene"]["num_envs"] == 2
    assert "agent.seed" in " ".join(
        json.loads((out / plan["runs"][0]["run_id"] / "planned.json").read_text())["command"]
    )
    report = ablate("report", "mjlab_cartpole_entropy", "--records", records, "--json")
    assert report.returncode == 0, report.stderr
    r = json.loads(report.stdout)
    assert r["registered"] == "before the runs" and r["kind"] == "mjlab"
    assert r["varied"] == "agent.algorithm.entropy_coef"
