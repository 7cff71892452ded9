"""Reading a sweep's run directories and refusing comparisons the records do not support.

A report compares arms only when the records prove the comparison is clean: every pair
of runs differs in nothing but the varied field (and the seed), all runs were evaluated
under one protocol, with one budget and one seed set, and every arm has at least
``MIN_RUNS_PER_ARM`` done and evaluated runs. Anything else is a :class:`UserError`
naming the runs and fields, so nothing is written.

No torch, no mujoco.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.rundir.binding import verified_eval
from ablate.rundir.protocol import protocol_hash
from ablate.rundir.verify import state_of
from ablate.spec.record import RunRecord, read_record
from ablate.spec.stage import binding_problem, pending_stage, stage_transfer_of, waiting_line

MIN_RUNS_PER_ARM = 3


@dataclass(frozen=True)
class RunData:
    """One run of a sweep, as the report sees it."""

    run_id: str
    dir: RunDir
    record: RunRecord
    config: dict[str, Any]  # record.config as JSON
    seed: int | None
    arm: str  # the varied value, as text
    state: str | None
    eval: dict[str, Any] | None

    @property
    def done_and_evaluated(self) -> bool:
        return self.state == "done" and self.eval is not None


@dataclass(frozen=True)
class SweepData:
    name: str
    path: Path
    varied: str
    arms: tuple[str, ...]  # baseline first
    runs: tuple[RunData, ...]  # done and evaluated: the compared runs
    skipped: tuple[tuple[str, str, str], ...] = field(
        default=()
    )  # (run_id, arm, why) of runs not compared
    # parent config hash -> the checkpoint sha256s its done children were bound to
    parent_weights: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def arm_runs(self, arm: str) -> list[RunData]:
        return sorted(
            (r for r in self.runs if r.arm == arm), key=lambda r: (r.seed is None, r.seed, r.run_id)
        )


def _arm_label(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True)


def record_differences(a: RunRecord, b: RunRecord) -> list[str]:
    """Dotted paths where two records differ, by the spec's diff rule (``ablate diff``).

    Config and provenance (git state, package versions) count; ``derived`` does not (it is
    computed from the rest: a unified critic has another parameter count by construction).
    """
    from ablate.spec.diff import diff_records

    return [d.path for d in diff_records(a, b).differences]


def read_sweep(
    records: Path, sweep: str, *, baseline: str | None = None, pool_parent_weights: bool = False
) -> SweepData:
    """Read every run under ``records/sweep``; check the comparison; baseline arm first.

    ``pool_parent_weights``: the analysis pre-registered pooling children bound to different
    checkpoints of one parent config (``SweepData.parent_weights`` lists them).
    """
    root = Path(records) / sweep
    if not root.is_dir():
        raise UserError(f"no sweep {sweep!r} under {records} (expected a folder {root})")
    dirs = sorted(p for p in root.iterdir() if p.is_dir() and (p / "record.json").exists())
    if not dirs:
        raise UserError(
            "holds no run records (no */record.json); plan or launch the sweep first",
            file=str(root),
        )
    runs: list[RunData] = []
    varied: set[str] = set()
    for d in dirs:
        run = RunDir(d)
        rec = read_record(run.record)  # verifies the hash, and that the labels follow from it
        if rec.run is None or rec.run.varied is None:
            raise UserError(
                "names no varied field (run.varied); it was not planned from a sweep",
                file=str(run.record),
            )
        # Every artifact is verified before use: a run that says done but whose files fail
        # their hashes, and an eval.json not bound to this run, refuse the report.
        verdict = state_of(run)
        if verdict.state == "corrupt":
            raise UserError(
                f"does not verify: {verdict.problem}; relaunch the sweep to rerun it",
                file=str(run.path),
            )
        if verdict.state == "unreadable":  # what it holds is unknown: no report without it
            raise UserError(f"cannot be verified: {verdict.problem}", file=str(run.path))
        varied.add(rec.run.varied.path)
        runs.append(
            RunData(
                run_id=rec.run.run_id,
                dir=run,
                record=rec,
                config=rec.config.model_dump(mode="json"),
                seed=rec.config.seed,
                arm=_arm_label(rec.run.varied.value),
                state=verdict.state,
                eval=verified_eval(run, verdict) if verdict.ok else None,
            )
        )
    if len(varied) != 1:
        raise UserError(
            f"runs vary different fields ({', '.join(sorted(varied))}); a report compares one",
            file=str(root),
        )
    parent_weights = check_parent_weights(Path(records), runs, root, pool=pool_parent_weights)
    varied_path = varied.pop()
    arms = _arm_order([r.arm for r in runs], baseline, root)
    compared = [r for r in runs if r.done_and_evaluated]
    if not any(r.state == "done" for r in runs):
        waiting = next((r for r in runs if pending_stage(r.record.config) is not None), None)
        if waiting is not None:  # nothing can have run: the children wait for their parent
            t = pending_stage(waiting.record.config)
            assert t is not None
            raise UserError(
                f"no run is done: {waiting.run_id} {waiting_line(Path(records), waiting.record, t)}",
                file=str(root),
            )
    skipped = [
        (
            r.run_id,
            r.arm,
            f"state {r.state or 'unknown'}"
            if r.state != "done"
            else "not evaluated (no eval.json)",
        )
        for r in runs
        if not r.done_and_evaluated
    ]
    data = SweepData(
        sweep, root, varied_path, arms, tuple(compared), tuple(skipped), parent_weights
    )
    check_comparable(data)
    return data


def check_parent_weights(
    records: Path, runs: Sequence[RunData], root: Path, *, pool: bool = False
) -> dict[str, tuple[str, ...]]:
    """Refuse to pool children trained from different parent weights (UserError), unless
    ``pool`` (the analysis's ``pool_parent_weights``); returns parent config hash -> the
    checkpoint sha256s its done children were bound to.

    A stage transfer's checkpoint sha256 is outside the config hash (docs/record.md,
    "Stages"), so two children of one parent config can have started from other bytes: a
    parent retrained, or trained on another machine, and children copied together. Done
    children must be bound to one checkpoint, the one their parent's folder holds now.
    """
    done = [r for r in runs if r.state == "done"]
    bound: dict[str, dict[str, RunData]] = {}  # parent config hash -> sha256 -> first run
    for r in done:
        t = stage_transfer_of(r.record.config)
        if t is not None and t.parent is not None and t.checkpoint_sha256 is not None:
            bound.setdefault(t.parent, {}).setdefault(t.checkpoint_sha256, r)
    weights = {parent: tuple(sorted(by_sha)) for parent, by_sha in bound.items()}
    if pool:
        return weights
    for parent, by_sha in bound.items():
        if len(by_sha) > 1:
            (sha_a, a), (sha_b, b) = list(by_sha.items())[:2]
            raise UserError(
                f"runs {a.run_id} and {b.run_id} were trained from different weights of one "
                f"parent config {parent[:12]} (checkpoint sha256 {sha_a[:12]} vs {sha_b[:12]}): "
                "children of a parent retrained or trained elsewhere are not one condition; a "
                "report pools the children of one parent checkpoint (unless the sweep's "
                "analysis sets pool_parent_weights: true before its runs)",
                file=str(root),
            )
    for r in done:
        problem = binding_problem(records, r.record)
        if problem is not None:
            raise UserError(
                f"{problem}; relaunch its children from the parent as it is (remove their run "
                "dirs), or restore the parent that trained them",
                file=str(r.dir.path),
            )
    return weights


def _arm_order(labels: Sequence[str], baseline: str | None, root: Path) -> tuple[str, ...]:
    arms: list[str] = []
    for a in labels:  # run directories are read in sorted order: the planner's order
        if a not in arms:
            arms.append(a)
    if baseline is not None:
        if baseline not in arms:
            raise UserError(
                f"baseline {baseline!r} is not an arm of this sweep; arms: {', '.join(arms)}",
                file=str(root),
            )
        arms.remove(baseline)
        arms.insert(0, baseline)
    if len(arms) < 2:
        raise UserError(
            f"has one arm only ({arms[0]}); a report compares two or more", file=str(root)
        )
    return tuple(arms)


def check_comparable(sweep: SweepData) -> None:
    """Refuse (UserError) unless the compared runs satisfy every rule of a clean comparison."""
    where = str(sweep.path)
    for arm in sweep.arms:
        n = len(sweep.arm_runs(arm))
        if n < MIN_RUNS_PER_ARM:
            missing = [f"{rid} ({why})" for rid, a, why in sweep.skipped if a == arm]
            extra = f"; not compared: {', '.join(missing)}" if missing else ""
            raise UserError(
                f"arm {sweep.varied}={arm} has {n} done and evaluated runs; a report needs at least "
                f"{MIN_RUNS_PER_ARM} per arm{extra}",
                file=where,
            )
    runs = list(sweep.runs)
    # The diff rule, pair by pair: only the varied field (and the seed) may differ.
    for i, a in enumerate(runs):
        for b in runs[i + 1 :]:
            diffs = [
                p for p in record_differences(a.record, b.record) if p not in ("seed", sweep.varied)
            ]
            if diffs:
                shown = ", ".join(diffs[:8]) + (
                    f" and {len(diffs) - 8} more" if len(diffs) > 8 else ""
                )
                raise UserError(
                    f"runs {a.run_id} and {b.run_id} differ in {shown}, not only in {sweep.varied}; "
                    f"`ablate diff` shows every field",
                    file=where,
                )
    budgets = {json.dumps(r.config["budget"], sort_keys=True) for r in runs}
    if len(budgets) > 1:
        raise UserError(
            f"runs have {len(budgets)} different budgets; a report compares one budget", file=where
        )
    for r in runs:
        expected = protocol_hash(r.config["evaluation"])
        got = r.eval.get("protocol_hash") if r.eval else None
        if got != expected:
            raise UserError(
                f"was evaluated under protocol {str(got)[:12]}, not the record's evaluation protocol "
                f"{expected[:12]}; rerun `ablate eval`",
                file=str(r.dir.eval_json),
            )
    hashes = {r.eval["protocol_hash"] for r in runs if r.eval}
    if len(hashes) > 1:
        raise UserError(
            f"runs were evaluated under {len(hashes)} different protocols; a report needs one",
            file=where,
        )
    sequences = {str(r.eval.get("target_sequence_sha256")) for r in runs if r.eval}
    if len(sequences) > 1:
        raise UserError(
            f"runs met {len(sequences)} different target sequences under one protocol "
            "(target_sequence_sha256 differs: the env's target sampling changed between evaluations); "
            "rerun `ablate eval` on every run",
            file=where,
        )
    seed_sets = {
        arm: sorted(r.seed for r in sweep.arm_runs(arm) if r.seed is not None) for arm in sweep.arms
    }
    if any(r.seed is None for r in runs):
        raise UserError(
            "a compared run has no seed (seed: null); unseeded runs cannot be compared", file=where
        )
    first = sweep.arms[0]
    for arm, seeds in seed_sets.items():
        if seeds != seed_sets[first]:
            raise UserError(
                f"arms use different seeds ({first}: {seed_sets[first]}, {arm}: {seeds}); "
                "a report needs one seed set",
                file=where,
            )
