"""Parent stages at plan time: the parent planned first, its hash in every child, its sha256 pending."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from ablate.errors import UserError
from ablate.spec.diff import diff_records
from ablate.spec.lock import check_locks, lock_sweep
from ablate.spec.record import config_hash, read_record
from ablate.spec.stage import bind_parent_checkpoint, stage_transfer_of
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.helpers import REPO, ablate

SWEEPS = REPO / "sweeps"


def staged_copy(tmp: Path, name: str = "staged", **parent: object) -> Path:
    """critic_only.yaml under another name, with ``parent`` fields replaced."""
    data = yaml.safe_load((SWEEPS / "critic_only.yaml").read_text())
    data["name"] = name
    data["parent"]["spec"] = str(SWEEPS / "parents" / "loco_humanoid.yaml")
    data["parent"].update(parent)
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.slow
def test_plan_puts_the_parent_first_and_its_hash_in_every_child() -> None:
    plan = plan_sweep(load_sweep(SWEEPS / "critic_only.yaml"), budget="smoke")
    parent = plan.parent
    assert parent is not None and parent.rel_dir == f"_parents/humanoid-{parent.config_hash[:16]}"
    assert parent.record.config.budget.iterations == 3  # parent.budgets.smoke
    for run in plan.runs:
        t = stage_transfer_of(run.record.config)
        assert t is not None
        assert (t.branch, t.parent, t.frozen) == ("loco", parent.config_hash, True)
        assert t.checkpoint == f"{parent.rel_dir}/checkpoints/final.safetensors"
        assert t.checkpoint_sha256 is None  # bound at launch, once the parent has trained
    # the CLI shows the parent (and its hash) above the children
    text = ablate("plan", "sweeps/critic_only.yaml", "--budget", "smoke").stdout.splitlines()
    first_run = next(i for i, line in enumerate(text) if line.startswith("critic_only-"))
    parent_line = next(i for i, line in enumerate(text) if line.startswith("parent (stage 1"))
    assert parent_line < first_run and parent.config_hash[:8] in text[parent_line]
    summary = json.loads(ablate("plan", "sweeps/critic_only.yaml", "--json").stdout)
    assert (
        summary["parent"]["config_hash"]
        == plan_sweep(load_sweep(SWEEPS / "critic_only.yaml")).parent.config_hash
    )  # type: ignore[union-attr]


@pytest.mark.slow
def test_binding_the_checkpoint_keeps_the_hash_and_the_lock_holds_the_parent(
    tmp_path: Path,
) -> None:
    plan = plan_sweep(load_sweep(SWEEPS / "critic_only.yaml"), budget="smoke")
    assert plan.parent is not None
    child = plan.runs[0].record
    bound = bind_parent_checkpoint(child, plan.parent, "ab" * 32)
    assert bound.config_hash == child.config_hash == config_hash(bound.config)
    assert stage_transfer_of(bound.config).checkpoint_sha256 == "ab" * 32  # type: ignore[union-attr]
    # a changed parent spec changes every child's hash, and the lock says so
    shutil.copytree(SWEEPS / "parents", tmp_path / "parents")
    shutil.copy(SWEEPS / "critic_only.yaml", tmp_path / "critic_only.yaml")
    lock_sweep(tmp_path / "critic_only.yaml")
    assert not check_locks([tmp_path / "critic_only.yaml"]).drift
    spec = tmp_path / "parents" / "loco_humanoid.yaml"
    spec.write_text(spec.read_text().replace("seed: 1", "seed: 2"))
    drift = check_locks([tmp_path / "critic_only.yaml"])
    paths = {d.path for r in drift.runs for d in r.differences}
    assert "seed" in paths and "transfer[0].parent" in paths and "run_id" in paths


def test_materialize_writes_every_child_its_record_with_the_parent_checkpoint_pending(
    tmp_path: Path,
) -> None:
    plan = plan_sweep(load_sweep(SWEEPS / "critic_only.yaml"), budget="smoke", seeds=1)
    dirs = materialize(plan, tmp_path)
    assert plan.parent is not None
    assert (plan.parent.run_dir(tmp_path).record).is_file()
    for run, d in zip(plan.runs, dirs, strict=True):
        record = read_record(d)
        assert (record.config_hash, record.run_id) == (run.config_hash, d.name)
        t = stage_transfer_of(record.config)
        assert t is not None and (t.parent, t.checkpoint_sha256) == (plan.parent.config_hash, None)
        status = json.loads((d / "status.json").read_text())
        assert (status["state"], status["parent"]) == ("planned", plan.parent.rel_dir)
    before = {d: (d / "record.json").read_bytes() for d in dirs}
    materialize(plan, tmp_path)  # the parent has not trained: nothing to bind, no byte changes
    assert {d: (d / "record.json").read_bytes() for d in dirs} == before


@pytest.mark.parametrize(
    ("parent", "field", "fragment"),
    [
        (
            {"budgets": {"smoke": {}}},
            "parent.budgets",
            "has no entry for the sweep's budget(s) quick",
        ),
        ({"branch": "legs"}, "parent.branch", "loco"),
        (
            {"base": {"robot": {"name": "humanoid"}, "actor": {"network": {"hidden": [64]}}}},
            "parent",
            "actor.network",
        ),
        ({"run": {"sweep": "x.yaml", "value": 1, "seed": 1}}, "parent.run", "both"),
        ({"frozen_actions": "noisy"}, "parent.frozen_actions", "'sample' or 'mean'"),
        ({"frozen": False, "frozen_actions": "mean"}, "parent.frozen_actions", "fine-tuned"),
    ],
)
def test_bad_parents_are_one_line(
    tmp_path: Path, parent: dict[str, object], field: str, fragment: str
) -> None:
    path = staged_copy(tmp_path, **parent)
    with pytest.raises(UserError) as err:
        plan_sweep(load_sweep(path), budget="smoke")
    assert str(err.value).startswith(f"{path}: {field}") and fragment in str(err.value)


def test_a_parent_without_a_seed_is_refused(tmp_path: Path) -> None:
    spec = tmp_path / "p.yaml"
    spec.write_text("robot: {name: humanoid}\n")
    path = staged_copy(tmp_path, spec=str(spec))
    with pytest.raises(UserError, match="parent.seed: the parent spec has no seed"):
        load_sweep(path)


def test_a_parent_may_be_another_sweeps_run(tmp_path: Path) -> None:
    path = staged_copy(tmp_path)
    data = yaml.safe_load(path.read_text())
    del data["parent"]["spec"], data["parent"]["budgets"]
    data["parent"]["run"] = {
        "sweep": str(tmp_path / "plain.yaml"),
        "value": "per_branch",
        "seed": 2,
    }
    plain = yaml.safe_load((SWEEPS / "critic_only.yaml").read_text())
    del plain["parent"]
    plain["name"] = "plain"
    (tmp_path / "plain.yaml").write_text(yaml.safe_dump(plain))
    path.write_text(yaml.safe_dump(data))
    plan = plan_sweep(load_sweep(path), budget="smoke")
    other = plan_sweep(load_sweep(tmp_path / "plain.yaml"), budget="smoke")
    donor = next(r for r in other.runs if r.value == "per_branch" and r.seed == 2)
    # the same config, so the same hash: a launch reuses that run's training
    assert plan.parent is not None and plan.parent.config_hash == donor.config_hash


@pytest.mark.slow
def test_the_fine_tune_study_shares_its_frozen_arm_with_critic_only() -> None:
    # loco_transfer varies transfer[0].frozen; its frozen arm is critic_only's per_branch arm
    for budget in ("smoke", "quick", "none"):
        critic = plan_sweep(load_sweep(SWEEPS / "critic_only.yaml"), budget=budget)
        transfer = plan_sweep(load_sweep(SWEEPS / "loco_transfer.yaml"), budget=budget)
        per_branch = {r.seed: r.config_hash for r in critic.runs if r.value == "per_branch"}
        frozen = {r.seed: r.config_hash for r in transfer.runs if r.value is True}
        assert frozen == {seed: per_branch[seed] for seed in frozen}  # its seeds are critic_only's
        tuned = [r for r in transfer.runs if r.value is False]
        assert all(not stage_transfer_of(r.record.config).frozen for r in tuned)  # type: ignore[union-attr]
        assert transfer.differing["1"][:1] == ["transfer[0].frozen"]


def test_the_g1_study_is_staged_on_a_g1_parent() -> None:
    # the shipped mesh-free G1, named by the sweep: the same model (and lock) on every machine
    plan = plan_sweep(load_sweep(SWEEPS / "critic_only_g1.yaml"), budget="smoke")
    assert plan.parent is not None and plan.parent.run_id.startswith("unitree_g1_23dof-")
    assert {r.record.config.derived.loco.action for r in plan.runs} == {12}
    assert {r.record.config.derived.arm.action for r in plan.runs} == {5}
    model = REPO / "ablate" / "robots" / "unitree_g1_23dof" / "g1_23dof_nomesh.xml"
    for config in [plan.parent.record.config, *(r.record.config for r in plan.runs)]:
        assert Path(config.robot.mjcf) == model.resolve()


@pytest.mark.slow
def test_frozen_actions_default_to_sample_and_a_mean_parent_reaches_every_child(
    tmp_path: Path,
) -> None:
    default = plan_sweep(load_sweep(staged_copy(tmp_path, "sampled")), budget="smoke", seeds=1)
    mean = plan_sweep(
        load_sweep(staged_copy(tmp_path, "meaned", frozen_actions="mean")), budget="smoke", seeds=1
    )
    assert {stage_transfer_of(r.record.config).frozen_actions for r in default.runs} == {"sample"}  # type: ignore[union-attr]
    assert {stage_transfer_of(r.record.config).frozen_actions for r in mean.runs} == {"mean"}  # type: ignore[union-attr]
    assert mean.parent is not None and default.parent is not None
    assert mean.parent.config_hash == default.parent.config_hash  # the parent trains as before
    # the children differ in exactly that field, and diff names it
    result = diff_records(default.runs[0].record, mean.runs[0].record)
    assert [d.path for d in result.differences] == ["transfer[0].frozen_actions"]
    text = ablate(
        "plan", str(staged_copy(tmp_path, "meaned", frozen_actions="mean")), "--budget", "smoke"
    ).stdout
    assert "start from its loco branch, frozen, acting on its mean" in text
