"""The status journal and the run lock, without training: states as a reader sees them."""

from __future__ import annotations

import functools
import json
import subprocess
import sys
from pathlib import Path

import pytest

from ablate.io import RunDir
from ablate.run.journal import clear_attempt, display_state, hold_run_lock, lock_is_held
from ablate.run.progress import summary_line, sweep_progress


@functools.cache
def _record_json(iterations: int) -> str:
    """A real (resolved, hashed) record of ``iterations`` x 4 envs x 25 steps."""
    from ablate.spec.record import make_record, record_json
    from ablate.spec.resolve import resolve
    from ablate.spec.schema import RunSpec

    budget = {"iterations": iterations, "n_envs": 4, "rollout_steps": 25}
    spec = RunSpec.model_validate({"seed": 1, "budget": budget, "ppo": {"minibatch_size": 50}})
    return record_json(make_record(resolve(spec)))


def _run(tmp_path: Path, name: str, *, iterations: int = 10, **status: object) -> RunDir:
    run = RunDir(tmp_path / name)
    run.path.mkdir(parents=True)
    run.record.write_text(_record_json(iterations))
    if status.get("state") == "done":  # done proves its files: write some, hashed
        run.checkpoints.mkdir()
        run.final_checkpoint.write_bytes(b"weights")
        run.telemetry.write_bytes(b"telemetry")
        status.pop("state")
        run.write_done(json.loads(_record_json(iterations))["config_hash"], **status)
    elif status:
        run.write_status(**status)  # type: ignore[arg-type]
    return run


def test_running_without_a_lock_holder_reads_as_interrupted(tmp_path: Path) -> None:
    run = _run(tmp_path, "r", state="running", iteration=3)
    assert display_state(run) == "interrupted"
    # A live holder in another process: the run is running, and nobody else can claim it.
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from ablate.io import RunDir;"
            "from ablate.run.journal import hold_run_lock\n"
            "with hold_run_lock(RunDir(Path(sys.argv[1]))) as got:\n"
            "    print(got, flush=True); time.sleep(60)",
            str(run.path),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "True"
        assert lock_is_held(run)
        assert display_state(run) == "running"
        with hold_run_lock(run) as got:
            assert not got
    finally:
        holder.kill()
        holder.wait()
    # The kernel dropped the dead holder's lock: interrupted again, and claimable.
    assert display_state(run) == "interrupted"
    with hold_run_lock(run) as got:
        assert got


def test_clear_attempt_removes_partial_outputs_and_refuses_done_runs(tmp_path: Path) -> None:
    run = _run(tmp_path, "r", state="running")
    (run.checkpoints).mkdir()
    (run.checkpoints / "iter_000003.safetensors").write_bytes(b"partial")
    run.telemetry.write_bytes(b"partial")
    (run.path / ".status.json.abc.tmp").write_bytes(b"cut off")
    clear_attempt(run)
    assert sorted(p.name for p in run.path.iterdir()) == ["record.json", "status.json"]
    run.write_status("done")  # says done, proves nothing (no manifest, no files): not done
    clear_attempt(run)
    run.checkpoints.mkdir()
    run.final_checkpoint.write_bytes(b"weights")
    run.telemetry.write_bytes(b"telemetry")
    run.write_done(json.loads(_record_json(10))["config_hash"])
    with pytest.raises(RuntimeError, match="refusing to clear a done run"):
        clear_attempt(run)


def test_eta_comes_from_the_running_runs_fps(tmp_path: Path) -> None:
    done = _run(tmp_path, "a", state="done", iteration=10, fps=50.0)
    running = _run(tmp_path, "b", state="running", iteration=5, fps=100.0)
    planned = _run(tmp_path, "c", state="planned")
    with hold_run_lock(running):
        progress = sweep_progress("s", [done, running, planned], workers=1)
        # 500 steps left of b and 1000 of c, at 100 steps/s on one worker.
        assert progress.eta_s == pytest.approx(15.0)
        assert [r.state for r in progress.runs] == ["done", "running", "planned"]
        assert summary_line(progress) == "1/3 done, 1 running, ETA 0m15s"
    # With nothing running there is no measured fps, so no ETA.
    assert sweep_progress("s", [done, running, planned]).eta_s is None


def test_eta_counts_a_running_parent_stage_alone_before_its_children(tmp_path: Path) -> None:
    parent = _run(tmp_path, "_parents/p", state="running", iteration=5, fps=100.0)
    children = [_run(tmp_path / "s", f"c{i}", state="planned") for i in (1, 2)]
    with hold_run_lock(parent):
        progress = sweep_progress("s", [parent, *children], workers=2)
    # 500 steps of the parent on one slot (5 s), then 2 x 1000 steps on two slots (10 s)
    assert progress.eta_s == pytest.approx(15.0)
