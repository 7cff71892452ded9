"""The cost before paying it: ``plan`` and ``launch`` print the estimated wall time, measured here."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ablate.io import RunDir
from ablate.run.estimate import (
    CONFIRM_ABOVE_S,
    _cache_key,
    cache_file,
    schedule_wall,
    shape_key,
)
from ablate.run.launch import LaunchOptions, prepare
from ablate.spec.sweep import load_sweep, plan_sweep
from tests.run.helpers import REPO, SWEEP, ablate, launch_json

ESTIMATE = "estimated wall time:"


def _seconds(line: str) -> float:
    """'estimated wall time: 9 s to ...' / '8.8 min' / '2.0 h' / '31.3 days' -> seconds."""
    value, unit = line.split(ESTIMATE, 1)[1].split()[:2]
    return float(value) * {"s": 1, "min": 60, "h": 3600, "days": 86400}[unit]


def test_schedule_is_a_list_schedule_over_the_workers() -> None:
    assert schedule_wall([], 2, 3.0) == 0.0
    # two slots: 10 | 10, then 5 goes to the first free -> 15, plus imports and overhead
    wall = schedule_wall([10.0, 10.0, 5.0], 2, 3.0)
    assert wall == pytest.approx(3.0 + 15.0 + 1.0)
    assert schedule_wall([10.0, 10.0, 5.0], 1, 3.0) == pytest.approx(3.0 + 25.0 + 1.0)


@pytest.mark.slow
def test_plan_and_launch_estimate_a_smoke_sweep_within_2x_of_its_measured_time(
    tmp_path: Path,
) -> None:
    env = {**os.environ, "ABLATE_CACHE_DIR": str(tmp_path / "cache")}  # a fresh calibration
    records = tmp_path / "records"
    smoke = ("--budget", "smoke", "--seeds", "3")
    plan = ablate("plan", SWEEP, *smoke, env=env)
    assert plan.returncode == 0, plan.stderr
    line = next(x for x in plan.stdout.splitlines() if x.startswith(ESTIMATE))
    assert "to train 7 runs (the parent stage first, alone)" in line, line
    assert "calibration" in line, line
    planned = _seconds(line)
    as_json = json.loads(ablate("plan", SWEEP, *smoke, "--json", env=env).stdout)
    assert as_json["estimate"]["todo"] == 7 and "cache" in as_json["estimate"]["sources"]

    started = time.monotonic()
    launched = ablate(
        "launch", SWEEP, *smoke, "--records", records, "--allow-dirty", "--json", env=env
    )
    measured = time.monotonic() - started
    assert launched.returncode == 0, launched.stderr
    assert launch_json(launched)["done"] == 7  # the parent stage and the six runs
    line = next(x for x in launched.stderr.splitlines() if x.startswith(ESTIMATE))
    estimated = _seconds(line)
    assert measured / 2 <= estimated <= 2 * measured, (planned, estimated, measured)
    assert measured / 2 <= planned <= 2 * measured, (planned, estimated, measured)

    # each done run says what it cost a core, beside its wall time: one training thread
    # (set_num_threads(1), one physics thread per worker)
    statuses = [RunDir(p.parent).read_status() for p in records.glob("*/*/status.json")]
    assert len(statuses) == 7
    for s in statuses:
        assert s is not None and s.train_cpu_s is not None and s.setup_cpu_s is not None
        assert s.train_s is not None and 0 < s.setup_cpu_s < s.train_cpu_s
        assert s.train_cpu_s <= 1.5 * s.train_s + 1.0

    # the done runs are history now: a relaunch has nothing to do, a plan of another seed
    # count estimates the new runs from them (no calibration)
    again = ablate("plan", SWEEP, "--budget", "smoke", "--seeds", "4", "--records", records)
    line = next(x for x in again.stdout.splitlines() if x.startswith(ESTIMATE))
    assert "to train 2 runs, 7 already done" in line and "earlier runs" in line, line


def test_launch_without_budget_uses_the_sweeps_default_budget(tmp_path: Path) -> None:
    seen = []

    class Seen(Exception):
        pass

    def stop(plan: object) -> None:
        seen.append(plan)
        raise Seen

    with pytest.raises(Seen):
        prepare(
            LaunchOptions(
                sweep=SWEEP, seeds=3, records=tmp_path, allow_dirty=True, before_start=stop
            )
        )
    (plan,) = seen
    assert load_sweep(SWEEP).default_budget == "quick"
    assert plan.budget == "quick" and len(plan.runs) == 6  # type: ignore[attr-defined]
    assert plan.runs[0].record.config.budget.iterations == 250  # type: ignore[attr-defined]
    assert not any(tmp_path.iterdir()), "nothing is written before the estimate is accepted"


def _slow_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """A cached throughput for the smoke shapes that makes a smoke sweep take hours."""
    monkeypatch.setenv("ABLATE_CACHE_DIR", str(tmp_path / "cache"))
    plan = plan_sweep(load_sweep(SWEEP), seeds=1, budget="smoke")
    entries = {
        _cache_key(shape_key(r.record.config.model_dump(mode="json"))): {
            "import_s": 1.0,
            "setup_s": 1.0,
            "s_per_env_step": 2 * CONFIRM_ABOVE_S / 384,  # 384 env steps a smoke run
            "measured_unix": time.time(),
        }
        for r in plan.runs
    }
    cache_file().parent.mkdir(parents=True, exist_ok=True)
    cache_file().write_text(json.dumps(entries))
    return dict(os.environ)


@pytest.mark.slow
def test_a_long_launch_asks_on_a_terminal_and_writes_nothing_when_declined(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import pty
    import select

    env = _slow_cache(tmp_path, monkeypatch)
    records = tmp_path / "records"
    master, slave = pty.openpty()
    process = subprocess.Popen(
        [sys.executable, "-m", "ablate", "launch", str(SWEEP), "--budget", "smoke"]
        + ["--seeds", "1", "--records", str(records), "--allow-dirty"],
        cwd=REPO,
        stdin=slave,
        stdout=slave,
        stderr=slave,
        env={**env, "COLUMNS": "120", "TERM": "xterm"},
    )
    os.close(slave)
    seen = b""
    deadline = time.monotonic() + 120
    answered = False
    while time.monotonic() < deadline:
        ready, _, _ = select.select([master], [], [], 0.1)
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            seen += data
            if not answered and b"launch it?" in seen:
                os.write(master, b"n\n")
                answered = True
        elif process.poll() is not None:
            break
    os.close(master)
    code = process.wait(timeout=10)
    text = seen.decode("utf-8", "replace")
    assert answered, text
    # the parent stage (same smoke shape, so the same slow cache entry) alone, then the two runs
    assert ESTIMATE in text and "12.0 h to train 3 runs (the parent stage first" in text, text
    assert code == 1 and "not launched; nothing was written" in text, text
    assert not (records / "critic_only").exists() or not any((records / "critic_only").iterdir())


@pytest.mark.slow
def test_a_long_launch_off_a_terminal_goes_on_and_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    env = _slow_cache(tmp_path, monkeypatch)
    records = tmp_path / "records"
    args = ("launch", SWEEP, "--budget", "smoke", "--seeds", "1", "--records", records)
    result = ablate(*args, "--allow-dirty", "--json", env=env)
    assert result.returncode == 0, result.stderr
    assert "not a terminal, so not asking: launching" in result.stderr
    assert launch_json(result)["done"] == 3  # the parent stage and the two runs
    quiet = ablate(*args, "--allow-dirty", "--yes", env=env)
    assert "not asking" not in quiet.stderr and "0 s (all 3 runs done)" in quiet.stdout


@pytest.mark.slow
def test_a_failed_calibration_leaves_the_estimate_unknown_not_the_plan_refused(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from ablate.run.estimate import estimate

    monkeypatch.setenv("ABLATE_CACHE_DIR", str(tmp_path / "cache"))
    config = plan_sweep(load_sweep(SWEEP), seeds=1, budget="smoke").runs[0].record.config
    broken = config.model_dump(mode="json")
    broken["budget"]["n_envs"] = "many"  # the calibration process cannot build this
    result = estimate([broken], total=1, records=tmp_path, workers=2)
    assert result.wall_s is None and not result.needs_confirmation
    assert result.text().startswith("estimated wall time: unknown (calibration failed: ")


def test_a_parent_stage_still_to_do_runs_first_and_alone(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from ablate.run.estimate import cores, plan_estimate

    monkeypatch.setenv("ABLATE_CACHE_DIR", str(tmp_path / "cache"))
    plan = plan_sweep(load_sweep(SWEEP), seeds=3, budget="smoke")
    children = [r.record.config.model_dump(mode="json") for r in plan.runs]
    parent = plan.parent.record.config.model_dump(mode="json")
    rate = {"import_s": 2.0, "setup_s": 1.0, "s_per_env_step": 0.01}
    cache_file().parent.mkdir(parents=True, exist_ok=True)
    cache_file().write_text(
        json.dumps(
            {
                _cache_key(shape_key(c)): {**rate, "measured_unix": time.time()}
                for c in [parent, *children]
            }
        )
    )
    records = tmp_path / "records"

    def seconds(configs: list[dict], slots: int) -> list[float]:
        contention = max(1.0, slots / cores())
        return [1.0 + c["derived"]["total_env_steps"] * 0.01 * contention for c in configs]

    staged = plan_estimate(plan, records, workers=2)
    # the parent alone (one slot, the workers' imports), then the six children two at a time
    expected = schedule_wall(seconds([parent], 1), 2, 2.0) + schedule_wall(
        seconds(children, 2), 2, 0.0
    )
    assert staged.todo == 7 and staged.total == 7 and staged.first == 1
    assert staged.wall_s == pytest.approx(expected)
    assert "to train 7 runs (the parent stage first, alone)" in staged.text()

    # a done parent costs nothing: only the children are scheduled
    parent_dir = plan.parent.run_dir(records).path
    parent_dir.mkdir(parents=True)
    (parent_dir / "status.json").write_text(json.dumps({"state": "done"}))
    after = plan_estimate(plan, records, workers=2)
    assert after.todo == 6 and after.total == 7 and after.first == 0
    assert after.wall_s == pytest.approx(schedule_wall(seconds(children, 2), 2, 2.0))
    assert "6 runs, 1 already done" in after.text()


def test_history_reads_a_runs_cpu_time_not_the_wall_time_other_work_stretched(
    tmp_path: Path,
) -> None:
    from ablate.run.estimate import from_history

    plan = plan_sweep(load_sweep(SWEEP), seeds=1, budget="smoke")
    config = plan.runs[0].record.config.model_dump(mode="json")
    steps = config["derived"]["total_env_steps"]
    key = shape_key(config)

    def done_run(name: str, **status: float) -> None:
        run = tmp_path / "records" / "hand" / name
        run.mkdir(parents=True)
        (run / "record.json").write_text(json.dumps({"config": config}))
        (run / "status.json").write_text(json.dumps({"state": "done", **status}))

    # trained beside a test suite: 5x its CPU time in wall time
    done_run("contended", setup_s=5.0, train_s=505.0, setup_cpu_s=1.0, train_cpu_s=101.0)
    found = from_history(tmp_path / "records", {key})[key]
    assert found.source == "history" and found.runs == 1
    assert found.setup_s == pytest.approx(1.0)
    assert found.s_per_env_step == pytest.approx(100.0 / steps)

    # a run from before CPU time was recorded still counts, by its wall time
    done_run("older", setup_s=2.0, train_s=302.0)
    done_run("idle", setup_s=1.0, train_s=101.0, setup_cpu_s=1.0, train_cpu_s=101.0)
    found = from_history(tmp_path / "records", {key})[key]
    assert found.runs == 3
    assert found.s_per_env_step == pytest.approx(100.0 / steps)  # median of 100, 100, 300
