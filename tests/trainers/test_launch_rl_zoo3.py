"""The shipped rl-zoo3 study (sweeps/examples/zoo_cartpole_lr.yaml) at its smoke budget:
planned, launched with ``python -m rl_zoo3.train``, audited from each run's own dump,
reported; one run trained twice to measure whether the zoo repeats bit for bit on the CPU."""

from __future__ import annotations

import importlib.util
import json
import zipfile
from pathlib import Path

import pytest

from tests.helpers import REPO, ablate

pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("launch_rl_zoo3")]

if importlib.util.find_spec("rl_zoo3") is None:
    pytest.skip("rl_zoo3 is not installed (pip install -e '.[rl_zoo3]')", allow_module_level=True)

EXAMPLE = REPO / "sweeps" / "examples" / "zoo_cartpole_lr.yaml"
NAME = "zoo_cartpole_lr"
WEIGHTS = ("policy.pth", "policy.optimizer.pth")


def _status(run_dir: Path) -> dict:
    return json.loads((run_dir / "foreign_status.json").read_text())


def _runs(records: Path) -> list[Path]:
    """The run directories, in run-id order (the baseline arm's seed 1 first)."""
    return sorted(d for d in (records / NAME).iterdir() if (d / "planned.json").is_file())


def _weights(run_dir: Path) -> dict[str, bytes]:
    (model,) = (run_dir / "out" / "ppo").glob("CartPole-v1_1/CartPole-v1.zip")
    with zipfile.ZipFile(model) as archive:
        return {n: archive.read(n) for n in WEIGHTS}


@pytest.fixture(scope="module")
def launched(tmp_path_factory: pytest.TempPathFactory) -> Path:
    records = tmp_path_factory.mktemp("zoo") / "rec"
    done = ablate("launch", EXAMPLE, "--budget", "smoke", "--seeds", "2", "--records", records,
                  "--workers", "2", "--json", timeout=900)  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"done"} and len(summary["trained"]) == 4
    return records


def test_the_example_smoke_sweep_launches_audits_and_reports(launched: Path) -> None:
    out = launched / NAME
    plan = json.loads((out / "plan.json").read_text())
    assert plan["resolved_before_run"] is False and plan["budget"] == "smoke"
    for run in plan["runs"]:
        record = json.loads((out / run["run_id"] / "record.json").read_text())
        # the record is completed from the zoo's own dump: the planned value and seed ran
        assert record["kind"] == "rl_zoo3"
        assert record["config"]["hyperparams"]["learning_rate"] == run["value"]
        assert record["config"]["hyperparams"]["n_timesteps"] == 512
        assert record["config"]["args"]["seed"] == run["seed"]
        assert _status(out / run["run_id"])["state"] == "done"
    report = ablate("report", NAME, "--records", launched, "--json")
    assert report.returncode == 0, report.stderr
    r = json.loads(report.stdout)
    assert r["registered"] == "before the runs" and r["kind"] == "rl_zoo3"
    assert r["varied"] == "hyperparams.learning_rate" and r["baseline"] == "0.0003"
    assert "bitwise" in r["launch"]["determinism"]
    assert len(r["verdicts"]) == 1 and "exploratory" in " ".join(r["design_lines"])


def test_the_same_record_and_seed_train_the_same_bytes_on_the_cpu(launched: Path) -> None:
    run_dir = _runs(launched)[0]
    first = _weights(run_dir)
    metric_before = json.loads((run_dir / "record.json").read_text())["config_hash"]
    # the run is planned again: the relaunch trains it (its only run) from scratch
    (run_dir / "foreign_status.json").write_text(json.dumps({"state": "planned", "attempt": 1}))
    done = ablate("launch", EXAMPLE, "--budget", "smoke", "--seeds", "2", "--records", launched,
                  "--json", timeout=900)  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert json.loads(done.stdout)["trained"] == [run_dir.name]
    assert _status(run_dir)["attempt"] == 2
    assert _weights(run_dir) == first
    assert json.loads((run_dir / "record.json").read_text())["config_hash"] == metric_before
    # and another seed trains other weights: the comparison could fail
    other = next(d for d in _runs(launched) if "-s2-" in d.name)
    assert _weights(other) != first


def test_an_edited_dump_is_refused_by_the_report(launched: Path) -> None:
    run_dir = _runs(launched)[0]
    source = Path(json.loads((run_dir / "record.json").read_text())["provenance"]["source"])
    config = source / "CartPole-v1" / "config.yml"
    original = config.read_text()
    assert "0.0003" in original
    try:
        config.write_text(original.replace("0.0003", "0.0004"))
        report = ablate("report", NAME, "--records", launched)
        assert report.returncode == 2, report.stdout + report.stderr
        assert "changed since" in report.stderr and len(report.stderr.strip().splitlines()) == 1
    finally:
        config.write_text(original)
    assert ablate("report", NAME, "--records", launched).returncode == 0


def test_a_trainer_exiting_0_without_its_metric_fails_the_run(tmp_path: Path) -> None:
    sweep = tmp_path / "nometric.yaml"
    sweep.write_text(
        EXAMPLE.read_text()
        .replace("name: zoo_cartpole_lr", "name: nometric")
        .replace('"rollout/ep_rew_mean:last"', '"eval/mean_reward:last"')
    )
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--seeds", "1", "--records", records,
                  "--workers", "2", "--json", timeout=900)  # fmt: skip
    assert done.returncode == 1, done.stdout + done.stderr
    summary = json.loads(done.stdout)
    assert set(summary["states"].values()) == {"failed"}
    for why in summary["reasons"].values():
        assert "exited 0 without metric eval/mean_reward:last" in why, why
    status = ablate("status", "nometric", "--records", records)
    assert status.returncode == 1 and "failed" in status.stdout
    report = ablate("report", "nometric", "--records", records)
    assert report.returncode == 1 and "refused" in report.stderr


def test_an_unknown_hyperparameter_is_refused_before_launch(tmp_path: Path) -> None:
    sweep = tmp_path / "bad.yaml"
    sweep.write_text(EXAMPLE.read_text().replace("learning_rate: [", "learning_rat: ["))
    records = tmp_path / "rec"
    done = ablate("launch", sweep, "--budget", "smoke", "--records", records)
    assert done.returncode == 2 and "learning_rat" in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and not records.exists()
