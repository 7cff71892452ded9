"""``ablate plan / launch / status / report`` of a foreign sweep on a real Hydra app.

The app is the tests' Hydra app (foreign_runs.HYDRA_APP) with one default read from an
environment variable, as a script's code may do: set between plan and launch, it moves a
field nobody varied, and the audit of each run's own dump must catch it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from tests.helpers import ablate
from tests.trainers.foreign_runs import HYDRA_APP
from tests.trainers.helpers import assert_refused_before_anything, sigkill_launch_when

pytest.importorskip("hydra")  # the Hydra app runs with the `hydra` extra

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("launch_hydra")]

NOISE_ENV = "TRAIN_APP_NOISE"
APP = "import os\n" + HYDRA_APP.replace(
    "noise: float = 0.3", f'noise: float = float(os.environ.get("{NOISE_ENV}", "0.3"))'
)
assert APP != "import os\n" + HYDRA_APP


def _sweep(folder: Path, *, name: str = "hy", seeds: int = 2, vary: str = "optim.lr") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "train_app.py").write_text(APP)
    path = folder / f"{name}.yaml"
    path.write_text(
        f"""name: {name}
base:
  trainer: {{kind: hydra, command: [python, train_app.py], seed: seed}}
  overrides: {{steps: 20}}
budgets:
  smoke: {{steps: 6}}
vary:
  {vary}: [0.1, 0.2]
seeds: {seeds}
analysis:
  metrics: ["Train/mean_reward:last"]
  json_metrics: ["eval.json:final.reward"]
"""
    )
    return path


def _env() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k != NOISE_ENV}


def _states(records: Path, name: str) -> dict[str, dict]:
    out = records / name
    return {
        d.name: json.loads((d / "foreign_status.json").read_text())
        for d in sorted(out.iterdir())
        if (d / "planned.json").is_file()
    }


def test_plan_hashes_each_runs_composed_config_before_any_run(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s")
    records = tmp_path / "rec"
    done = ablate("plan", sweep, "--budget", "smoke", "--records", records, "--json")
    assert done.returncode == 0, done.stderr
    plan = json.loads(done.stdout)
    assert len(plan["planned"]) == 4 and plan["resolved_before_run"] is True
    for run in plan["planned"]:
        # the complete config, defaults included, asked of the app itself (--cfg job)
        assert run["config"]["noise"] == 0.3 and run["config"]["steps"] == 6
        assert run["config"]["optim"] == {"lr": run["value"], "momentum": 0.0}
        assert run["config"]["seed"] == run["seed"]
        run_dir = records / "hy" / run["run_id"]
        assert (run_dir / "planned.json").is_file() and not (run_dir / "out").exists()
    assert len({r["planned_hash"] for r in plan["planned"]}) == 4
    # a default changed in the app changes the planned hash before anything ran
    again = ablate("plan", sweep, "--budget", "smoke", "--json", env={NOISE_ENV: "0.5"})
    moved = json.loads(again.stdout)["planned"]
    assert [r["planned_hash"] for r in moved] != [r["planned_hash"] for r in plan["planned"]]
    # and the plan on disk is another one: refused, one line
    clash = ablate("plan", sweep, "--budget", "smoke", "--records", records, env={NOISE_ENV: "0.5"})
    assert clash.returncode == 2 and len(clash.stderr.strip().splitlines()) == 1, clash.stderr


def test_a_two_seed_sweep_launches_audits_reports_and_relaunch_reuses_it(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s")
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--workers", "2",
                  "--json", env=_env())  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"done"} and len(summary["trained"]) == 4
    for run_id, st in _states(records, "hy").items():
        audit = json.loads((records / "hy" / run_id / "audit.json").read_text())
        assert audit["against_plan"] == [] and st["attempt"] == 1
    status = ablate("status", "hy", "--records", records)
    assert status.returncode == 0 and status.stdout.count(" done") == 4, status.stdout
    report = ablate("report", "hy", "--records", records, "--json")
    assert report.returncode == 0, report.stderr
    r = json.loads(report.stdout)
    assert r["registered"] == "before the runs" and not r["imported"]
    assert "pre-registered" in r["registered_line"] and "before" in r["registered_line"]
    assert set(r["arms"]) == {"0.1", "0.2"} and len(r["verdicts"]) == 2
    # a relaunch trains nothing: every run is done
    again = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--json",
                   env=_env())  # fmt: skip
    assert again.returncode == 0 and json.loads(again.stdout)["trained"] == [], again.stdout
    assert all(st["attempt"] == 1 for st in _states(records, "hy").values())
    # another sweep sharing two runs' complete configs (lr 0.1) copies them instead
    other = _sweep(tmp_path / "s2", name="hy2")
    other.write_text(other.read_text().replace("[0.1, 0.2]", "[0.1, 0.3]"))
    shared = ablate("launch", other, "--budget", "smoke", "--records", records, "--json",
                    env=_env())  # fmt: skip
    assert shared.returncode == 0, shared.stdout + shared.stderr
    s2 = json.loads(shared.stdout)
    assert len(s2["reused"]) == 2 and len(s2["trained"]) == 2, s2
    assert all("-0.1-" in rid for rid in s2["reused"])
    assert all("-0.3-" in rid for rid in s2["trained"])
    assert ablate("report", "hy2", "--records", records).returncode == 0
    # the drift gate works on the launched study as on an imported one
    lock = ablate("lock", records / "hy")
    assert lock.returncode == 0, lock.stderr
    check = ablate("check", records / "hy")
    assert check.returncode == 0, check.stdout + check.stderr


def test_an_environment_variable_that_moves_a_default_drifts_the_runs(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s")
    records = tmp_path / "rec"
    assert (
        ablate("plan", sweep, "--budget", "smoke", "--records", records, env=_env()).returncode == 0
    )
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--workers", "2",
                  env={NOISE_ENV: "0.5"})  # fmt: skip
    # the launch plans again (under the leaked variable) and finds its plan moved: refused
    assert done.returncode == 2 and "another plan" in done.stderr, done.stderr
    # launched with the plan's environment but the app reading another value at run time
    records2 = tmp_path / "rec2"
    assert (
        ablate("plan", sweep, "--budget", "smoke", "--records", records2, env=_env()).returncode
        == 0
    )
    from ablate.trainers.sweep.launch import launch_foreign

    os.environ[NOISE_ENV] = "0.5"
    try:
        summary = launch_foreign(sweep, seeds=None, budget="smoke", records=records2, workers=2,
                                 echo=lambda _s: None, replan=False)  # fmt: skip
    finally:
        del os.environ[NOISE_ENV]
    assert set(summary.states.values()) == {"drifted"}, summary.states
    for why in summary.reasons.values():
        assert "noise: planned 0.3, dumped 0.5" in why, why
    status = ablate("status", "hy", "--records", records2)
    assert status.returncode == 1 and "drifted" in status.stdout
    report = ablate("report", "hy", "--records", records2)
    assert report.returncode == 1 and "refused" in report.stderr, report.stderr
    assert len(report.stderr.strip().splitlines()) == 1 and "noise" in report.stderr


EVAL_SCRIPT = """
import json, sys
out, seed = sys.argv[1], int(sys.argv[2])
reward = json.load(open(f"{out}/eval.json"))["final"]["reward"]
if seed == 99:
    sys.exit(3)
json.dump({"greedy": {"reward": reward, "seed": seed}}, open(f"{out}/greedy.json", "w"))
"""


def test_an_evaluation_command_runs_after_training_and_gives_a_metric(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s", seeds=1)
    (tmp_path / "s" / "greedy_eval.py").write_text(EVAL_SCRIPT)
    text = sweep.read_text().replace(
        '  json_metrics: ["eval.json:final.reward"]',
        '  json_metrics: ["greedy.json:greedy.reward"]\n'
        'evaluation:\n  command: [python, greedy_eval.py, "{out_dir}", "{seed}"]',
    )
    sweep.write_text(text)
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--json", env=_env())
    assert done.returncode == 0, done.stdout + done.stderr
    for run_id in json.loads(done.stdout)["states"]:
        greedy = json.loads((records / "hy" / run_id / "out" / "greedy.json").read_text())
        assert greedy["greedy"]["seed"] == 1
    report = json.loads(ablate("report", "hy", "--records", records, "--json").stdout)
    assert list(report["values"]) == ["Train/mean_reward:last", "greedy.json:greedy.reward"]
    # an evaluation that fails fails its run, with the reason
    bad = tmp_path / "s" / "bad.yaml"
    bad.write_text(text.replace("seeds: 1", "seeds: [99]").replace("name: hy", "name: bad"))
    failed = ablate("launch", bad, "--budget", "smoke", "--records", records, "--json", env=_env())
    assert failed.returncode == 1, failed.stdout + failed.stderr
    reasons = json.loads(failed.stdout)["reasons"]
    assert len(reasons) == 2 and all("evaluation exited 3" in r for r in reasons.values())


def test_sigkill_of_the_launcher_mid_sweep_loses_no_run(tmp_path: Path) -> None:
    sweep = _sweep(tmp_path / "s", seeds=3)
    records = tmp_path / "rec"

    def one_done_one_running() -> bool:
        if not (records / "hy").is_dir():
            return False
        states = [s["state"] for s in _states(records, "hy").values()]
        return "done" in states and "running" in states

    args = ["launch", str(sweep), "--budget", "smoke", "--records", str(records), "--workers", "1"]
    sigkill_launch_when(args, _env(), one_done_one_running)
    before = _states(records, "hy")
    finished = {rid for rid, s in before.items() if s["state"] == "done"}
    assert finished and len(finished) < 6, before
    again = ablate("launch", sweep, "--budget", "smoke", "--records", records, "--json",
                   env=_env())  # fmt: skip
    assert again.returncode == 0, again.stdout + again.stderr
    after = _states(records, "hy")
    assert all(s["state"] == "done" for s in after.values()), after
    # nothing done was trained again; the killed run started from scratch
    assert set(json.loads(again.stdout)["trained"]).isdisjoint(finished)
    assert all(after[rid]["attempt"] == 1 for rid in finished)
    assert ablate("report", "hy", "--records", records).returncode == 0


@pytest.mark.parametrize(
    ("edit", "needle"),
    [
        (lambda s: s.replace("optim.lr: [0.1, 0.2]", "optim.lrr: [0.1, 0.2]"), "optim.lrr"),
        (lambda s: s.replace("seeds: 2", "seeds: 0"), "seeds"),
        (lambda s: s.replace("kind: hydra", "kind: hydro"), "kind"),
        (lambda s: s.replace("optim.lr: [0.1, 0.2]", "optim.lr: [0.1]"), "two values"),
        (lambda s: s.replace("Train/mean_reward:last", "Train/mean_reward:median"), "metrics"),
    ],
)
def test_bad_sweep_input_is_one_line_exit_2_and_nothing_written(
    tmp_path: Path, edit, needle: str
) -> None:
    sweep = _sweep(tmp_path / "s")
    sweep.write_text(edit(sweep.read_text()))
    assert_refused_before_anything(sweep, tmp_path / "rec", needle, _env())
