"""Planned children: every child of a staged sweep has its complete record before any training.

The parent is named by its config hash (known at plan time); its checkpoint's sha256 is
pending until the parent has trained. ``diff``, ``show``, ``lock``, ``check`` and ``audit``
read planned children as they read unstaged runs; a command that needs the parent trained
says so in one line.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ablate.spec.diff import diff_records
from ablate.spec.lock import lock_path_for
from ablate.spec.lockfile import PARENT, read_lock
from ablate.spec.record import read_record, record_json
from ablate.spec.stage import bind_parent_checkpoint, pending_paths, stage_transfer_of
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.helpers import REPO, ablate

SWEEPS = REPO / "sweeps"
SHIPPED = sorted(SWEEPS.glob("*.yaml"))


def planned(tmp: Path) -> tuple[Path, dict[tuple[str, int], Path]]:
    """``ablate plan sweeps/critic_only.yaml --records DIR``: (records, (arm, seed) -> run dir)."""
    records = tmp / "run_records"
    result = ablate("plan", "sweeps/critic_only.yaml", "--records", records, "--no-estimate")
    assert result.returncode == 0, result.stderr
    assert "checkpoint sha256 is pending" in result.stdout
    runs = {}
    for d in sorted((records / "critic_only").iterdir()):
        if d.is_dir():
            _, arm, seed, _ = d.name.split("-")
            runs[(arm, int(seed[1:]))] = d
    return records, runs


@pytest.mark.slow
@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_plan_of_every_shipped_sweep_writes_a_record_for_every_child(
    path: Path, tmp_path: Path
) -> None:
    plan = plan_sweep(load_sweep(path), seeds=2)
    assert plan.parent is not None, f"{path.name} has no parent stage"
    dirs = materialize(plan, tmp_path)
    assert len(dirs) == len(plan.runs)
    _, entries = read_lock(lock_path_for(path), sweep_path=path)
    locked = {e.config_hash for e in entries if e.budget == plan.budget and e.value is not PARENT}
    for run, d in zip(plan.runs, dirs, strict=True):
        record = read_record(d)  # complete and verified: hash, labels
        assert (record.config_hash, record.run_id) == (run.config_hash, d.name)
        t = stage_transfer_of(record.config)
        assert t is not None and (t.parent, t.checkpoint_sha256) == (plan.parent.config_hash, None)
        i = record.config.transfer.index(t)
        assert pending_paths(record.config) == [f"transfer[{i}].checkpoint_sha256"]
        assert record.config_hash in locked  # the lock pins the planned child as it is


@pytest.mark.slow
def test_two_arms_diff_before_any_training_with_exactly_the_varied_field(tmp_path: Path) -> None:
    records, runs = planned(tmp_path)
    a, b = runs[("unified", 1)], runs[("per_branch", 1)]
    shown = ablate("diff", a, b)
    assert shown.returncode == 0, shown.stdout + shown.stderr
    lines = shown.stdout.splitlines()
    assert (
        lines[0]
        == "comparable: exactly one field differs: critic.topology: 'unified' vs 'per_branch'"
    )
    assert any(line.endswith("checkpoint sha256 pending") for line in lines)
    assert any(line.startswith("pending (") and "pending vs pending" in line for line in lines)
    as_json = json.loads(ablate("diff", a, b, "--json").stdout)
    assert [d["path"] for d in as_json["differences"]] == ["critic.topology"]
    assert as_json["pending"] == [
        {"path": "transfer[0].checkpoint_sha256", "a": "pending", "b": "pending"}
    ]
    # across seeds: the seed differs too, refused
    across = ablate("diff", a, runs[("per_branch", 2)])
    assert across.returncode == 1
    assert across.stdout.startswith("refused: 2 fields differ (2 settings: critic.topology, seed)")
    # show says what is pending; status shows the children waiting
    text = ablate("show", a).stdout
    assert "checkpoint sha256 pending (bound into this record once the parent has trained)" in text
    table = json.loads(ablate("status", "critic_only", "--records", records, "--json").stdout)
    # the 16 children (every look's) wait; the parent is planned
    assert table["waiting"] == 16 and table["runs"][0]["state"] == "planned"
    # audit builds both learners from the planned records, as for unstaged runs
    audited = ablate("audit", a, b, "--envs", "2", "--json")
    assert audited.returncode == 0, audited.stderr
    assert json.loads(audited.stdout)["first_divergence"] is not None


def test_a_pending_sha256_is_never_a_difference_and_bound_bytes_are(tmp_path: Path) -> None:
    plan = plan_sweep(load_sweep(SWEEPS / "critic_only.yaml"), budget="smoke", seeds=1)
    assert plan.parent is not None
    unified, per_branch = (r.record for r in plan.runs)
    bound_x = bind_parent_checkpoint(per_branch, plan.parent, "ab" * 32)
    result = diff_records(unified, bound_x)  # pending on one side: shown, not counted
    assert [d.path for d in result.differences] == ["critic.topology"]
    assert [(d.a, d.b) for d in result.pending] == [("pending", "ab" * 32)]
    # bound on both sides to other parent bytes: two children of other weights differ
    other = diff_records(bind_parent_checkpoint(unified, plan.parent, "cd" * 32), bound_x)
    assert [d.path for d in other.differences] == [
        "critic.topology",
        "transfer[0].checkpoint_sha256",
    ]
    assert not other.comparable and other.pending == []


@pytest.mark.slow
def test_commands_that_need_the_parent_trained_say_which_and_how_in_one_line(
    tmp_path: Path,
) -> None:
    records, runs = planned(tmp_path)
    child = runs[("unified", 1)]
    (parent,) = (records / "_parents").iterdir()
    for args in (
        ("train", child),
        ("eval", child, "--records", records),
        ("eval", "critic_only", "--records", records),
        ("report", "critic_only", "--records", records),
    ):
        result = ablate(*args)
        assert result.returncode == 2, (args, result.stdout, result.stderr)
        (line,) = result.stderr.splitlines()
        assert f"waits for its parent _parents/{parent.name}" in line, line
        assert "which has not trained yet" in line
        assert f"`ablate launch sweeps/critic_only.yaml --records {records}`" in line
    # nothing was written: the record is the planned one, the status still planned
    assert json.loads((child / "status.json").read_text())["state"] == "planned"
    assert stage_transfer_of(read_record(child).config).checkpoint_sha256 is None  # type: ignore[union-attr]


@pytest.mark.slow
def test_the_drift_gate_verifies_planned_children_and_refuses_an_edited_one(
    tmp_path: Path,
) -> None:
    records, runs = planned(tmp_path)
    ok = ablate("check", "sweeps/critic_only.yaml", "--records", records)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "17/17 run directories verify" in ok.stdout  # the parent and its 16 children
    child = runs[("per_branch", 3)]
    record = read_record(child)
    data = json.loads(record_json(record))
    data["config"]["critic"]["topology"] = "unified"  # the arm edited after planning
    (child / "record.json").write_text(json.dumps(data))
    bad = ablate("check", "sweeps/critic_only.yaml", "--records", records)
    assert bad.returncode == 1
    (line,) = [x for x in bad.stdout.splitlines() if x.startswith("bad run:")]
    assert str(child / "record.json") in line and "config_hash" in line
