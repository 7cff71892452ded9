"""The spec commands as a user runs them: exit codes, one-line errors, nothing written."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from tests import helpers
from tests.helpers import FIXED_CRITIC_ONLY, REPO, g1_mjcf_path
from tests.spec.helpers import SMALL_SWEEP, write


def ablate(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    return helpers.ablate(*args, cwd=cwd, env={"ABLATE_G1_MJCF": str(g1_mjcf_path())}, timeout=120)


@pytest.mark.slow
def test_plan_text_json_and_records(tmp_path: Path) -> None:
    sweep = write(tmp_path / "tiny.yaml", SMALL_SWEEP)
    text = ablate("plan", str(sweep), "--budget", "smoke")
    assert text.returncode == 0
    assert "varied: critic.topology" in text.stdout and "held constant:" in text.stdout
    assert "4 runs, 128 env steps in total" in text.stdout
    out = ablate(
        "plan",
        str(sweep),
        "--seeds",
        "3",
        "--set",
        "ppo.gamma=0.98",
        "--records",
        str(tmp_path / "r"),
        "--json",
    )
    data = json.loads(out.stdout)
    assert {"sweep", "varied", "values", "seeds", "held_constant", "runs"} <= set(data)
    assert data["seeds"] == [1, 2, 3] and len(data["runs"]) == 6
    assert set(data["runs"][0]) >= {"run_id", "config_hash", "seed", "value"}
    assert len(list((tmp_path / "r" / "tiny").glob("*/record.json"))) == 6


@pytest.mark.slow
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path: Path) -> None:
    sweep = write(tmp_path / "tiny.yaml", SMALL_SWEEP)
    records = tmp_path / "records"
    result = ablate("plan", str(sweep), "--set", "ppo.gama=1", "--records", str(records))
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.startswith(
        "ablate: error: --set: ppo.gama: field 'ppo.gama' does not exist"
    )
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert not records.exists()
    bad = write(
        tmp_path / "bad.yaml", "name: t\nvary: {critic.topology: [unified, dual]}\nseeds: 2\n"
    )
    result = ablate("plan", str(bad))
    assert result.returncode == 2
    assert (
        result.stderr
        == f"ablate: error: {bad}: vary.critic.topology[1]: input should be 'unified', 'per_branch' or 'multi_head', got 'dual'\n"
    )
    usage = ablate("plan", str(sweep), "--no-such-option")
    assert usage.returncode == 2
    ablate("plan", str(sweep), "--records", str(records))
    run_dir = next((records / "tiny").iterdir())
    data = json.loads((run_dir / "record.json").read_text())
    data["config"]["ppo"]["gamma"] = 0.5
    (run_dir / "record.json").write_text(json.dumps(data))
    tampered = ablate("show", str(run_dir))
    assert tampered.returncode == 2 and tampered.stdout == ""
    assert tampered.stderr.startswith(
        f"ablate: error: {run_dir / 'record.json'}: config_hash: does not match"
    )
    assert tampered.stderr.count("\n") == 1


@pytest.mark.slow
def test_diff_exit_codes(tmp_path: Path) -> None:
    a = write(tmp_path / "a.yaml", "seed: 1\n")
    b = write(tmp_path / "b.yaml", "seed: 1\ncritic: {topology: unified}\n")
    c = write(tmp_path / "c.yaml", "seed: 2\ncritic: {topology: unified}\n")
    ok = ablate("diff", str(a), str(b))
    assert ok.returncode == 0 and ok.stdout.startswith(
        "comparable: exactly one field differs: critic.topology"
    )
    refused = ablate("diff", str(a), str(c), "--json")
    assert refused.returncode == 1
    data = json.loads(refused.stdout)
    assert data["comparable"] is False and {d["path"] for d in data["differences"]} == {
        "seed",
        "critic.topology",
    }
    ignored = ablate("diff", str(a), str(c), "--ignore", "seed")
    assert ignored.returncode == 0 and "ignored: seed" in ignored.stdout


@pytest.mark.slow
def test_unknown_nominal_joint_is_one_line_exit_2(tmp_path: Path) -> None:
    run = write(
        tmp_path / "run.yaml", "robot:\n  nominal_qpos: {right_knee: 0.1, right_wrist: 0.2}\n"
    )
    result = ablate("diff", str(run), str(run))
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.startswith("ablate: error: ") and result.stderr.count("\n") == 1
    assert "robot.nominal_qpos.right_wrist: 'right_wrist' is not a controlled or held joint" in (
        result.stderr
    )


def test_paper_diff_cli_names_the_confounds(g1_mjcf: Path) -> None:
    result = ablate("diff", "sweeps/paper/s6u.yaml", "sweeps/paper/s6s.yaml")
    assert result.returncode == 1
    first = result.stdout.splitlines()[0]
    assert first.startswith("refused:")
    for name in (
        "critic.topology",
        "critic.reward_routing",
        "ppo.ratio",
        "optimizer.split",
        "ppo.reward_clamp",
        "actions.arm.extra_unapplied",
        "curriculum.schedule",
        "curriculum.levels",
        "rewards.loco.vx",
    ):
        assert name in first
    assert "derived.arm.action: 12 vs 5" in result.stdout


@pytest.mark.slow
def test_check_gate_and_tampered_show(tmp_path: Path) -> None:
    shutil.copy(REPO / "sweeps" / "critic_only.yaml", tmp_path / "critic_only.yaml")
    shutil.copy(REPO / "sweeps" / "critic_only.lock.json", tmp_path / "critic_only.lock.json")
    shutil.copytree(REPO / "sweeps" / "parents", tmp_path / "parents")
    ok = ablate("check", "--sweeps-dir", str(tmp_path))
    # the 16 runs and the parent stage of each of the 3 plans (no budget, smoke, quick)
    assert ok.returncode == 0 and ok.stdout.startswith("ok: 51/51 locked runs match")
    text = (
        (tmp_path / "critic_only.yaml")
        .read_text()
        .replace("budget.iterations: 3", "budget.iterations: 4")
    )
    (tmp_path / "critic_only.yaml").write_text(text)
    drift = ablate("check", "--sweeps-dir", str(tmp_path), "--json")
    assert drift.returncode == 1
    data = json.loads(drift.stdout)
    assert data["drift"] is True
    paths = {d["path"] for r in data["runs"] for d in r["differences"]}
    assert "budget.iterations" in paths
    one = next(
        d for r in data["runs"] for d in r["differences"] if d["path"] == "budget.iterations"
    )
    assert (one["locked"], one["current"]) == (3, 4)


@pytest.mark.slow
def test_a_changed_analysis_after_the_lock_is_drift(tmp_path: Path) -> None:
    shutil.copy(REPO / "sweeps" / "critic_only.yaml", tmp_path / "critic_only.yaml")
    shutil.copytree(REPO / "sweeps" / "parents", tmp_path / "parents")
    shutil.copy(REPO / "sweeps" / "critic_only.lock.json", tmp_path / "critic_only.lock.json")
    text = (tmp_path / "critic_only.yaml").read_text().replace("alpha: 0.05", "alpha: 0.1")
    (tmp_path / "critic_only.yaml").write_text(text)
    drift = ablate("check", "--sweeps-dir", str(tmp_path))
    assert drift.returncode == 1
    assert "analysis.alpha: locked 0.05, current 0.1" in drift.stdout
    assert (
        "51/51 locked runs match" in drift.stdout
        and "analysis of 1 sweep(s) drifted" in drift.stdout
    )


@pytest.mark.slow
def test_plan_says_a_three_seed_design_cannot_reach_alpha() -> None:
    sweep = str(REPO / "sweeps" / "critic_only.yaml")
    # --seeds on the fixed design: the shipped sweep's looks fix its seeds
    three = ablate("plan", FIXED_CRITIC_ONLY, "--budget", "smoke", "--seeds", "3")
    assert three.returncode == 0, three.stderr
    assert (
        "this design cannot reach alpha = 0.05: with 3 seeds per arm the smallest exact p is 0.1"
        in three.stdout
    )
    shipped = json.loads(ablate("plan", sweep, "--budget", "smoke", "--json").stdout)["design"]
    assert shipped["can_reach_alpha"] and not shipped["exploratory"]
    (power,) = shipped["tests"]
    assert power["power"] >= shipped["target_power"] and power["seeds_needed"] <= 7
    # the shipped sequential rule holds alpha, every look can stop, and it keeps the power
    sequential = shipped["sequential"]
    assert sequential["controls_alpha"] and not sequential["cannot_stop"]
    assert sequential["power"] >= shipped["target_power"]
    assert sequential["max_seeds"] == shipped["seeds_per_arm"]


@pytest.mark.slow
def test_plan_pilot_measures_the_noise(tmp_path: Path) -> None:
    from tests.report.helpers import make_run

    for arm, vals in {"unified": [0.1, 0.2, 0.3], "per_branch": [0.5, 0.5, 0.6]}.items():
        for seed, v in enumerate(vals):
            make_run(tmp_path, arm, seed, standing={"validated_reach_rate": v})
    sweep = str(REPO / "sweeps" / "critic_only.yaml")
    out = ablate(
        "plan", sweep, "--budget", "smoke", "--pilot", str(tmp_path / "critic_only"), "--json"
    )
    assert out.returncode == 0, out.stderr
    (power,) = json.loads(out.stdout)["design"]["tests"]
    assert power["sd_baseline"] == pytest.approx(0.1) and power["sd_other"] == pytest.approx(
        0.057735, abs=1e-5
    )
    assert power["noise_source"].startswith("pilot ")
    missing = ablate("plan", sweep, "--pilot", str(tmp_path / "nowhere"))
    assert missing.returncode == 2 and "is not a folder of run records" in missing.stderr
