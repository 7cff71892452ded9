"""Locks: the resolved configs of every planned run, frozen beside the sweep; drift checks.

``<sweep>.lock.json`` holds, for the unbudgeted plan and each named budget, every run's
seed and varied value, and its resolved config as a delta of one base config, with one
sha256 over the plan's run ids and config hashes (:mod:`ablate.spec.lockfile`: the
format), each plan's parent stage likewise, and the sweep's pre-registered ``analysis``
with its hash. Provenance and locations are left
out: a lock pins what runs, not when, where or on which machine it was planned.
``check_locks`` re-plans with the current code and reports every field of every run that
no longer matches; a changed default in the code is drift as much as an edited sweep is.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import atomic_write_text
from ablate.spec.analysis import analysis_hash
from ablate.spec.delta import config_delta
from ablate.spec.diff import Difference, compare_data
from ablate.spec.lockfile import LOCK_VERSION, PARENT, read_lock, render_lock, runs_sha256
from ablate.spec.paths import ABSENT
from ablate.spec.record import canonical_json, hashed_view, read_record
from ablate.spec.schema import RunConfig
from ablate.spec.sweep import NO_BUDGET, Plan, Sweep, load_sweep, plan_sweep

LOCK_SUFFIX = ".lock.json"

__all__ = [
    "LOCK_VERSION",
    "LOCK_SUFFIX",
    "lock_path_for",
    "lock_document",
    "lock_sweep",
    "check_locks",
    "default_locked_sweeps",
    "DriftReport",
    "RunDrift",
    "RecordCheck",
]


def lock_path_for(sweep_path: Path) -> Path:
    """``sweeps/critic_only.yaml`` -> ``sweeps/critic_only.lock.json``."""
    return sweep_path.with_name(sweep_path.stem + LOCK_SUFFIX)


def _sorted(data: Any) -> Any:
    if isinstance(data, dict):
        return {k: _sorted(data[k]) for k in sorted(data)}
    if isinstance(data, list):
        return [_sorted(v) for v in data]
    return data


def _view(config: RunConfig) -> dict[str, Any]:
    """What a lock holds of a config: its hashed view (no locations), keys sorted."""
    return _sorted(hashed_view(config.model_dump(mode="json")))


def _delta(base: dict[str, Any], other: dict[str, Any]) -> dict[str, Any]:
    changes, removed = config_delta(base, other)
    return {"changes": changes, "removed": removed}


def _plan_entry(
    plan: Plan, base: dict[str, Any], parent_base: dict[str, Any] | None
) -> dict[str, Any]:
    first = _view(plan.runs[0].record.config)
    parent = None
    if plan.parent is not None and parent_base is not None:
        parent = {
            "config_hash": plan.parent.config_hash,
            **_delta(parent_base, _view(plan.parent.record.config)),
        }
    arms: dict[str, dict[str, Any]] = {}
    values = []
    runs = []
    for r in plan.runs:
        config = _view(r.record.config)
        key = canonical_json(r.value)
        if key not in arms:
            arms[key] = config
            values.append({"value": r.value, **_delta(first, config)})
        run: dict[str, Any] = {"value": r.value, "seed": r.seed}
        # a run is its arm's config with its own seed; anything else it changes is its own
        changes, removed = config_delta(dict(arms[key], seed=r.seed), config)
        if changes:
            run["changes"] = changes
        if removed:
            run["removed"] = removed
        runs.append(run)
    return {
        "budget": plan.budget,
        **_delta(base, first),
        "parent": parent,
        "values": values,
        "runs_sha256": runs_sha256([(r.run_id, r.config_hash) for r in plan.runs]),
        "runs": runs,
    }


def _current_plans(sweep_path: Path) -> tuple[Sweep, list[Plan]]:
    sweep = load_sweep(sweep_path)
    names: list[str] = [NO_BUDGET, *sweep.budgets]
    return sweep, [plan_sweep(sweep, budget=name) for name in names]


def lock_document(sweep_path: Path) -> dict[str, Any]:
    """The lock of the sweep at ``sweep_path`` as JSON data (the layout: ablate.spec.lockfile)."""
    sweep, plans = _current_plans(sweep_path)
    base = _view(plans[0].runs[0].record.config)
    parents = [p.parent for p in plans if p.parent is not None]
    parent_base = _view(parents[0].record.config) if parents else None
    return {
        "lock_version": LOCK_VERSION,
        "sweep": sweep.name,
        "sweep_file": sweep_path.name,
        # The pre-registered analysis: editing it after the lock is drift like a config change.
        "analysis_hash": analysis_hash(sweep.analysis),
        "analysis": _sorted(sweep.analysis.model_dump(mode="json")),
        "plans": [_plan_entry(p, base, parent_base) for p in plans],
        "parent_base": parent_base,
        "base": base,
    }


def lock_sweep(path: Path) -> Path:
    """Plan every budget of the sweep at ``path`` and write its lock atomically; returns the lock path."""
    path = Path(path)
    doc = lock_document(path)
    out = lock_path_for(path)
    atomic_write_text(out, render_lock(doc))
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


def _current_entries(plans: list[Plan]) -> dict[str, tuple[str, dict[str, Any], str | None]]:
    current: dict[str, tuple[str, dict[str, Any], str | None]] = {}
    for plan in plans:
        if plan.parent is not None:
            current[_run_key(plan.budget, PARENT_KEY, None)] = (
                plan.parent.run_id,
                _view(plan.parent.record.config),
                plan.budget,
            )
        for r in plan.runs:
            current[_run_key(plan.budget, r.value, r.seed)] = (
                r.run_id,
                _view(r.record.config),
                plan.budget,
            )
    return current


def check_locks(paths: Sequence[Path], *, records_dir: Path | None = None) -> DriftReport:
    """Re-plan each sweep (a sweep YAML or its lock path) and compare with its lock.

    ``records_dir``: also verify the hash of every record.json under it. The report has a
    ``RunDrift`` per locked or current run (empty ``differences`` when it matches). A lock
    that cannot be read as one (version, schema, a hash that does not match) is a
    ``UserError`` naming the lock and the field.
    """
    runs: list[RunDrift] = []
    analysis: list[RunDrift] = []
    locks: list[str] = []
    for p in paths:
        sweep_path, lock_file = _sweep_and_lock(Path(p))
        locks.append(str(lock_file))
        lock, entries = read_lock(lock_file, sweep_path=sweep_path)
        sweep, plans = _current_plans(sweep_path)
        name = sweep.name
        analysis.append(_analysis_drift(lock.analysis, sweep))
        current = _current_entries(plans)
        locked: dict[str, tuple[str, dict[str, Any], str | None]] = {}
        for e in entries:
            value = PARENT_KEY if e.value is PARENT else e.value
            locked[_run_key(e.budget, value, e.seed)] = (e.run_id, e.config, e.budget)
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
                diffs = compare_data(lconf, cconf)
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


def _analysis_drift(locked: dict[str, Any], sweep: Sweep) -> RunDrift:
    """The lock's analysis against the sweep's, as one entry named ``(analysis)``."""
    current = sweep.analysis.model_dump(mode="json")
    diffs = [Difference(f"analysis.{d.path}", d.a, d.b) for d in compare_data(locked, current)]
    return RunDrift(run_id=ANALYSIS_ENTRY, sweep=sweep.name, budget=None, differences=diffs)


def default_locked_sweeps(sweeps_dir: Path) -> list[Path]:
    """Every sweep YAML under ``sweeps_dir`` that has a lock beside it."""
    return sorted(p for p in Path(sweeps_dir).rglob("*.yaml") if lock_path_for(p).exists())
