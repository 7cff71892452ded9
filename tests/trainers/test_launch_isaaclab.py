"""Foreign sweeps of kind ``isaaclab``, tested by format: Isaac Lab cannot run here.

The command a planned run gets is Isaac Lab's rsl_rl train script's own (its argparse flags,
Hydra overrides after them, ``--experiment_name`` placing the run in ``out/``). Launch, audit
and report run on a stand-in for that script (isaaclab_train_standin.py, in mjlab's venv):
it parses the command as the script does, places the run as the script does and dumps
mjlab's real Cartpole config the way Isaac Lab dumps (write_isaaclab_layout.py).
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import pytest

from ablate.trainers.sweep.audit import added_by_override
from ablate.trainers.sweep.commands import ISAACLAB_EXPERIMENT, dump_dir
from ablate.trainers.sweep.plan import plan_foreign
from tests.helpers import ablate
from tests.trainers.conftest import MJLAB_TASK, mjlab_train_command

pytestmark = pytest.mark.xdist_group("launch_isaaclab")

HERE = Path(__file__).parent
EXAMPLE = HERE.parents[1] / "sweeps" / "examples" / "isaaclab_g1_velocity.yaml"
TRAIN = "scripts/reinforcement_learning/rsl_rl/train.py"

SWEEP = """name: {name}
base:
  trainer:
    kind: isaaclab
    command: [{python}, isaaclab_train_standin.py]
    task: {task}
    args: [--logger, tensorboard]
  overrides: {{}}
vary:
  env.rewards.smooth_reward.weight: [1.0, 2.0]
seeds: 2
audit:
  ignore: [provenance]
analysis:
  metrics: ["Train/mean_reward:last"]
"""


def _isaaclab_checkout(folder: Path) -> Path:
    """The example sweep in the root of a stand-in Isaac Lab checkout (its launcher and its
    train script as empty files: the plan runs neither)."""
    (folder / TRAIN).parent.mkdir(parents=True)
    (folder / TRAIN).write_text("")
    (folder / "isaaclab.sh").write_text("#!/bin/sh\nexit 1\n")
    (folder / "isaaclab.sh").chmod(0o755)
    sweep = folder / EXAMPLE.name
    shutil.copy(EXAMPLE, sweep)
    return sweep


def test_a_planned_run_gets_isaaclabs_train_command(tmp_path: Path) -> None:
    sweep = _isaaclab_checkout(tmp_path / "IsaacLab")
    plan = plan_foreign(sweep, seeds=None, budget="smoke")
    assert plan.content["kind"] == "isaaclab" and plan.content["resolved_before_run"] is False
    assert len(plan.runs) == 10 and len({r.planned_hash for r in plan.runs}) == 10
    root = sweep.resolve().parent
    for run in plan.runs:
        assert list(run.command) == [
            str(root / "isaaclab.sh"), "-p", str(root / TRAIN),
            "--task", "Isaac-Velocity-Flat-G1-v0", "--headless", "--logger", "tensorboard",
            "env.scene.num_envs=2", "agent.max_iterations=1",
            f"agent.algorithm.entropy_coef={json.dumps(run.value)}",
            "--seed", str(run.seed), "--experiment_name", "../../out/rsl_rl",
        ]  # fmt: skip
    # the train script's log root, joined under logs/rsl_rl of the run directory, is out/
    run_dir = tmp_path / "run"
    log_root = os.path.abspath(os.path.join(run_dir, "logs", "rsl_rl", ISAACLAB_EXPERIMENT))
    assert Path(log_root) == run_dir / "out" / "rsl_rl"


def test_isaaclabs_added_attribute_warning_names_the_planned_override(tmp_path: Path) -> None:
    run = plan_foreign(_isaaclab_checkout(tmp_path / "IsaacLab"), seeds=None, budget=None).runs[0]
    warned = (
        "hydra.py:1: UserWarning: Override 'algorithm.entropy_coef': RslRlPpoAlgorithmCfg has "
        "no field 'entropy_coef'; it is added as a new attribute.\n"
    )
    assert added_by_override(run, "[INFO] Logging experiment\n") == []
    assert added_by_override(run, warned * 2) == [
        "agent.algorithm.entropy_coef: no such field; Isaac Lab added it as a new attribute "
        "(a misspelled override?), the field meant keeps its default"
    ]


@pytest.mark.slow
def test_the_isaaclab_example_refuses_a_missing_launcher_in_one_line(tmp_path: Path) -> None:
    done = ablate("plan", EXAMPLE, "--budget", "smoke")
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "base.trainer.command" in done.stderr and "isaaclab.sh" in done.stderr


@pytest.mark.slow
def test_the_isaaclab_example_plans_in_an_isaaclab_checkout(tmp_path: Path) -> None:
    sweep = _isaaclab_checkout(tmp_path / "IsaacLab")
    done = ablate("plan", sweep, "--budget", "smoke", "--json")
    assert done.returncode == 0, done.stderr
    plan = json.loads(done.stdout)
    assert plan["kind"] == "isaaclab" and len(plan["planned"]) == 10
    assert {r["value"] for r in plan["planned"]} == {0.008, 0.004}
    assert sorted({r["seed"] for r in plan["planned"]}) == [1, 2, 3, 4, 5]


@pytest.mark.slow
def test_isaaclab_needs_a_task(tmp_path: Path) -> None:
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        SWEEP.format(name="il", python="python", task="T").replace("    task: T\n", "")
    )
    done = ablate("plan", sweep)
    assert done.returncode == 2 and "base.trainer.task: isaaclab needs task" in done.stderr


def _standin_sweep(folder: Path, text: str = SWEEP) -> Path:
    train = mjlab_train_command()
    if train is None:
        pytest.skip("mjlab is not installed (scripts/bootstrap.sh makes .venv-mjlab)")
    folder.mkdir()
    for name in ("isaaclab_train_standin.py", "write_isaaclab_layout.py"):
        shutil.copy(HERE / name, folder / name)
    sweep = folder / "il.yaml"
    sweep.write_text(text.format(name="il", python=train.parent / "python", task=MJLAB_TASK))
    return sweep


@pytest.mark.slow
def test_an_isaaclab_sweep_launches_audits_and_reports_on_isaaclabs_layout(
    tmp_path: Path,
) -> None:
    sweep = _standin_sweep(tmp_path / "s")
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--records", records, "--workers", "2", "--json")
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"done"} and len(summary["states"]) == 4
    plan = plan_foreign(sweep, seeds=None, budget=None)
    for run_id in summary["states"]:
        run_dir = records / "il" / run_id
        # Isaac Lab's layout: out/rsl_rl/<timestamp>/params/{env,agent}.{yaml,pkl}
        found = dump_dir(plan.sweep, run_dir)
        assert found is not None and found.parent == run_dir / "out" / "rsl_rl"
        assert {p.name for p in (found / "params").iterdir()} == {
            "env.yaml", "agent.yaml", "env.pkl", "agent.pkl"
        }  # fmt: skip
        audit = json.loads((run_dir / "audit.json").read_text())
        assert audit["against_plan"] == [], audit
        record = json.loads((run_dir / "record.json").read_text())
        assert record["kind"] == "isaaclab"
        planned = next(r for r in plan.runs if r.run_id == run_id)
        assert record["config"]["env"]["rewards"]["smooth_reward"]["weight"] == planned.value
        assert record["config"]["agent"]["seed"] == planned.seed
    report = ablate("report", "il", "--records", records, "--json")
    assert report.returncode == 0, report.stdout + report.stderr
    r = json.loads(report.stdout)
    assert set(r["arms"]) == {"1.0", "2.0"}
    assert r["launch"]["determinism"].startswith("not measured")


@pytest.mark.slow
def test_a_misspelled_isaaclab_override_drifts_its_runs(tmp_path: Path) -> None:
    # Isaac Lab adds agent.algorithm.entropy_coeff beside entropy_coef (which keeps 0.01):
    # both arms dump it with the planned value, so only the run's log tells
    text = SWEEP.replace(
        "  env.rewards.smooth_reward.weight: [1.0, 2.0]",
        "  agent.algorithm.entropy_coeff: [0.01, 0.02]",
    ).replace("seeds: 2", "seeds: 1")
    sweep = _standin_sweep(tmp_path / "s", text)
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--records", records, "--workers", "2", "--json")
    assert done.returncode != 0
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"drifted"}, summary
    for run_id in summary["states"]:
        run_dir = records / "il" / run_id
        record = json.loads((run_dir / "record.json").read_text())
        algorithm = record["config"]["agent"]["algorithm"]
        assert algorithm["entropy_coef"] == 0.01 and "entropy_coeff" in algorithm
        audit = json.loads((run_dir / "audit.json").read_text())
        assert audit["against_plan"] == [
            "agent.algorithm.entropy_coeff: no such field; Isaac Lab added it as a new "
            "attribute (a misspelled override?), the field meant keeps its default"
        ]
