"""The CLI as a new user meets it: flags, allowed values in help, plan order, plain output."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path
from typing import Any

import pytest
import typer
import yaml

from ablate.cli import app
from ablate.io import RunDir
from ablate.run.progress import PlainLog, runs_in, sweep_progress
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.run.helpers import SMOKE, SWEEP, ablate, launch_json, run_dirs


def _commands() -> dict[str, Any]:
    """Every leaf command (typer's own click objects): 'plan', 'bench env', ..."""
    root: Any = typer.main.get_command(app)
    out: dict[str, Any] = {}
    for name, cmd in root.commands.items():
        if hasattr(cmd, "commands"):
            out.update({f"{name} {sub}": c for sub, c in cmd.commands.items()})
        else:
            out[name] = cmd
    return out


@pytest.mark.slow
def test_flags_are_flags_and_every_option_says_what_it_takes() -> None:
    commands = _commands()
    assert {"plan", "launch", "status", "eval", "report", "bench train"} <= set(commands)
    for name in commands:
        text = ablate(*name.split(), "--help").stdout
        assert "<bool>" not in text, f"ablate {name} --help shows a flag as taking a value"
        assert "<list[" not in text.replace("<list[Path]>", ""), f"ablate {name}: bare list type"
        assert "--help" in text, name
        for line in text.splitlines():
            # an option row: a bare <str> says nothing about what is allowed
            if line.lstrip("│ ").startswith("--"):
                assert "<str>" not in line, f"ablate {name}: {line.strip()}"
    for name in ("plan", "launch"):
        text = ablate(name, "--help").stdout
        assert "smoke, quick" in text and "default_budget" in text
    # a flag takes no value: `--json` alone works, `--json true` is an extra argument
    plan = ablate("plan", SWEEP, *SMOKE, "--json", "--no-estimate")
    assert plan.returncode == 0 and json.loads(plan.stdout)["budget"] == "smoke"
    wrong = ablate("plan", SWEEP, *SMOKE, "--json", "true", "--no-estimate")
    assert wrong.returncode == 2 and "true" in wrong.stderr


def _unstaged(tmp_path: Path) -> Path:
    """critic_only without its parent stage: these tests are about the CLI, not stages
    (a child waits for its parent, shown ``waiting``, not ``planned``)."""
    data = yaml.safe_load(SWEEP.read_text())
    data.pop("parent", None)
    path = tmp_path / "sweeps" / "critic_only.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.slow
def test_status_lists_runs_in_plan_order(tmp_path: Path) -> None:
    sweep = _unstaged(tmp_path)
    plan = plan_sweep(load_sweep(sweep), seeds=2, budget="smoke")
    materialize(plan, tmp_path)
    expected = [r.run_id for r in plan.runs]
    assert expected != sorted(expected), "the check needs an order other than the names'"
    # the parent stage leads (its children wait on it), then the arms in plan order
    stages = [plan.parent.rel_dir] if plan.parent is not None else []
    for target in (str(sweep), "critic_only"):
        result = ablate("status", target, "--records", tmp_path, "--json")
        shown = launch_json(result)
        assert [r["run_id"] for r in shown["runs"]] == stages + expected, target
        assert result.returncode == 3, result.stderr  # planned runs: under way, none needs a user
    table = ablate("status", sweep, "--records", tmp_path).stdout
    assert [table.index(run_id) for run_id in expected] == sorted(
        table.index(run_id) for run_id in expected
    )
    values = load_sweep(sweep).values
    assert [r.path.name for r in runs_in(tmp_path, "critic_only", values)] == expected


def test_plain_output_prints_each_state_change_once_and_running_for_short_runs(
    tmp_path: Path,
) -> None:
    plan = plan_sweep(load_sweep(_unstaged(tmp_path)), seeds=1, budget="smoke")
    runs = [RunDir(p) for p in materialize(plan, tmp_path)]
    out = io.StringIO()
    log = PlainLog(out)
    log.update(sweep_progress("critic_only", runs))
    log.update(sweep_progress("critic_only", runs))
    lines = out.getvalue().splitlines()
    assert lines == ["ablate: sweep critic_only: 0/2 done, ETA ?"], lines
    # both runs went planned -> failed between two looks (a done run needs real artifacts:
    # the launch test below has those)
    runs[0].write_status("failed", reason="boom")
    runs[1].write_status("failed", reason="bang")
    log.update(sweep_progress("critic_only", runs))
    log.update(sweep_progress("critic_only", runs))
    lines = out.getvalue().splitlines()[1:]
    first, second = (r.path.name for r in runs)
    assert lines == [
        f"ablate: {first} running",
        f"ablate: {first} failed iteration 0/3: boom",
        f"ablate: {second} running",
        f"ablate: {second} failed iteration 0/3: bang",
    ], lines


@pytest.mark.slow
def test_a_real_launch_logs_running_and_done_per_run_and_no_planned_lines(reference) -> None:
    records, first = reference
    for run_id in run_dirs(records):
        assert first.stdout.count(f"ablate: {run_id} running") >= 1, first.stdout
        assert first.stdout.count(f"ablate: {run_id} done") == 1, first.stdout
    assert " planned" not in first.stdout, first.stdout


@pytest.mark.slow
def test_a_finished_sweep_relaunches_without_its_robot_model(tmp_path: Path) -> None:
    """Nothing to do needs no model: the MJCF the runs were trained on is gone, yet a
    relaunch of the finished sweep says all done, without resolving a single run."""
    import gymnasium

    model = tmp_path / "model" / "humanoid.xml"
    model.parent.mkdir()
    shutil.copy(Path(gymnasium.__file__).parent / "envs/mujoco/assets/humanoid.xml", model)
    records = tmp_path / "records"
    sets = ("--set", f"robot.mjcf={model}", "--set", "budget.iterations=1")
    sweep = _unstaged(tmp_path)
    args = ("launch", sweep, *SMOKE, *sets, "--records", records, "--allow-dirty", "--json")
    first = ablate(*args)
    assert first.returncode == 0, first.stderr
    assert launch_json(first)["done"] == 2
    model.unlink()
    again = ablate(*args)
    assert again.returncode == 0, again.stderr
    summary = launch_json(again)
    assert (summary["total"], summary["done"], summary["ran"]) == (2, 2, 0)
    # something left to do needs the model, and says so
    more = ablate(*args, "--seeds", "2")  # the last --seeds counts
    assert more.returncode == 2 and "does not exist" in more.stderr, more.stderr
    # another budget is not "done" either
    other = ablate(*args, "--set", "ppo.epochs=3")
    assert other.returncode == 2 and "robot.mjcf" in other.stderr, other.stderr
