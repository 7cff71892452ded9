"""``ablate train RUN_DIR`` takes the run lock, and refuses a done run unless ``--force``."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.integrity.helpers import run_cli, tree
from tests.run.helpers import REPO, ablate, assert_same_training, run_dirs


@pytest.mark.slow
def test_train_refuses_a_run_whose_lock_another_process_holds(reference, tmp_path: Path) -> None:
    records = tmp_path / "records"
    shutil.copytree(reference[0], records)
    run = sorted(run_dirs(records).values())[0]
    (run / "status.json").write_text('{"state": "running", "iteration": 1}')  # a launch on it
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from ablate.io import RunDir;"
            "from ablate.run.journal import hold_run_lock\n"
            "with hold_run_lock(RunDir(Path(sys.argv[1]))) as got:\n"
            "    print(got, flush=True); time.sleep(60)",
            str(run),
        ],
        cwd=REPO,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "True"
        before = tree(run)
        code, _, err = run_cli(["train", str(run)])
        assert code == 2 and "is held by another process" in err, err
        assert tree(run) == before
    finally:
        holder.kill()
        holder.wait()


@pytest.mark.slow
def test_train_force_says_what_it_overwrites_and_retrains_to_the_same_bytes(
    reference, tmp_path: Path
) -> None:
    records = tmp_path / "records"
    shutil.copytree(reference[0], records)
    run = sorted(run_dirs(records).values())[0]
    refused = ablate("train", run)
    assert refused.returncode == 2 and "is done and its files verify" in refused.stderr
    forced = ablate("train", run, "--force", "--sim-threads", "1")
    assert forced.returncode == 0, forced.stderr
    assert "retraining the done run" in forced.stderr
    assert "removing checkpoints/ (1 files), telemetry.mcap" in forced.stderr
    assert_same_training(run, run_dirs(reference[0])[run.name])
    check = ablate("check", "--sweeps-dir", tmp_path, "--records", records)
    assert check.returncode == 0, check.stdout
