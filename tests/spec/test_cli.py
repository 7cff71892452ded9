"""The spec commands as a user runs them: exit codes, one-line errors, nothing written."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from tests.helpers import REPO, g1_mjcf_path
from tests.spec.helpers import SMALL_SWEEP, write


def ablate(*args: str, cwd: Path = REPO) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, ABLATE_G1_MJCF=str(g1_mjcf_path()))
    return subprocess.run(
        [sys.executable, "-m", "ablate", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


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
        == f"ablate: error: {bad}: vary.critic.topology[1]: input should be 'unified' or 'per_branch', got 'dual'\n"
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


def test_check_gate_and_tampered_show(tmp_path: Path) -> None:
    shutil.copy(REPO / "sweeps" / "critic_only.yaml", tmp_path / "critic_only.yaml")
    shutil.copy(REPO / "sweeps" / "critic_only.lock.json", tmp_path / "critic_only.lock.json")
    shutil.copytree(REPO / "sweeps" / "parents", tmp_path / "parents")
    ok = ablate("check", "--sweeps-dir", str(tmp_path))
    # 18 runs and the parent stage of each of the 3 plans (no budget, smoke, quick)
    assert ok.returncode == 0 and ok.stdout.startswith("ok: 21/21 locked runs match")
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
