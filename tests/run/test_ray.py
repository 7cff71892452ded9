"""``ablate launch --backend ray`` end to end on a real local Ray instance."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.run.helpers import assert_same_training, launch_json, launch_smoke, run_dirs, status

# one process runs the Ray tests: each starts a local Ray instance, and two at once compete
# for its ports and its session directory
pytestmark = pytest.mark.xdist_group("ray")


@pytest.mark.slow
def test_ray_backend_runs_the_smoke_sweep_bit_identical_to_local(reference, tmp_path: Path) -> None:
    records = tmp_path / "records"
    result = launch_smoke(records, "--backend", "ray", "--workers", "2", "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    summary = launch_json(result)
    assert (summary["backend"], summary["total"], summary["done"], summary["ran"]) == (
        "ray",
        3,
        3,
        3,
    )  # the parent stage and its two runs
    local = run_dirs(reference[0])
    for run_id, run in run_dirs(records).items():
        assert status(run)["state"] == "done"
        # The same record trains to the same bytes in a Ray task as in a local worker.
        assert_same_training(run, local[run_id])
    # Launching again through Ray runs nothing.
    again = launch_json(launch_smoke(records, "--backend", "ray", "--workers", "2", "--json"))
    assert again["ran"] == 0 and again["done"] == 3


@pytest.mark.slow
def test_an_address_where_no_cluster_listens_is_refused_before_writing(tmp_path: Path) -> None:
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    records = tmp_path / "records"
    result = launch_smoke(records, "--backend", "ray", "--address", f"127.0.0.1:{port}")
    assert result.returncode == 2
    assert result.stderr.startswith(
        f"ablate: error: --address 127.0.0.1:{port}: no Ray cluster answers"
    )
    assert not records.exists()


@pytest.mark.slow
def test_killing_the_ray_driver_leaves_its_runs_interrupted_and_a_relaunch_resumes(
    tmp_path: Path,
) -> None:
    """A real local Ray instance, its driver SIGKILLed mid-run: the run is interrupted, not failed."""
    from ablate.io import RunDir
    from ablate.run.journal import lock_is_held
    from tests.run.helpers import (
        SMOKE,
        SWEEP,
        ablate,
        by_value,
        kill,
        start_ablate,
        started_training,
        wait_for,
    )

    records = tmp_path / "records"
    # 200 iterations, not the smoke 3: the kill must land while the run trains (40 took the
    # runner ~2.5 s, and a loaded machine's kill once came after the run had finished)
    longer = ("--set", "budget.iterations=200")
    driver = start_ablate(
        "launch",
        SWEEP,
        *SMOKE,
        *longer,
        "--backend",
        "ray",
        "--workers",
        "1",
        "--records",
        records,
        "--allow-dirty",
        "--json",
        log=tmp_path / "launch.log",
    )
    wait_for(lambda: (records / "critic_only").is_dir() and len(run_dirs(records)) == 2, "records")
    victim = by_value(records)["unified"]  # one worker: plan order, unified first
    wait_for(lambda: started_training(victim), "the first run to start training in a Ray task")
    kill(driver.pid)
    driver.wait()
    # Ray's processes share the driver's fate; the task's process goes, and its lock with it.
    wait_for(lambda: not lock_is_held(RunDir(victim)), "the Ray worker to go", timeout=60)
    shown = launch_json(ablate("status", SWEEP, "--records", records, "--json"))
    states = {r["run_id"]: (r["state"], r["reason"]) for r in shown["runs"]}
    assert states[victim.name] == ("interrupted", None), states
    assert status(victim)["state"] == "running" and "SystemExit" not in str(status(victim))

    resumed = launch_smoke(records, *longer, "--backend", "ray", "--workers", "2", "--json")
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    summary = launch_json(resumed)
    assert summary["done"] == 3  # the parent stage and two runs
    assert {r["run_id"]: r["result"] for r in summary["runs"]}[victim.name] == "done"
    assert status(victim)["attempt"] == 2  # resumed from scratch, by the plain relaunch
    check = ablate("check", "--sweeps-dir", tmp_path, "--records", records)
    verified = re.search(r"(\d+)/(\d+) run directories verify", check.stdout)
    assert check.returncode == 0 and verified and verified[1] == verified[2], check.stdout
