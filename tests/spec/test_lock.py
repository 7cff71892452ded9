"""Locks and the drift gate: a changed sweep or a changed default in the code is drift."""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from pydantic import BaseModel

from ablate.errors import UserError
from ablate.spec import curricula, schema
from ablate.spec.lock import (
    LOCK_VERSION,
    check_locks,
    default_locked_sweeps,
    lock_path_for,
    lock_sweep,
)
from ablate.spec.record import write_record
from ablate.spec.robots import BUNDLED_G1, G1_MJCF_ENV
from ablate.spec.sweep import load_sweep, materialize, plan_sweep
from tests.integrity.helpers import run_cli, tree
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
    doc["base"]["ppo"]["gamma"] = 0.5
    lock.write_text(json.dumps(doc))
    with pytest.raises(
        UserError,
        match=r"tiny\.lock\.json: plans\[0\]\.runs_sha256: does not match the runs the lock",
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
    # A lock holds no location (the MJCF path, a transfer's checkpoint): one made in one
    # checkout checks clean in another, and a location written into it is not compared.
    shutil.copy(SWEEPS / "critic_only.yaml", tmp_path / "c.yaml")
    shutil.copytree(SWEEPS / "parents", tmp_path / "parents")
    lock_sweep(tmp_path / "c.yaml")
    text = (tmp_path / "c.lock.json").read_text()
    assert '"mjcf":' not in text and '"checkpoint":' not in text
    doc = json.loads(text)
    for base in (doc["base"], doc["parent_base"]):
        base["robot"]["mjcf"] = "/some/other/site-packages/humanoid.xml"
    (tmp_path / "c.lock.json").write_text(json.dumps(doc))
    assert not check_locks([tmp_path / "c.yaml"]).drift


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda d: d["parent_base"]["ppo"].update(gamma=0.5), "plans[0].parent.config_hash"),
        (
            lambda d: d["plans"][2]["parent"].update(config_hash="ab" * 32),
            "plans[2].parent.config_hash",
        ),
    ],
    ids=["edited parent_base", "edited parent hash"],
)
def test_a_hand_edited_parent_stage_is_refused(tmp_path: Path, edit: Edit, field: str) -> None:
    shutil.copy(SWEEPS / "critic_only.yaml", tmp_path / "c.yaml")
    shutil.copytree(SWEEPS / "parents", tmp_path / "parents")
    lock = lock_sweep(tmp_path / "c.yaml")
    doc = json.loads(lock.read_text())
    edit(doc)
    lock.write_text(json.dumps(doc))
    with pytest.raises(UserError) as err:
        check_locks([tmp_path / "c.yaml"])
    assert str(err.value).startswith(f"{lock}: {field}: does not match the config the lock gives")


def test_write_record_refuses_a_wrong_hash(tmp_path: Path) -> None:
    plan = plan_sweep(load_sweep(write(tmp_path / "tiny.yaml", SMALL_SWEEP)))
    bad = plan.runs[0].record.model_copy(update={"config_hash": "0" * 64})
    with pytest.raises(ValueError):
        write_record(tmp_path, bad)


# --------------------------------------------------------------------------- the strict schema

Edit = Callable[[dict[str, Any]], None]


def _plant_run(doc: dict[str, Any]) -> None:
    # the planted entry of an attack: a second run 0 with more changes (the last used to win)
    doc["plans"][0]["runs"].append({**doc["plans"][0]["runs"][0], "changes": {"ppo.gamma": 0.5}})


def _swap_runs(doc: dict[str, Any]) -> None:
    runs = doc["plans"][0]["runs"]
    runs[0], runs[1] = runs[1], runs[0]


def _edit_analysis(doc: dict[str, Any]) -> None:
    doc["analysis"]["alpha"] = 0.5


BROKEN_LOCKS: list[tuple[str, Edit, str, str]] = [
    ("unknown key", lambda d: d.update(extra=1), "extra", "unknown field 'extra'; allowed: "),
    (
        "unknown key in a run",
        lambda d: d["plans"][0]["runs"][1].update(note="x"),
        "plans[0].runs[1].note",
        "unknown field 'note'",
    ),
    ("duplicate run", _plant_run, "plans[0].runs[4]", 'seed 1 of value "unified" is locked twice'),
    (
        "a run id written into a run",
        lambda d: d["plans"][0]["runs"][1].update(run_id="tiny-unified-s2-00000000"),
        "plans[0].runs[1].run_id",
        "unknown field 'run_id'",
    ),
    (
        "duplicate budget",
        lambda d: d["plans"][1].update(budget=None),
        "plans[1].budget",
        "budget None is locked twice",
    ),
    (
        "wrong type",
        lambda d: d["plans"][0].update(runs_sha256=5),
        "plans[0].runs_sha256",
        "input should be a valid string, got 5",
    ),
    (
        "not a sha256",
        lambda d: d["plans"][0].update(runs_sha256="e2cb43cb"),
        "plans[0].runs_sha256",
        "string should match pattern",
    ),
    (
        "missing runs_sha256",
        lambda d: d["plans"][1].pop("runs_sha256"),
        "plans[1].runs_sha256",
        "field required",
    ),
    (
        "seed as a string",
        lambda d: d["plans"][0]["runs"][2].update(seed="1"),
        "plans[0].runs[2].seed",
        "input should be a valid integer, got '1'",
    ),
    ("missing section", lambda d: d.pop("plans"), "plans", "field required"),
    ("missing base", lambda d: d.pop("base"), "base", "field required"),
    ("missing values", lambda d: d["plans"][1].pop("values"), "plans[1].values", "field required"),
    ("plans not a list", lambda d: d.update(plans={}), "plans", "valid tuple"),
    (
        "a value no arm has",
        lambda d: d["plans"][0]["runs"][0].update(value="nope"),
        "plans[0].runs[0].value",
        '"nope" is none of the plan\'s values',
    ),
    (
        "a hash that is not the plan's runs'",
        lambda d: d["plans"][1].update(runs_sha256="ab" * 32),
        "plans[1].runs_sha256",
        "does not match the runs the lock gives",
    ),
    (
        "a hand-edited base",
        lambda d: d["base"]["ppo"].update(gamma=0.5),
        "plans[0].runs_sha256",
        "the lock was edited by hand; relock with `ablate lock ",
    ),
    (
        "a hand-edited plan delta",
        lambda d: d["plans"][1]["changes"].update({"ppo.gamma": 0.5}),
        "plans[1].runs_sha256",
        "the lock was edited by hand; relock with `ablate lock ",
    ),
    (
        "a hand-edited arm",
        lambda d: d["plans"][0]["values"][1]["changes"].update({"ppo.gamma": 0.5}),
        "plans[0].runs_sha256",
        "the lock was edited by hand; relock with `ablate lock ",
    ),
    (
        "a hand-edited run",
        lambda d: d["plans"][1]["runs"][3].update(changes={"ppo.gamma": 0.5}),
        "plans[1].runs_sha256",
        "the lock was edited by hand; relock with `ablate lock ",
    ),
    (
        "a hand-edited seed",
        lambda d: d["plans"][0]["runs"][3].update(seed=7),
        "plans[0].runs_sha256",
        "the lock was edited by hand; relock with `ablate lock ",
    ),
    ("two runs swapped", _swap_runs, "plans[0].runs_sha256", "does not match the runs"),
    (
        "a renamed sweep (its run ids)",
        lambda d: d.update(sweep="other"),
        "plans[0].runs_sha256",
        "does not match the runs the lock gives",
    ),
    (
        "a delta that does not apply",
        lambda d: d["plans"][1]["changes"].update({"ppo.nope.x": 1}),
        "plans[1].changes",
        "'ppo.nope.x': the config has no field ppo.nope",
    ),
    (
        "a wrong analysis_hash",
        lambda d: d.update(analysis_hash="0" * 64),
        "analysis_hash",
        "does not match the analysis",
    ),
    ("an edited analysis", _edit_analysis, "analysis_hash", "does not match the analysis"),
    (
        "lock_version a string",
        lambda d: d.update(lock_version="2"),
        "lock_version",
        'must be an integer, got "2"',
    ),
    (
        "lock_version a float",
        lambda d: d.update(lock_version=2.0),
        "lock_version",
        "must be an integer, got 2.0",
    ),
    (
        "lock_version a boolean",
        lambda d: d.update(lock_version=True),
        "lock_version",
        "must be an integer, got true",
    ),
    ("lock_version missing", lambda d: d.pop("lock_version"), "lock_version", "is missing"),
    (
        "a newer lock",
        lambda d: d.update(lock_version=LOCK_VERSION + 1),
        "lock_version",
        f"{LOCK_VERSION + 1} was written by a newer ablate",
    ),
]


@pytest.mark.parametrize(
    ("edit", "field", "message"),
    [pytest.param(*case[1:], id=case[0]) for case in BROKEN_LOCKS],
)
def test_a_broken_lock_is_one_line_naming_the_field(
    locked: Path, edit: Edit, field: str, message: str
) -> None:
    lock = lock_path_for(locked)
    doc = json.loads(lock.read_text())
    edit(doc)
    lock.write_text(json.dumps(doc))
    before = tree(locked.parent)
    code, out, err = run_cli(["check", str(locked)])
    assert (code, out) == (2, "")
    assert err.startswith(f"ablate: error: {lock}: {field}: ") and err.count("\n") == 1, err
    assert message in err, err
    assert tree(locked.parent) == before


@pytest.mark.parametrize(
    ("text", "field", "message"),
    [
        ('"seed": 1, "seed": 2,', "plans[0].runs[0].seed", "is given twice in one JSON object"),
        ('"seed": NaN,', None, "is not valid JSON (NaN is not a number ablate writes)"),
        ('"seed": 1,,', None, "is not valid JSON (line "),
        ('"seed": 1, "x": ' + "[" * 100_000 + "]" * 100_000 + ",", None, "nests too deep"),
    ],
)
def test_duplicate_keys_and_bad_json_are_refused(
    locked: Path, text: str, field: str | None, message: str
) -> None:
    lock = lock_path_for(locked)
    lines = lock.read_text().splitlines(keepends=True)
    first_run = next(i for i, line in enumerate(lines) if line.lstrip().startswith('{"value"'))
    lines[first_run] = lines[first_run].replace('{"value"', "{" + text + ' "value"', 1)
    lock.write_text("".join(lines))
    code, out, err = run_cli(["check", str(locked)])
    where = f"{lock}: {field}: " if field else f"{lock}: "
    assert (code, out) == (2, "") and err.startswith(f"ablate: error: {where}"), err
    assert message in err and err.count("\n") == 1, err


@pytest.mark.parametrize("version", [1, 2])
def test_an_old_lock_asks_for_a_relock(locked: Path, version: int) -> None:
    lock = lock_path_for(locked)
    # version 1 held every run's whole config, version 2 each run's id and hash; nothing of
    # either is read
    doc = json.loads(lock.read_text())
    doc["lock_version"] = version
    lock.write_text(json.dumps(doc))
    code, out, err = run_cli(["check", str(locked)])
    assert (code, out) == (2, "")
    assert err == (
        f"ablate: error: {lock}: lock_version: {version} is an older lock format; this ablate "
        f"reads lock version {LOCK_VERSION}; relock with `ablate lock {locked}`\n"
    )


# --------------------------------------------------------------------------- the layout


@pytest.fixture
def schema_default() -> Iterator[Callable[[type[BaseModel], str, Any], None]]:
    """Sets a schema field's default as an edit of schema.py would; undone after the test."""
    saved: list[tuple[type[BaseModel], str, Any]] = []

    def set_default(model: type[BaseModel], name: str, value: Any) -> None:
        saved.append((model, name, model.model_fields[name]))
        changed = copy.copy(model.model_fields[name])
        changed.default = value
        model.model_fields[name] = changed
        model.model_rebuild(force=True)

    yield set_default
    for model, name, original in saved:
        model.model_fields[name] = original
    for model, _, _ in saved:  # inner models first: an outer one copies their schema
        model.model_rebuild(force=True)
    assert schema.RunSpec.model_validate({"ppo": {}}) == schema.RunSpec()


def _new_gamma_default(set_default: Callable[[type[BaseModel], str, Any], None]) -> None:
    set_default(schema.PPOSpec, "gamma", 0.98)
    set_default(schema.RunSpec, "ppo", schema.PPOSpec())  # the section's default instance


def test_a_changed_schema_default_is_named_per_field_and_per_run(
    locked: Path, schema_default: Callable[[type[BaseModel], str, Any], None]
) -> None:
    _new_gamma_default(schema_default)
    report = check_locks([locked])
    assert report.drift and len(report.runs) == 8
    for run in report.runs:  # every run of every budget, each naming the field
        fields = [(d.path, d.a, d.b) for d in run.differences]
        assert fields[0][0] == "run_id" and fields[1:] == [("ppo.gamma", 0.99, 0.98)], run


def test_a_relock_after_a_changed_default_changes_the_field_and_a_line_per_plan(
    locked: Path, schema_default: Callable[[type[BaseModel], str, Any], None]
) -> None:
    lock = lock_path_for(locked)
    before = lock.read_text().splitlines()
    _new_gamma_default(schema_default)
    lock_sweep(locked)
    after = lock.read_text().splitlines()
    diff = list(difflib.unified_diff(before, after, n=0, lineterm=""))[2:]
    removed = [line[1:] for line in diff if line.startswith("-")]
    added = [line[1:] for line in diff if line.startswith("+")]
    # the default once, in the base config; then each plan's runs_sha256 (no run line)
    assert len(removed) == len(added) == 1 + 2, diff
    assert [line.strip() for line in added if '"runs_sha256"' not in line] == ['"gamma": 0.98,']
    assert not check_locks([locked]).drift


def test_shipped_locks_are_compact_and_hold_no_location() -> None:
    def strings(data: Any) -> Iterator[str]:
        if isinstance(data, dict):
            for k, v in data.items():
                yield k
                yield from strings(v)
        elif isinstance(data, list):
            for v in data:
                yield from strings(v)
        elif isinstance(data, str):
            yield data

    locks = sorted(SWEEPS.glob("*.lock.json"))
    assert len(locks) == 6
    for lock in locks:
        text = lock.read_text()
        assert text.count("\n") <= 5000, lock
        assert json.loads(text)["lock_version"] == LOCK_VERSION
        paths = [
            s for s in strings(json.loads(text)) if s.startswith("/") or s in ("mjcf", "checkpoint")
        ]
        assert not paths, (lock, paths[:3])


@pytest.mark.slow
def test_the_g1_locks_do_not_depend_on_which_g1_model_the_machine_has(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The G1 sweeps and parents name the bundled mesh-free model; $ABLATE_G1_MJCF (the
    # original, another sha256) is never consulted: pointed at nothing, nothing drifts.
    monkeypatch.setenv(G1_MJCF_ENV, "/nonexistent/g1_23dof.xml")
    bundled = hashlib.sha256(BUNDLED_G1.read_bytes()).hexdigest()
    for name in ("critic_only_g1", "critic_only_g1_walk"):
        doc = json.loads((SWEEPS / f"{name}.lock.json").read_text())
        assert doc["base"]["robot"]["mjcf_sha256"] == bundled
        assert doc["parent_base"]["robot"]["mjcf_sha256"] == bundled
    assert not check_locks([SWEEPS / "critic_only_g1_walk.yaml"]).drift
