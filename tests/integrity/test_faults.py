"""Fault injection: a power cut right after each file write of a run, then a plain relaunch.

``ABLATE_FAULT=<boundary>`` (ablate/io.py) makes the process that crosses the boundary
SIGKILL itself, and a launch worker its launcher too, right after the write. For every
boundary of a smoke run (the launcher's record and status writes, the worker's status
writes, the final checkpoint, the telemetry's close, done, the outcome; eval's two files)
the test asserts:

- nothing silently accepted: right after the cut, a run reads as done only when its files
  verify, and every other run is not done;
- nothing lost: a plain relaunch (no flags) ends with every run done, exit 0, and every run
  bit-identical to the uninterrupted reference; ``check --records`` verifies them all.

Real launches, real workers, real SIGKILLs, the smoke budget.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from ablate.io import RunDir
from ablate.run.journal import lock_is_held
from ablate.rundir.verify import verify_done
from tests.run.helpers import (
    SMOKE,
    SWEEP,
    ablate,
    assert_same_training,
    launch_json,
    launch_smoke,
    run_dirs,
    wait_for,
)

#: (boundary, which process crosses it)
BOUNDARIES = [
    ("record.json", "launcher: the first record materialised"),
    ("status.json:planned", "launcher: the first planned status"),
    ("status.json:running", "worker: the run claimed (attempt written)"),
    ("status.json:running#2", "worker: the trainer started"),
    ("status.json:running#3", "worker: the last iteration's status"),
    ("final.safetensors", "worker: the final checkpoint written"),
    ("telemetry.mcap", "worker: the telemetry closed and fsynced"),
    ("status.json:done", "worker: done, with its manifest"),
    ("outcome", "worker: the outcome reported to the launcher"),
]


def _launch_with_fault(records: Path, boundary: str) -> subprocess.CompletedProcess[str]:
    return ablate(
        "launch", SWEEP, *SMOKE, "--records", records, "--allow-dirty", "--workers", "2", "--json",
        env={"ABLATE_FAULT": boundary},
    )  # fmt: skip


def _telemetry(run: Path) -> list[dict[str, float]]:
    """Every iteration's message, the wall-clock keys aside (the rest is deterministic)."""
    from ablate.learn.telemetry import NONDETERMINISTIC_KEYS, read_telemetry

    rows = read_telemetry(run / "telemetry.mcap")
    return [{k: v for k, v in r.items() if k not in NONDETERMINISTIC_KEYS} for r in rows]


def _states_after_cut(records: Path) -> dict[str, str]:
    """Run id -> state as ``ablate status`` shows it, once every worker has gone."""
    runs = run_dirs(records) if (records / "critic_only").is_dir() else {}
    for run in runs.values():
        wait_for(lambda r=run: not lock_is_held(RunDir(r)), "the killed worker to go", timeout=30)
    if not runs:
        return {}
    shown = launch_json(ablate("status", SWEEP, "--records", records, "--json"))
    return {r["run_id"]: r["state"] for r in shown["runs"]}


@pytest.mark.parametrize("boundary", [b for b, _ in BOUNDARIES])
@pytest.mark.slow
def test_a_cut_at_each_write_boundary_loses_nothing(
    boundary: str, reference, tmp_path: Path
) -> None:
    records = tmp_path / "records"
    cut = _launch_with_fault(records, boundary)
    assert cut.returncode == -9, f"the fault at {boundary} did not fire:\n{cut.stderr[-2000:]}"
    states = _states_after_cut(records)
    # Nothing silently accepted: done means verified; nothing else reads as done.
    for run_id, state in states.items():
        # the parent stage's row is _parents/<id>, beside the sweep's folder
        where = (
            records / run_id if run_id.startswith("_parents/") else records / "critic_only" / run_id
        )
        verdict = verify_done(where)
        assert (state == "done") == verdict.ok, (boundary, run_id, state, verdict)
    if boundary in ("record.json", "status.json:planned", "telemetry.mcap", "final.safetensors"):
        assert "done" not in states.values(), (boundary, states)

    relaunch = launch_smoke(records, "--workers", "2", "--json")
    assert relaunch.returncode == 0, relaunch.stdout + relaunch.stderr
    summary = launch_json(relaunch)
    assert summary["done"] == summary["total"] == 3  # the parent stage and two runs
    reference_runs = run_dirs(reference[0])
    for run_id, run in run_dirs(records).items():
        assert_same_training(run, reference_runs[run_id])
        assert _telemetry(run) == _telemetry(reference_runs[run_id]), f"{run_id}: telemetry lost"
    empty = tmp_path / "no-sweeps"
    empty.mkdir()
    check = ablate("check", "--sweeps-dir", empty, "--records", records)
    assert check.returncode == 0 and "3/3 run directories verify" in check.stdout, check.stdout
    ran = sorted(r["result"] for r in summary["runs"])
    print(f"FAULT {boundary:24s} after cut: {sorted(states.values())}  relaunch: {ran}  -> ok")


@pytest.mark.slow
def test_a_cut_during_eval_accepts_no_half_evaluation(reference, tmp_path: Path) -> None:
    """Cut after eval.mcap: no eval.json, the run still verifies; after eval.json: it is complete and bound."""
    import shutil

    from ablate.rundir.binding import verified_eval

    records = tmp_path / "records"
    shutil.copytree(reference[0], records)
    run = RunDir(sorted(run_dirs(records).values())[0])
    empty = tmp_path / "no-sweeps"
    empty.mkdir()
    for boundary in ("eval.mcap", "eval.json"):
        cut = ablate("eval", run.path, "--mode", "standing", env={"ABLATE_FAULT": boundary})
        assert cut.returncode == -9, cut.stderr[-2000:]
        check = ablate("check", "--sweeps-dir", empty, "--records", records)
        assert check.returncode == 0, check.stdout
        if boundary == "eval.mcap":
            assert not run.eval_json.exists()
            print(f"FAULT {boundary:24s} after cut: no eval.json; run verifies -> ok")
        else:
            data = verified_eval(run, verify_done(run))
            assert data is not None and data["modes"] == ["standing"]
            print(f"FAULT {boundary:24s} after cut: eval.json complete and bound -> ok")
