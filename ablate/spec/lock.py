"""Locks: the resolved configs of every planned run, frozen beside the sweep; drift checks.

``<sweep>.lock.json`` holds, for the unbudgeted plan and each named budget, every run's
id, seed, varied value, config hash and full resolved config (provenance is left out: a
lock pins what runs, not when or where it was planned), and the sweep's pre-registered
``analysis`` with its hash. ``check_locks`` re-plans with the
current code and reports every field that no longer matches; a changed default in the
code is drift as much as an edited sweep is.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import atomic_write_text
from ablate.spec.analysis import analysis_hash
from ablate.spec.diff import Difference, compare_data
from ablate.spec.loading import read_json_file
from ablate.spec.paths import ABSENT
from ablate.spec.record import canonical_json, config_hash, hashed_view, read_record
from ablate.spec.sweep import NO_BUDGET, Plan, Sweep, load_sweep, plan_sweep

LOCK_VERSION = 1
LOCK_SUFFIX = ".lock.json"


def lock_path_for(sweep_path: Path) -> Path:
    """``sweeps/critic_only.yaml`` -> ``sweeps/critic_only.lock.json``."""
    return sweep_path.with_name(sweep_path.stem + LOCK_SUFFIX)


def _plan_entry(plan: Plan) -> dict[str, Any]:
    entry: dict[str, Any] = {}
    if (
        plan.parent is not None
    ):  # a parent stage is locked like a run (its sha256 is not: docs/record.md)
        entry["parent"] = {
            "run_id": plan.parent.run_id,
            "config_hash": plan.parent.config_hash,
            "config": plan.parent.record.config.model_dump(mode="json"),
        }
    return entry | {
        "budget": plan.budget,
        "runs": [
            {
                "run_id": r.run_id,
                "seed": r.seed,
                "value": r.value,
                "config_hash": r.config_hash,
                "config": r.record.config.model_dump(mode="json"),
            }
            for r in plan.runs
        ],
    }


def _current_plans(sweep_path: Path) -> tuple[Sweep, list[Plan]]:
    sweep = load_sweep(sweep_path)
    names: list[str] = [NO_BUDGET, *sweep.budgets]
    return sweep, [plan_sweep(sweep, budget=name) for name in names]


def lock_document(sweep_path: Path) -> dict[str, Any]:
    sweep, plans = _current_plans(sweep_path)
    return {
        "lock_version": LOCK_VERSION,
        "sweep": sweep.name,
        "sweep_file": sweep_path.name,
        # The pre-registered analysis: editing it after the lock is drift like a config change.
        "analysis": sweep.analysis.model_dump(mode="json"),
        "analysis_hash": analysis_hash(sweep.analysis),
        "plans": [_plan_entry(p) for p in plans],
    }


def lock_sweep(path: Path) -> Path:
    """Plan every budget of the sweep at ``path`` and write its lock atomically; returns the lock path."""
    path = Path(path)
    doc = lock_document(path)
    out = lock_path_for(path)
    atomic_write_text(out, json.dumps(doc, indent=1, sort_keys=True, allow_nan=False) + "\n")
    return out


@dataclass(frozen=True)
class RunDrift:
    run_id: str
    sweep: str
    budget: str | None
    differences: list[Difference]

    def to_json(self) -> dict[str, Any]:
        return {
            "run_id": self.run_id,
            "sweep": self.sweep,
            "budget": self.budget,
            "differences": [d.to_json("locked", "current") for d in self.differences],
        }


@dataclass(frozen=True)
class RecordCheck:
    path: str
    ok: bool
    error: str | None = None


@dataclass(frozen=True)
class DriftReport:
    runs: list[RunDrift]
    records: list[RecordCheck] = field(default_factory=list)
    locks: list[str] = field(default_factory=list)
    analysis: list[RunDrift] = field(default_factory=list)  # one ``(analysis)`` entry per sweep

    @property
    def drift(self) -> bool:
        return (
            any(r.differences for r in self.runs)
            or any(r.differences for r in self.analysis)
            or any(not r.ok for r in self.records)
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "drift": self.drift,
            "locks": list(self.locks),
            "runs": [r.to_json() for r in self.runs],
            "analysis": [r.to_json() for r in self.analysis],
            "records": [{"path": r.path, "ok": r.ok, "error": r.error} for r in self.records],
        }


def _read_lock(lock: Path) -> dict[str, Any]:
    doc = read_json_file(lock, what="lock file", hint="relock it")
    if not isinstance(doc, dict) or doc.get("lock_version") != LOCK_VERSION or "plans" not in doc:
        raise UserError(
            f"is not an ablate lock (version {LOCK_VERSION}); relock it", file=str(lock)
        )
    for pi, plan in enumerate(doc["plans"]):
        parent = plan.get("parent")
        if parent is not None and config_hash(parent["config"]) != parent["config_hash"]:
            raise UserError(
                "config does not match its config_hash: the lock was edited by hand; "
                "relock with `ablate lock`",
                file=str(lock),
                field=f"plans[{pi}].parent",
            )
        for ri, run in enumerate(plan["runs"]):
            if config_hash(run["config"]) != run["config_hash"]:
                raise UserError(
                    "config does not match its config_hash: the lock was edited by hand; "
                    "relock with `ablate lock`",
                    file=str(lock),
                    field=f"plans[{pi}].runs[{ri}]",
                )
    return doc


def _strip_location(config: dict[str, Any]) -> dict[str, Any]:
    # what the hash covers: no locations, no sha256 of a stage's checkpoint (bound at launch)
    return hashed_view(config)


PARENT_KEY = "(parent stage)"


def _run_key(budget: str | None, value: Any, seed: int | None) -> str:
    return canonical_json([budget, value, seed])


def _sweep_and_lock(path: Path) -> tuple[Path, Path]:
    if path.name.endswith(LOCK_SUFFIX):
        lock = path
        sweep = path.with_name(path.name[: -len(LOCK_SUFFIX)] + ".yaml")
    else:
        sweep, lock = path, lock_path_for(path)
    if not lock.exists():
        raise UserError(
            f"has no lock ({lock}); write one with `ablate lock {sweep}`", file=str(sweep)
        )
    return sweep, lock


def check_locks(paths: Sequence[Path], *, records_dir: Path | None = None) -> DriftReport:
    """Re-plan each sweep (a sweep YAML or its lock path) and compare with its lock.

    ``records_dir``: also verify the hash of every record.json under it. The report has a
    ``RunDrift`` per locked or current run (empty ``differences`` when it matches).
    """
    runs: list[RunDrift] = []
    analysis: list[RunDrift] = []
    locks: list[str] = []
    for p in paths:
        sweep_path, lock = _sweep_and_lock(Path(p))
        locks.append(str(lock))
        doc = _read_lock(lock)
        sweep, plans = _current_plans(sweep_path)
        name = sweep.name
        analysis.append(_analysis_drift(doc, sweep))
        current: dict[str, tuple[str, dict[str, Any], str | None]] = {}
        for plan in plans:
            if plan.parent is not None:
                current[_run_key(plan.budget, PARENT_KEY, None)] = (
                    plan.parent.run_id,
                    plan.parent.record.config.model_dump(mode="json"),
                    plan.budget,
                )
            for r in plan.runs:
                current[_run_key(plan.budget, r.value, r.seed)] = (
                    r.run_id,
                    r.record.config.model_dump(mode="json"),
                    plan.budget,
                )
        locked: dict[str, tuple[str, dict[str, Any], str | None]] = {}
        for plan_doc in doc["plans"]:
            if "parent" in plan_doc:
                p = plan_doc["parent"]
                key = _run_key(plan_doc["budget"], PARENT_KEY, None)
                locked[key] = (p["run_id"], p["config"], plan_doc["budget"])
            for r in plan_doc["runs"]:
                locked[_run_key(plan_doc["budget"], r["value"], r["seed"])] = (
                    r["run_id"],
                    r["config"],
                    plan_doc["budget"],
                )
        for key in list(locked) + [k for k in current if k not in locked]:
            if key not in current:
                run_id, _, budget = locked[key]
                diffs = [Difference("(run)", run_id, ABSENT)]
            elif key not in locked:
                run_id, _, budget = current[key]
                diffs = [Difference("(run)", ABSENT, run_id)]
            else:
                run_id, lconf, budget = locked[key]
                cur_id, cconf, _ = current[key]
                diffs = compare_data(_strip_location(lconf), _strip_location(cconf))
                if cur_id != run_id:
                    diffs.insert(0, Difference("run_id", run_id, cur_id))
            runs.append(RunDrift(run_id=run_id, sweep=name, budget=budget, differences=diffs))
    records: list[RecordCheck] = []
    if records_dir is not None:
        for rec in sorted(Path(records_dir).glob("*/*/record.json")):
            try:
                read_record(rec)
                records.append(RecordCheck(str(rec), True))
            except UserError as err:
                records.append(RecordCheck(str(rec), False, str(err)))
    return DriftReport(runs=runs, records=records, locks=locks, analysis=analysis)


ANALYSIS_ENTRY = "(analysis)"


def _analysis_drift(doc: dict[str, Any], sweep: Sweep) -> RunDrift:
    """The lock's analysis against the sweep's, as one entry named ``(analysis)``."""
    current = sweep.analysis.model_dump(mode="json")
    locked = doc.get("analysis", ABSENT)
    if locked is ABSENT:
        diffs = [Difference("analysis", ABSENT, current)]
    else:
        diffs = [Difference(f"analysis.{d.path}", d.a, d.b) for d in compare_data(locked, current)]
    return RunDrift(run_id=ANALYSIS_ENTRY, sweep=sweep.name, budget=None, differences=diffs)


def default_locked_sweeps(sweeps_dir: Path) -> list[Path]:
    """Every sweep YAML under ``sweeps_dir`` that has a lock beside it."""
    return sorted(p for p in Path(sweeps_dir).rglob("*.yaml") if lock_path_for(p).exists())
