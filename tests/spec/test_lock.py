"""Locks and the drift gate: a changed sweep or a changed default in the code is drift."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from ablate.errors import UserError
from ablate.spec import curricula
from ablate.spec.lock import check_locks, default_locked_sweeps, lock_path_for, lock_sweep
from ablate.spec.record import write_record
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.spec.helpers import SMALL_SWEEP, SWEEPS, write


@pytest.fixture
def locked(tmp_path: Path) -> Path:
    sweep = write(tmp_path / "tiny.yaml", SMALL_SWEEP)
    lock = lock_sweep(sweep)
    assert lock == tmp_path / "tiny.lock.json"
    return sweep


def test_fresh_lock_has_no_drift(locked: Path) -> None:
    report = check_locks([locked])
    assert not report.drift
    assert len(report.runs) == 2 * 2 * 2  # (no budget + smoke) x values x seeds
    doc = json.loads(lock_path_for(locked).read_text())
    assert [p["budget"] for p in doc["plans"]] == [None, "smoke"]
    assert "provenance" not in json.dumps(doc)  # a lock pins what runs, not when


def test_edited_sweep_is_drift(locked: Path) -> None:
    locked.write_text(SMALL_SWEEP.replace("iterations: 2", "iterations: 5"))
    report = check_locks([locked])
    assert report.drift
    changed = {d.path for r in report.runs for d in r.differences}
    assert {"run_id", "budget.iterations", "derived.total_env_steps"} <= changed
    smoke = [r for r in report.runs if r.budget == "smoke"]
    assert all(not r.differences for r in smoke)  # the smoke budget overrides iterations anyway


def test_changed_default_in_the_code_is_drift(
    locked: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = curricula.paper_table1

    def harder() -> tuple:
        levels = list(original())
        levels[3] = levels[3].model_copy(update={"pos_threshold": 0.065})
        return tuple(levels)

    monkeypatch.setitem(curricula.SCHEDULES, "paper_table1", harder)
    report = check_locks([locked])
    assert report.drift
    diffs = report.runs[0].differences
    assert ("curriculum.levels[3].pos_threshold", 0.07, 0.065) in [
        (d.path, d.a, d.b) for d in diffs
    ]


def test_added_seed_is_a_new_run(locked: Path) -> None:
    locked.write_text(SMALL_SWEEP.replace("seeds: 2", "seeds: 3"))
    report = check_locks([locked])
    new = [r for r in report.runs if r.differences and r.differences[0].path == "(run)"]
    assert len(new) == 2 * 2 and report.drift


def test_hand_edited_lock_and_missing_lock_are_refused(locked: Path, tmp_path: Path) -> None:
    lock = lock_path_for(locked)
    doc = json.loads(lock.read_text())
    doc["plans"][0]["runs"][0]["config"]["ppo"]["gamma"] = 0.5
    lock.write_text(json.dumps(doc))
    with pytest.raises(
        UserError, match=r"tiny\.lock\.json: plans\[0\]\.runs\[0\]: config does not match"
    ):
        check_locks([locked])
    other = write(tmp_path / "other.yaml", SMALL_SWEEP.replace("name: tiny", "name: other"))
    with pytest.raises(UserError, match=r"other\.yaml: has no lock"):
        check_locks([other])


def test_records_are_verified(locked: Path, tmp_path: Path) -> None:
    plan = plan_sweep(load_sweep(locked))
    records = tmp_path / "records"
    dirs = materialize(plan, records)
    assert not check_locks([locked], records_dir=records).drift
    data = json.loads((dirs[1] / "record.json").read_text())
    data["config"]["ppo"]["epochs"] = 1
    (dirs[1] / "record.json").write_text(json.dumps(data))
    report = check_locks([locked], records_dir=records)
    bad = [r for r in report.records if not r.ok]
    assert report.drift and len(bad) == 1 and "does not match" in (bad[0].error or "")


@pytest.mark.slow
def test_shipped_lock_matches_the_code(tmp_path: Path) -> None:
    """The gate itself: sweeps/critic_only.lock.json is what the current code resolves."""
    assert SWEEPS / "critic_only.yaml" in default_locked_sweeps(SWEEPS)
    report = check_locks([SWEEPS / "critic_only.yaml"])
    drifted = {r.run_id: [d.path for d in r.differences][:5] for r in report.runs if r.differences}
    assert not drifted, f"relock with `ablate lock sweeps/critic_only.yaml` if intended: {drifted}"


@pytest.mark.slow
def test_lock_is_portable_across_locations(tmp_path: Path) -> None:
    # A lock made in one checkout checks clean in another (the MJCF path is a location).
    shutil.copy(SWEEPS / "critic_only.yaml", tmp_path / "c.yaml")
    shutil.copytree(SWEEPS / "parents", tmp_path / "parents")
    lock_sweep(tmp_path / "c.yaml")
    doc = json.loads((tmp_path / "c.lock.json").read_text())
    for plan in doc["plans"]:
        for run in [*plan["runs"], plan["parent"]]:
            run["config"]["robot"]["mjcf"] = "/some/other/site-packages/humanoid.xml"
    (tmp_path / "c.lock.json").write_text(json.dumps(doc))
    assert not check_locks([tmp_path / "c.yaml"]).drift


def test_write_record_refuses_a_wrong_hash(tmp_path: Path) -> None:
    plan = plan_sweep(load_sweep(write(tmp_path / "tiny.yaml", SMALL_SWEEP)))
    bad = plan.runs[0].record.model_copy(update={"config_hash": "0" * 64})
    with pytest.raises(ValueError):
        write_record(tmp_path, bad)
