"""Staged launches and content-addressed reuse, for real: the parent trains once, ever.

Every test here starts from the ``reference`` launch (sweeps/critic_only.yaml on the smoke
budget, seed 1: its parent stage and two runs) copied into a fresh records dir, and
launches other sweeps into it: one naming the same parent with other children, one
identical to critic_only under another name (every run reused), one whose parent fails.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest
import yaml

from tests.helpers import REPO
from tests.run.helpers import (
    SMOKE,
    SWEEP,
    ablate,
    assert_same_training,
    launch_json,
    launch_smoke,
    run_dirs,
    snapshot,
    status,
)

SWEEPS = REPO / "sweeps"


def parent_dir(records: Path) -> Path:
    (only,) = sorted((records / "_parents").iterdir())
    return only


def sweep_like_critic_only(tmp: Path, name: str, **base: Any) -> Path:
    """critic_only.yaml under another name, as a fixed design (launched with ``--seeds``);
    ``base``: fields added to its children's base."""
    data = yaml.safe_load((SWEEPS / "critic_only.yaml").read_text())
    data["analysis"].pop("sequential")
    data["name"] = name
    data["parent"]["spec"] = str(SWEEPS / "parents" / "loco_humanoid.yaml")
    data["base"].update(base)
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def copy_records(reference: Path, tmp: Path) -> Path:
    records = tmp / "records"
    shutil.copytree(reference, records)  # copy2: the same bytes and mtimes
    return records


def launch(sweep: Path, records: Path, *extra: str) -> Any:
    return ablate("launch", sweep, *SMOKE, "--records", records, "--allow-dirty", *extra)


@pytest.mark.slow
def test_relaunch_reuses_the_done_parent_and_touches_none_of_its_files(reference) -> None:
    records, first = reference
    parent = parent_dir(records)
    assert status(parent)["state"] == "done"
    # the children's records pin the checkpoint the parent left, and its config hash
    sha = status(parent)["artifacts"]["checkpoints/final.safetensors"]
    parent_hash = json.loads((parent / "record.json").read_text())["config_hash"]
    for run in run_dirs(records).values():
        (t,) = json.loads((run / "record.json").read_text())["config"]["transfer"]
        assert (t["parent"], t["checkpoint_sha256"], t["frozen"]) == (parent_hash, sha, True)
    lines = first.stdout.splitlines()
    parent_done = next(
        i for i, line in enumerate(lines) if line.startswith(f"ablate: _parents/{parent.name} done")
    )
    first_child_running = min(
        i
        for i, line in enumerate(lines)
        if line.startswith("ablate: critic_only-") and " running" in line
    )
    assert parent_done < first_child_running
    before = snapshot(parent)
    again = launch_json(launch_smoke(records, "--json"))
    assert again["ran"] == 0
    assert again["runs"][0] == {
        "run_id": f"_parents/{parent.name}",
        "state": "done",
        "result": "already_done",
        "reason": None,
        "train_seconds": None,
        "worker_seconds": None,
    }
    assert snapshot(parent) == before  # bytes and mtimes
    # the two children share it: diff says so, and still calls them comparable
    a, b = sorted(run_dirs(records).values())
    shown = ablate("diff", a, b)
    assert shown.returncode == 0
    assert f"shared parent: both start from parent {parent_hash[:12]}'s loco branch (frozen)" in (
        shown.stdout
    )


@pytest.mark.slow
def test_two_sweeps_naming_the_same_parent_train_it_once(reference, tmp_path: Path) -> None:
    records = copy_records(reference[0], tmp_path)
    parent = parent_dir(records)
    before = snapshot(parent)
    other = sweep_like_critic_only(tmp_path, "stage_b", ppo={"ent_coef": 0.02})
    result = launch(other, records, "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    summary = launch_json(result)
    results = {r["run_id"]: r["result"] for r in summary["runs"]}
    assert results.pop(f"_parents/{parent.name}") == "reused"
    assert sorted(results.values()) == ["done", "done"]  # its own children: trained
    assert snapshot(parent) == before
    assert len(list((records / "_parents").iterdir())) == 1
    table = launch_json(ablate("status", "stage_b", "--records", records, "--json"))
    assert table["runs"][0]["run_id"] == f"_parents/{parent.name}"
    assert [r["state"] for r in table["runs"]] == ["reused", "done", "done"]
    assert "reused" in ablate("status", "stage_b", "--records", records).stdout
    # in critic_only's own view the parent is the one it trained
    own = launch_json(ablate("status", "critic_only", "--records", records, "--json"))
    assert own["runs"][0]["state"] == "done"


@pytest.mark.slow
def test_any_run_done_elsewhere_with_the_same_hash_is_reused(reference, tmp_path: Path) -> None:
    records = copy_records(reference[0], tmp_path)
    donors = run_dirs(records)
    before = {name: snapshot(run) for name, run in donors.items()}
    twin = sweep_like_critic_only(tmp_path, "twin")  # critic_only under another name
    result = launch(twin, records, "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    summary = launch_json(result)
    assert summary["ran"] == 0
    assert [r["result"] for r in summary["runs"]] == ["reused"] * 3
    for name, run in run_dirs(records, "twin").items():
        donor = donors[name.replace("twin-", "critic_only-", 1)]
        assert status(run)["reused_from"] == f"critic_only/{donor.name}"
        final = "checkpoints/final.safetensors"
        assert (run / final).stat().st_ino == (donor / final).stat().st_ino  # a link, no copy
        assert_same_training(run, donor)
    assert {name: snapshot(run) for name, run in donors.items()} == before
    table = launch_json(ablate("status", "twin", "--records", records, "--json"))
    assert [r["state"] for r in table["runs"]] == ["reused"] * 3


@pytest.mark.slow
def test_a_tampered_parent_checkpoint_is_never_given_to_a_child(reference, tmp_path: Path) -> None:
    # The integrity chain reads a done run whose checkpoint no longer has its recorded
    # sha256 as corrupt, and launch trains it again (bit-identical on this machine) before
    # any child is bound: no child record ever pins the changed bytes.
    records = copy_records(reference[0], tmp_path)
    parent = parent_dir(records)
    final = parent / "checkpoints" / "final.safetensors"
    original = _sha(final)
    data = bytearray(final.read_bytes())
    data[-1] ^= 0xFF
    final.write_bytes(bytes(data))
    other = sweep_like_critic_only(tmp_path, "stage_c", ppo={"ent_coef": 0.02})
    result = launch(other, records, "--json")
    assert result.returncode == 0, result.stdout + result.stderr
    results = {r["run_id"]: r["result"] for r in launch_json(result)["runs"]}
    assert results[f"_parents/{parent.name}"] == "done"  # trained again, not reused
    assert _sha(final) == original
    for run in run_dirs(records, "stage_c").values():
        (t,) = json.loads((run / "record.json").read_text())["config"]["transfer"]
        assert t["checkpoint_sha256"] == original


@pytest.mark.slow
def test_a_failed_parent_stops_the_children_with_one_line(tmp_path: Path) -> None:
    spec = yaml.safe_load((SWEEPS / "parents" / "loco_humanoid.yaml").read_text())
    spec["optimizer"] = {"learning_rate": 1.0e30, "schedule": "constant"}
    (tmp_path / "bad_parent.yaml").write_text(yaml.safe_dump(spec))
    sweep = sweep_like_critic_only(tmp_path, "stage_d")
    data = yaml.safe_load(sweep.read_text())
    data["parent"]["spec"] = str(tmp_path / "bad_parent.yaml")
    sweep.write_text(yaml.safe_dump(data))
    records = tmp_path / "records"
    result = launch(sweep, records, "--workers", "1")
    assert result.returncode == 1
    blocked = [line for line in result.stdout.splitlines() if line.startswith("  blocked:")]
    assert len(blocked) == 1 and blocked[0].startswith("  blocked: parent _parents/humanoid-")
    assert "failed: non-finite loss or parameters at iteration 0" in blocked[0]
    assert blocked[0].endswith("traceback.txt); its 2 children were not started")
    shown = ablate("status", "stage_d", "--records", records, "--json")
    assert [r["state"] for r in launch_json(shown)["runs"]] == ["failed", "blocked", "blocked"]
    assert shown.returncode == 1, shown.stderr


def _sha(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.slow
def test_two_launches_sharing_a_run_train_it_once(reference, tmp_path: Path) -> None:
    """Two sweeps whose runs have the same records, launched at once: each config trains once.

    B starts while A trains its first child. B's copy of that child waits on A's claim on
    its config hash and then takes A's outputs; B trains the second child meanwhile, and A,
    reaching it, waits and takes B's. Without the claim both would train both.
    """
    from tests.run.helpers import read_json_log, start_ablate, wait_for

    records = copy_records(reference[0], tmp_path)
    changed = {"ppo": {"ent_coef": 0.03}}  # new children; the same (done) parent
    sweeps = {
        name: sweep_like_critic_only(tmp_path, name, **changed) for name in ("twin_a", "twin_b")
    }
    logs = {name: tmp_path / f"{name}.json" for name in sweeps}
    # long enough (~10 s a child) that B's start-up (~4 s) lands inside A's first child
    longer = ("--set", "budget.iterations=150")
    args = (*SMOKE, *longer, "--records", records, "--allow-dirty", "--workers", "1", "--json")
    first = start_ablate("launch", sweeps["twin_a"], *args, log=logs["twin_a"])

    def a_is_training() -> bool:
        assert first.poll() is None, logs["twin_a"].with_suffix(".err").read_text()
        return any(
            (run / "status.json").is_file() and status(run)["state"] == "running"
            for run in (records / "twin_a").glob("twin_a-*")
        )

    wait_for(a_is_training, "twin_a to start training a child", timeout=120)
    second = start_ablate("launch", sweeps["twin_b"], *args, log=logs["twin_b"])
    assert first.wait(timeout=300) == 0 and second.wait(timeout=300) == 0
    results = {
        name: {r["run_id"]: r["result"] for r in read_json_log(log)["runs"]}
        for name, log in logs.items()
    }
    children = {
        name: sorted(v for k, v in rs.items() if not k.startswith("_parents/"))
        for name, rs in results.items()
    }
    trained = sum(v == "done" for vs in children.values() for v in vs)
    assert trained == 2, results  # two configs, each trained by exactly one of the launches
    assert sorted(children["twin_a"] + children["twin_b"]) == ["done", "done", "reused", "reused"]
    a_runs, b_runs = run_dirs(records, "twin_a"), run_dirs(records, "twin_b")
    for name, run in b_runs.items():
        twin = a_runs[name.replace("twin_b-", "twin_a-", 1)]
        final = "checkpoints/final.safetensors"
        assert (run / final).stat().st_ino == (twin / final).stat().st_ino  # one training, linked
        assert_same_training(run, twin)


def trained_elsewhere(parent: Path) -> str:
    """Make ``parent`` a parent of the same config trained on another machine: other bytes.

    Training is bit-identical on one machine only (docs/record.md, "Stages"), so another
    platform's parent is stood in for by nudging one tensor of its final checkpoint and
    sealing the manifest as that trainer would have: the parent verifies, its bytes differ.
    Returns the new checkpoint's sha256.
    """
    from safetensors import safe_open
    from safetensors.numpy import save_file

    final = parent / "checkpoints" / "final.safetensors"
    with safe_open(str(final), "np") as f:
        metadata = f.metadata()
        tensors = {k: f.get_tensor(k) for k in f.keys()}
    first = sorted(tensors)[0]
    tensors[first] = tensors[first] + 1e-3
    save_file(tensors, str(final), metadata=metadata)
    sha = _sha(final)
    state = status(parent)
    state["artifacts"]["checkpoints/final.safetensors"] = sha
    if state.get("checkpoint_sha256"):
        state["checkpoint_sha256"] = sha
    (parent / "status.json").write_text(json.dumps(state))
    return sha


@pytest.mark.slow
def test_a_child_binds_its_parent_at_start_and_report_refuses_other_parent_weights(
    reference, tmp_path: Path
) -> None:
    records = copy_records(reference[0], tmp_path)  # this machine: parent X, both arms from X
    x = status(parent_dir(records))["artifacts"]["checkpoints/final.safetensors"]
    # another machine: the sweep planned first (children pending), its parent trained there
    elsewhere = tmp_path / "elsewhere"
    planned = ablate("plan", SWEEP, *SMOKE, "--records", elsewhere)
    assert planned.returncode == 0, planned.stderr
    shutil.rmtree(parent_dir(elsewhere))  # planned there; trained, with other bytes:
    shutil.copytree(parent_dir(records), elsewhere / "_parents" / parent_dir(records).name)
    y = trained_elsewhere(parent_dir(elsewhere))
    assert y != x
    (child,) = (elsewhere / "critic_only").glob("critic_only-per_branch-s1-*")
    before = json.loads((child / "record.json").read_text())
    assert before["config"]["transfer"][0]["checkpoint_sha256"] is None
    trained = ablate("train", child)  # binds the parent's checkpoint, then trains from it
    assert trained.returncode == 0, trained.stderr
    after = json.loads((child / "record.json").read_text())
    assert after["config"]["transfer"][0]["checkpoint_sha256"] == y
    before["config"]["transfer"][0]["checkpoint_sha256"] = y
    assert after == before  # nothing else changed: config hash, run id, provenance
    # its records merged into this machine's: one arm from X, the other from Y
    mine = run_dirs(records)[child.name]
    shutil.rmtree(mine)
    shutil.copytree(child, mine)
    report = ablate("report", "critic_only", "--records", records)
    assert report.returncode == 2
    (line,) = report.stderr.splitlines()
    assert "were trained from different weights of one parent config" in line
    assert f"checkpoint sha256 {x[:12]} vs {y[:12]}" in line or f"{y[:12]} vs {x[:12]}" in line
    check = ablate("check", SWEEPS / "critic_only.yaml", "--records", records)
    assert check.returncode == 1
    (bad,) = [x for x in check.stdout.splitlines() if x.startswith("bad run:")]
    assert str(mine / "record.json") in bad
    assert f"bound to parent checkpoint sha256 {y[:12]}" in bad and f"now holds {x[:12]}" in bad
    # a study that pre-registers pooling them gets past the weights: here it stops at the
    # seeds (one per arm), which shows the pool was not what refused it
    pooled = tmp_path / "pooled"
    shutil.copytree(SWEEPS / "parents", pooled / "parents")
    text = SWEEP.read_text()  # the fixed design: a sequential one is reported from its looks
    assert "  noise_sd: 0.06\n" in text
    text = text.replace("  noise_sd: 0.06\n", "  noise_sd: 0.06\n  pool_parent_weights: true\n")
    (pooled / "critic_only.yaml").write_text(text)
    report = ablate("report", pooled / "critic_only.yaml", "--records", records)
    assert report.returncode == 2
    assert "different weights" not in report.stderr
    assert "a report needs at least 3 per arm" in report.stderr


@pytest.mark.slow
def test_report_refuses_children_whose_parent_was_retrained_with_other_weights(
    reference, tmp_path: Path
) -> None:
    records = copy_records(reference[0], tmp_path)
    x = status(parent_dir(records))["artifacts"]["checkpoints/final.safetensors"]
    y = trained_elsewhere(parent_dir(records))  # the parent retrained: other bytes, verified
    report = ablate("report", "critic_only", "--records", records)
    assert report.returncode == 2
    (line,) = report.stderr.splitlines()
    assert f"was bound to parent checkpoint sha256 {x[:12]}" in line
    assert f"now holds {y[:12]}" in line and "restore the parent that trained them" in line
    # and no launch binds or reuses a child across the two parents
    again = launch_smoke(records)
    assert again.returncode == 2
    assert "pins the parent checkpoint sha256" in again.stderr


def test_a_worker_given_a_child_of_an_untrained_parent_writes_nothing(tmp_path: Path) -> None:
    from ablate.run.worker import execute_run
    from ablate.spec.sweep import load_sweep, materialize, plan_sweep

    plan = plan_sweep(load_sweep(SWEEPS / "critic_only.yaml"), budget="smoke", seeds=1)
    child = materialize(plan, tmp_path)[0]
    before = {p.name: p.read_bytes() for p in child.iterdir() if p.is_file()}
    outcome = execute_run(child)
    assert outcome.result == "failed"
    assert (
        outcome.reason is not None and "waits for its parent _parents/humanoid-" in outcome.reason
    )
    after = {p.name: p.read_bytes() for p in child.iterdir() if p.is_file()}
    assert {k: v for k, v in after.items() if k != ".run.lock"} == before
