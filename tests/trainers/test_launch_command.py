"""``ablate plan / launch / status / report`` of a ``command`` sweep on a real tiny trainer.

The trainer is a plain script (TRAIN_SCRIPT): argparse flags, a seeded gradient descent on
a noisy quadratic, its resolved config written as ``config.json``, its metric as a
TensorBoard scalar (the tensorboard package's own event writer) and as ``eval.json``.
An environment variable makes it misbehave as a script can: ignore an override, drop a
field from its dump, dump a field that differs between the arms, or leave no dump.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from tests.helpers import ablate
from tests.trainers.helpers import assert_refused_before_anything

pytest.importorskip("tensorboard")  # the script logs with the tensorboard package

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("launch_command")]

FAULT_ENV = "TRAIN_SCRIPT_FAULT"

TRAIN_SCRIPT = f"""
import argparse
import json
import os
import random

p = argparse.ArgumentParser()
p.add_argument("--seed", type=int, required=True)
p.add_argument("--out", required=True)
p.add_argument("--steps", type=int, default=20)
p.add_argument("--noise", type=float, default=0.3)
p.add_argument("--optim.lr", dest="lr", type=float, default=0.1)
p.add_argument("--optim.momentum", dest="momentum", type=float, default=0.0)
args = p.parse_args()
fault = os.environ.get("{FAULT_ENV}", "")
lr = 0.1 if fault == "ignore_lr" else args.lr  # a script that reads its own default

from tensorboard.compat.proto import event_pb2, summary_pb2
from tensorboard.summary.writer.event_file_writer import EventFileWriter

os.makedirs(args.out, exist_ok=True)
rng = random.Random(args.seed)
writer = EventFileWriter(args.out)
x, velocity, reward = 3.0, 0.0, 0.0
for step in range(args.steps):
    grad = 2 * x + rng.gauss(0.0, args.noise)
    velocity = args.momentum * velocity - lr * grad
    x += velocity
    reward = -x * x
    value = summary_pb2.Summary.Value(tag="Train/mean_reward", simple_value=reward)
    writer.add_event(
        event_pb2.Event(wall_time=0.0, step=step, summary=summary_pb2.Summary(value=[value]))
    )
writer.close()
config = {{"seed": args.seed, "steps": args.steps, "noise": args.noise,
          "optim": {{"lr": lr, "momentum": args.momentum}}}}
if fault == "drop_lr":
    del config["optim"]["lr"]
if fault == "label":
    config["label"] = f"lr-{{lr}}"
if fault == "rng_key":  # a seed under another name, declared as such
    config["rng"] = {{"stream": config.pop("seed")}}
if fault != "no_dump":
    with open(os.path.join(args.out, "config.json"), "w") as f:
        json.dump(config, f)
with open(os.path.join(args.out, "eval.json"), "w") as f:
    json.dump({{"final": {{"reward": reward}}}}, f)
"""

SWEEP = """name: {name}
base:
  trainer:
    kind: command
    command: [python, train.py, --seed, "{{seed}}", "{{overrides}}", --out, "{{out_dir}}"]
    dump: config.json
    seed: seed
  overrides: {{steps: 20}}
budgets:
  smoke: {{steps: 6}}
vary:
  optim.lr: [0.1, 0.2]
seeds: {seeds}
analysis:
  metrics: ["Train/mean_reward:last"]
  json_metrics: ["eval.json:final.reward"]
"""


def _sweep(folder: Path, *, name: str = "cmd", seeds: int = 2) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "train.py").write_text(TRAIN_SCRIPT)
    path = folder / f"{name}.yaml"
    path.write_text(SWEEP.format(name=name, seeds=seeds))
    return path


def _env(fault: str = "") -> dict[str, str]:
    return {**{k: v for k, v in os.environ.items() if k != FAULT_ENV}, FAULT_ENV: fault}


def test_a_two_seed_sweep_plans_launches_audits_and_reports(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s")
    records = tmp_path / "rec"
    planned = ablate("plan", sweep, "--budget", "smoke", "--records", records, "--json")
    assert planned.returncode == 0, planned.stderr
    plan = json.loads(planned.stdout)
    assert plan["kind"] == "command" and plan["resolved_before_run"] is False
    assert len(plan["planned"]) == 4 and len({r["planned_hash"] for r in plan["planned"]}) == 4
    for run in plan["planned"]:
        # the template filled: {overrides} is one --key=value per override, the run's
        # place stays out of the command (it starts in its run directory)
        tail = run["command"][2:]
        assert tail == ["--seed", str(run["seed"]), "--steps=6", f"--optim.lr={run['value']}",
                        "--out", "out"]  # fmt: skip
        assert run["config"] is None and not (records / "cmd" / run["run_id"] / "out").exists()
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--workers", "2",
                  "--json", env=_env())  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"done"} and len(summary["trained"]) == 4
    for run_id in summary["states"]:
        run_dir = records / "cmd" / run_id
        assert json.loads((run_dir / "audit.json").read_text())["against_plan"] == []
        record = json.loads((run_dir / "record.json").read_text())
        assert record["kind"] == "plain" and record["seed_path"] == "seed"
        assert record["config"]["steps"] == 6
    status = ablate("status", "cmd", "--records", records)
    assert status.returncode == 0 and status.stdout.count(" done") == 4, status.stdout
    report = ablate("report", "cmd", "--records", records, "--json")
    assert report.returncode == 0, report.stderr
    r = json.loads(report.stdout)
    assert r["registered"] == "before the runs" and set(r["arms"]) == {"0.1", "0.2"}
    assert list(r["values"]) == ["Train/mean_reward:last", "eval.json:final.reward"]
    # the seeds draw differently: the metric could differ between runs of one arm
    rewards = [json.loads((records / "cmd" / rid / "out" / "eval.json").read_text())
               for rid in summary["states"]]  # fmt: skip
    assert len({json.dumps(x) for x in rewards}) == 4
    again = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--json",
                   env=_env())  # fmt: skip
    assert again.returncode == 0 and json.loads(again.stdout)["trained"] == [], again.stdout
    assert ablate("lock", records / "cmd").returncode == 0
    check = ablate("check", records / "cmd")
    assert check.returncode == 0, check.stdout + check.stderr


@pytest.mark.parametrize(
    ("fault", "state", "needle"),
    [
        ("ignore_lr", "drifted", "optim.lr: planned 0.2, dumped 0.1"),
        ("drop_lr", "drifted", "optim.lr: planned 0.1, dumped absent"),
        ("label", "drifted", "differs from its paired run"),
        ("no_dump", "failed", "exited 0 but left no command dump"),
    ],
)
def test_a_script_that_does_not_do_its_plan_is_caught_and_refused(
    tmp_path: Path, fault: str, state: str, needle: str
) -> None:
    sweep = _sweep(tmp_path / "s", seeds=1)
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--workers", "2",
                  "--json", env=_env(fault))  # fmt: skip
    assert done.returncode == 1, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert state in summary["states"].values(), summary
    assert any(needle in why for why in summary["reasons"].values()), summary["reasons"]
    report = ablate("report", "cmd", "--records", records)
    assert report.returncode == 1 and "refused" in report.stderr, report.stderr
    assert len(report.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda s: s.replace('"{out_dir}"]', '"{outdir}"]'), "{outdir}"),
        (lambda s: s.replace("    dump: config.json\n", ""), "base.trainer.dump"),
        (
            lambda s: s.replace(
                "dump: config.json\n", 'dump: x.json\n    override_format: "-{key}"\n'
            ),
            "override_format",
        ),
        (lambda s: s.replace('"{overrides}", ', ""), "{overrides}"),
        (lambda s: s.replace("    seed: seed\n", ""), "base.trainer.seed"),
    ],
)
def test_bad_command_input_is_one_line_exit_2_and_nothing_written(
    tmp_path: Path, edit, needle: str
) -> None:
    sweep = _sweep(tmp_path / "s")
    sweep.write_text(edit(sweep.read_text()))
    assert_refused_before_anything(sweep, tmp_path / "rec", needle, _env())


def test_two_argument_override_format(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s", seeds=1)
    sweep.write_text(
        sweep.read_text().replace(
            "    dump: config.json\n",
            '    dump: config.json\n    override_format: ["--{key}", "{value}"]\n',
        )
    )
    planned = ablate("plan", sweep, "--budget", "smoke", "--json")
    assert planned.returncode == 0, planned.stderr
    run = json.loads(planned.stdout)["planned"][0]
    assert run["command"][4:8] == ["--steps", "6", "--optim.lr", "0.1"]
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--json",
                  env=_env())  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_same_record_and_seed_repeat_bit_for_bit(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s", seeds=1)
    found = []
    for records in (tmp_path / "a", tmp_path / "b"):
        done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--json",
                      env=_env())  # fmt: skip
        assert done.returncode == 0, done.stdout + done.stderr
        found.append(
            {
                rid: (
                    json.loads((records / "cmd" / rid / "record.json").read_text())["config_hash"],
                    (records / "cmd" / rid / "out" / "eval.json").read_bytes(),
                )
                for rid in json.loads(done.stdout)["states"]
            }
        )
    assert found[0] == found[1]
    # and the two arms differ: the comparison could fail
    assert len({evals for _, evals in found[0].values()}) == 2


def test_a_seed_under_another_key_is_where_the_sweep_says(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s", seeds=2)
    sweep.write_text(sweep.read_text().replace("    seed: seed\n", "    seed: rng.stream\n"))
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--json",
                  env=_env("rng_key"))  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    for rid in json.loads(done.stdout)["states"]:
        record = json.loads((records / "cmd" / rid / "record.json").read_text())
        assert record["seed_path"] == "rng.stream" and "seed" not in record["config"]
    assert ablate("report", "cmd", "--records", records).returncode == 0
    # the drift gate re-reads each dump with its declared seed, not the plain adapter's guess
    assert ablate("lock", records / "cmd").returncode == 0
    check = ablate("check", records / "cmd")
    assert check.returncode == 0, check.stdout + check.stderr


def test_where_the_sweep_lies_is_not_in_its_run_ids(tmp_path: Path) -> None:
    """The script the command names is run by its absolute path, but that path is a location:
    the same sweep in two folders plans the same run ids."""

    def run_ids(folder: Path) -> list[str]:
        done = ablate("plan", _sweep(folder), "--budget", "smoke", "--json", env=_env())
        assert done.returncode == 0, done.stderr
        planned = json.loads(done.stdout)["planned"]
        assert all(str(folder) in " ".join(r["command"]) for r in planned)
        return [r["run_id"] for r in planned]

    assert run_ids(tmp_path / "a") == run_ids(tmp_path / "b" / "c")
