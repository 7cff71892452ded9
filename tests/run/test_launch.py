"""``ablate launch`` on the local backend: real worker processes, real training, real kills."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ablate.io import RunDir
from ablate.run.journal import lock_is_held
from tests.helpers import fixed_design_sweep
from tests.run.helpers import (
    REPO,
    SMOKE,
    SWEEP,
    ablate,
    ablate_on_tty,
    assert_same_training,
    by_value,
    kill,
    launch_json,
    launch_smoke,
    read_json_log,
    run_dirs,
    snapshot,
    start_ablate,
    started_training,
    status,
    wait_for,
)


@pytest.mark.slow
def test_relaunch_runs_nothing_and_touches_no_file(reference, tmp_path: Path) -> None:
    records, first = reference
    runs = run_dirs(records)
    assert len(runs) == 2 and all(status(r)["state"] == "done" for r in runs.values())
    # Not a terminal: plain log lines, one per state change, and the summary.
    for run_id in runs:
        assert f"ablate: {run_id} done" in first.stdout
    # the sweep's parent stage and its two runs
    assert "3/3 done (3 ran here" in first.stdout
    # one seed per arm can never reach alpha: said before the start, journalled before any run
    assert "this design cannot reach alpha = 0.05" in first.stdout.split("ablate: ")[0]
    journal = records / "critic_only" / "analysis_journal.json"
    (entry,) = json.loads(journal.read_text())["entries"]
    assert entry["before_first_run"] and entry["exploratory"]
    assert sorted(entry["run_ids"]) == sorted(runs)
    journal_bytes = journal.read_bytes()
    before = {k: snapshot(v) for k, v in runs.items()}
    again = launch_smoke(records, "--json")
    assert again.returncode == 0, again.stderr
    summary = launch_json(again)
    assert (summary["total"], summary["done"], summary["ran"]) == (3, 3, 0)
    assert {r["result"] for r in summary["runs"]} == {"already_done"}
    assert summary["design"]["exploratory"] and summary["design"]["min_p"] == 1.0
    assert {k: snapshot(v) for k, v in runs.items()} == before
    assert journal.read_bytes() == journal_bytes  # the same analysis is journalled once


@pytest.mark.slow
def test_status_prints_the_table_from_disk(reference) -> None:
    records, _ = reference
    table = ablate("status", SWEEP, "--records", records)
    assert table.returncode == 0, table.stderr
    for run_id in run_dirs(records):
        assert run_id in table.stdout
    assert "3/3 done" in table.stdout
    as_json = launch_json(ablate("status", "critic_only", "--records", records, "--json"))
    assert (as_json["total"], as_json["done"], as_json["failed"]) == (3, 3, 0)
    assert all(r["iteration"] == r["iterations"] == 3 for r in as_json["runs"])
    missing = ablate("status", SWEEP, "--records", records / "nowhere")
    assert missing.returncode == 2 and missing.stderr.startswith("ablate: error: no runs of sweep")


@pytest.mark.slow
def test_resume_after_sigkill_of_the_launcher(reference, tmp_path: Path) -> None:
    records = tmp_path / "records"
    launcher = start_ablate(
        "launch",
        SWEEP,
        *SMOKE,
        "--workers",
        "1",
        "--records",
        records,
        "--allow-dirty",
        log=tmp_path / "launch.log",
    )
    wait_for(lambda: (records / "critic_only").is_dir() and len(run_dirs(records)) == 2, "records")
    runs = by_value(records)  # one worker runs them in plan order: unified, then per_branch
    first, second = runs["unified"], runs["per_branch"]
    wait_for(lambda: started_training(second), "the second run to start training")
    kill(launcher.pid)
    launcher.wait()
    assert status(first)["state"] == "done"
    # The worker died with its launcher (no orphan trains on), leaving the run interrupted.
    wait_for(lambda: not lock_is_held(RunDir(second)), "the worker to die", timeout=10)
    shown = launch_json(ablate("status", SWEEP, "--records", records, "--json"))
    assert {r["run_id"]: r["state"] for r in shown["runs"] if r["run_id"] in run_dirs(records)} == {
        first.name: "done",
        second.name: "interrupted",
    }
    done_before = snapshot(first)

    resumed = launch_smoke(records, "--workers", "1", "--json")
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    summary = launch_json(resumed)
    assert [(r["run_id"], r["result"]) for r in summary["runs"]][1:] == [
        (first.name, "already_done"),
        (second.name, "done"),
    ]  # after the parent stage's row
    assert snapshot(first) == done_before  # byte-identical, not even rewritten
    assert status(second)["attempt"] == 2
    # Rerun from scratch ends bit-identical to the uninterrupted reference run.
    reference_runs = run_dirs(reference[0])
    for run in (first, second):
        assert_same_training(run, reference_runs[run.name])


@pytest.mark.slow
def test_sigkill_of_one_worker_fails_that_run_only_and_retry_reruns_it(
    reference, tmp_path: Path
) -> None:
    records = tmp_path / "records"
    launcher = start_ablate(
        "launch",
        SWEEP,
        *SMOKE,
        "--workers",
        "2",
        "--records",
        records,
        "--allow-dirty",
        "--json",
        log=tmp_path / "launch.log",
    )
    wait_for(lambda: (records / "critic_only").is_dir() and len(run_dirs(records)) == 2, "records")
    victim, other = by_value(records)["unified"], by_value(records)["per_branch"]
    wait_for(lambda: started_training(victim), "the victim to start training")
    kill(status(victim)["pid"])
    assert launcher.wait(timeout=300) == 1
    summary = read_json_log(tmp_path / "launch.log")
    results = {r["run_id"]: r for r in summary["runs"]}
    assert results[other.name]["state"] == "done"
    assert results[victim.name]["state"] == "failed"
    assert "killed by SIGKILL" in results[victim.name]["reason"]
    assert "killed by SIGKILL" in (victim / "traceback.txt").read_text()
    assert not (victim / "checkpoints" / "final.safetensors").exists()
    other_before = snapshot(other)

    # Without --retry-failed a failed run stays failed; with it, it reruns from scratch.
    plain = launch_smoke(records, "--json")
    assert plain.returncode == 1 and launch_json(plain)["ran"] == 0
    retried = launch_smoke(records, "--retry-failed", "--json")
    assert retried.returncode == 0, retried.stdout + retried.stderr
    results = {r["run_id"]: r["result"] for r in launch_json(retried)["runs"]}
    assert (results[victim.name], results[other.name]) == ("done", "already_done")
    assert status(victim)["attempt"] == 2 and status(victim)["reason"] is None
    assert not (victim / "traceback.txt").exists()
    assert snapshot(other) == other_before
    assert_same_training(victim, run_dirs(reference[0])[victim.name])


@pytest.mark.slow
def test_two_concurrent_launches_run_each_run_once(reference, tmp_path: Path) -> None:
    records = tmp_path / "records"
    args = (
        "launch",
        SWEEP,
        *SMOKE,
        "--workers",
        "2",
        "--records",
        records,
        "--allow-dirty",
        "--json",
    )
    a = start_ablate(*args, log=tmp_path / "a.log")
    b = start_ablate(*args, log=tmp_path / "b.log")
    assert a.wait(timeout=300) == 0 and b.wait(timeout=300) == 0
    summaries = [read_json_log(tmp_path / f"{n}.log") for n in ("a", "b")]
    trained = [
        r["run_id"] for s in summaries for r in s["runs"] if r["result"] in ("done", "failed")
    ]
    runs = run_dirs(records)
    parents = [t for t in trained if t.startswith("_parents/")]
    assert len(parents) == 1  # the parent stage too: trained by one launch, waited for by the other
    children = [t for t in trained if t not in parents]
    assert sorted(children) == sorted(runs)  # each run trained by exactly one of the two
    for run in runs.values():
        assert status(run)["state"] == "done" and status(run)["attempt"] == 1
        assert_same_training(run, run_dirs(reference[0])[run.name])


LR_SWEEP = """\
name: lr_blowup
base:
  robot: {name: humanoid}
vary:
  optimizer.learning_rate: [3.0e-4, 1.0e+30]
seeds: 1
budgets:
  smoke:
    budget.n_envs: 8
    budget.rollout_steps: 16
    budget.iterations: 3
    budget.checkpoint_every: 3
    ppo.minibatch_size: 64
    ppo.epochs: 2
default_budget: smoke
"""


@pytest.mark.slow
def test_a_failing_run_does_not_stop_the_others(tmp_path: Path) -> None:
    sweep = tmp_path / "lr_blowup.yaml"
    sweep.write_text(LR_SWEEP)
    records = tmp_path / "records"
    # On a terminal: the live table, not log lines.
    code, drawn = ablate_on_tty(
        "launch", sweep, "--records", records, "--allow-dirty", "--workers", "1"
    )
    assert code == 1, drawn
    fine, blown = by_value(records, "lr_blowup")["0.0003"], by_value(records, "lr_blowup")["1e_30"]
    assert status(fine)["state"] == "done"
    assert status(blown)["state"] == "failed"
    assert "iteration 0" in status(blown)["reason"]
    assert "Traceback" in (blown / "traceback.txt").read_text()
    assert "sweep lr_blowup" in drawn and "┏" in drawn and "1/2 done, 1 failed" in drawn
    assert f"ablate: {fine.name} done" not in drawn
    assert f"failed {blown.name}: {status(blown)['reason'].splitlines()[0][:40]}" in drawn
    assert "--retry-failed" in drawn


@pytest.mark.slow
def test_drift_from_the_lock_refuses_with_the_field_diff(tmp_path: Path) -> None:
    sweep = tmp_path / "lr_blowup.yaml"
    sweep.write_text(LR_SWEEP)
    locked = ablate("lock", sweep)
    assert locked.returncode == 0, locked.stderr
    sweep.write_text(
        LR_SWEEP.replace("robot: {name: humanoid}", "robot: {name: humanoid}\n  ppo: {gamma: 0.98}")
    )
    records = tmp_path / "records"
    result = ablate("launch", sweep, "--records", records, "--allow-dirty")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"ablate: error: {sweep}: drifted from its lock")
    assert "ppo.gamma: locked 0.99, current 0.98" in lines[0]
    assert not records.exists()  # refused before anything was written


def _git(*args: str, cwd: Path) -> None:
    subprocess.run(
        ["git", "-c", "user.email=t@example.com", "-c", "user.name=t", *args],
        cwd=cwd,
        check=True,
        capture_output=True,
    )


@pytest.mark.slow
def test_dirty_tree_refuses_unless_allowed_and_then_the_records_say_so(tmp_path: Path) -> None:
    # A throwaway checkout of the committed package: its cleanliness is the test's to set.
    checkout = tmp_path / "checkout"
    files = subprocess.run(
        ["git", "ls-files", "ablate", "sweeps", ".gitignore", "pyproject.toml"],
        cwd=REPO,
        check=True,
        capture_output=True,
        text=True,
    ).stdout.split()
    for name in files:
        target = checkout / name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes((REPO / name).read_bytes())
    # committed with the rest: the shipped sweep's looks fix its seeds, SMOKE gives --seeds
    sweep = fixed_design_sweep(checkout / "fixed").relative_to(checkout)
    _git("init", "-q", cwd=checkout)
    _git("add", ".", cwd=checkout)
    _git("commit", "-q", "-m", "snapshot", cwd=checkout)
    (checkout / "scratch.py").write_text("# an uncommitted file\n")
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    records = tmp_path / "records"
    args = ("launch", sweep, *SMOKE, "--records", records, "--workers", "1")

    refused = ablate(*args, cwd=checkout, env=env)
    assert refused.returncode == 2
    assert refused.stderr.startswith("ablate: error: the ablate checkout has uncommitted changes")
    assert "--allow-dirty" in refused.stderr and len(refused.stderr.strip().splitlines()) == 1
    assert not records.exists()

    # --allow-dirty launches, and every record says it came from a dirty tree.
    allowed = ablate(*args, "--allow-dirty", "--set", "budget.iterations=1", cwd=checkout, env=env)
    assert allowed.returncode == 0, allowed.stdout + allowed.stderr
    from ablate.spec.record import read_record

    runs = run_dirs(records)
    assert len(runs) == 2
    for run in runs.values():
        git = read_record(run).provenance.git
        assert git.dirty is True and git.diff_sha256 is not None


@pytest.mark.slow
def test_ray_backend_missing_says_how_to_install(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['ray'] = None\n"
        "from ablate.cli import main\n"
        "sys.argv = ['ablate'] + sys.argv[1:]\n"
        "main()"
    )
    records = tmp_path / "records"
    result = subprocess.run(
        [
            sys.executable,
            "-c",
            code,
            "launch",
            str(SWEEP),
            *SMOKE,
            "--backend",
            "ray",
            "--records",
            str(records),
            "--allow-dirty",
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stderr.strip() == (
        "ablate: error: --backend ray needs Ray, which is not installed: pip install 'ablate[ray]'"
    )
    assert not records.exists()
