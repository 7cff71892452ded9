"""``ablate launch``: freeze a sweep's records, then run what is missing on a pool or on Ray.

Order of events, each a guarantee:

1. plan the sweep and refuse before writing anything: lock drift (exit 2 with the
   field diff), a dirty git tree (exit 2, unless ``allow_dirty``; the records' provenance
   then says dirty);
2. materialise every planned record (``record.json`` + ``status.json`` planned), so every
   run is frozen before any starts, and journal the sweep's analysis and its design's
   feasibility (``analysis_journal.json``, :mod:`ablate.rundir.analysis_journal`); a run
   whose record on disk does not verify (tampered, another config, a link) fails alone,
   with one line, and nothing of it is written, unless ``all_or_nothing`` refuses the
   whole launch for it;
3. run each run that is not verified done (:func:`ablate.rundir.verify.verify_done`: a
   ``done`` whose files fail their hashes is corrupt and rerun), at most ``workers`` at
   once; a run another launch holds is waited for, never run twice; a failed run is left
   failed unless ``retry_failed``;
   a run whose config hash is done and verified elsewhere in the records dir is reused,
   not trained (``ablate.run.reuse``);
4. summarise: exit 0 when every run is done, 1 otherwise.

A sweep whose every run is already done and verified is summarised without writing
anything (no lock, no journal entry), so it relaunches on a read-only records dir; a
filesystem fault while the records are first written removes what this launch created.

A sweep with a parent stage runs in two stages: the parent first (reused when done), then,
once its final checkpoint exists and verifies, the children's records are written with its
sha256 bound and the children run. A parent that fails, or whose checkpoint no longer has
the sha256 its trainer recorded, stops the children with one line naming it.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from filelock import FileLock

from ablate.errors import UserError
from ablate.io import (
    RunDir,
    check_records_dir,
    check_writable,
    make_dirs,
    peek_json,
    undone_on_fault,
)
from ablate.run.finished import MODEL_FIELDS, done_without_model
from ablate.run.journal import busy_elsewhere
from ablate.run.pools import Backend, Pool, default_workers, open_pool
from ablate.run.progress import (
    PARENTS_NOTE,
    LiveView,
    one_line,
    sweep_progress,
)
from ablate.run.refusals import refuse_dirty, refuse_drift, refused_records
from ablate.run.reuse import reuse
from ablate.run.worker import RunOutcome
from ablate.rundir.analysis_journal import Design
from ablate.rundir.verify import state_of
from ablate.spec.stage import PARENTS_DIR


@dataclass
class LaunchOptions:
    """Every knob of ``ablate launch``; the CLI maps its flags one to one."""

    sweep: Path = Path("sweeps/critic_only.yaml")
    seeds: int | None = None
    budget: str | None = None
    sets: tuple[str, ...] = ()
    backend: Backend = "local"
    workers: int | None = None
    address: str | None = None
    records: Path = Path("run_records")
    retry_failed: bool = False
    allow_dirty: bool = False
    quiet: bool = False
    all_or_nothing: bool = False
    # Told the plan once the refusals have passed, before anything is written or started
    # (the CLI prints the estimated wall time there and may ask to go on).
    before_start: Callable[[Any], None] | None = None
    # The design the analysis journal records, computed from the plan by the report's
    # statistics (ablate.report.preregistration.plan_feasibility), which sit above the
    # launch; a launch that writes records needs it.
    design: Callable[[Any], Design] | None = None


@dataclass
class RunSummary:
    """``result``: done/failed (trained here), reused (a donor's or another sweep's training),
    already_done, already_failed, blocked (its parent stage did not give a checkpoint)."""

    run_id: str
    state: str
    result: str
    reason: str | None = None
    train_seconds: float | None = None
    worker_seconds: float | None = None


@dataclass
class LaunchSummary:
    """What a launch did. ``ran`` are the runs this launch trained, ``done``/``failed`` the end states."""

    sweep: str
    records: Path
    backend: Backend
    workers: int
    runs: list[RunSummary] = field(default_factory=list)
    wall_s: float = 0.0
    blocked_by: str | None = None  # one line: the parent that stopped the children

    @property
    def done(self) -> list[RunSummary]:
        return [r for r in self.runs if r.state == "done"]

    @property
    def failed(self) -> list[RunSummary]:
        return [r for r in self.runs if r.state != "done"]

    @property
    def ran(self) -> list[RunSummary]:
        return [r for r in self.runs if r.result in ("done", "failed")]

    @property
    def exit_code(self) -> int:
        return 0 if not self.failed else 1

    def to_json(self) -> dict[str, Any]:
        return {
            "sweep": self.sweep,
            "records": str(self.records),
            "backend": self.backend,
            "workers": self.workers,
            "total": len(self.runs),
            "done": len(self.done),
            "failed": len(self.failed),
            "ran": len(self.ran),
            "wall_s": self.wall_s,
            "blocked_by": self.blocked_by,
            "runs": [vars(r) for r in self.runs],
        }

    def text(self) -> str:
        reused = sum(r.result == "reused" for r in self.runs)
        already = len(self.done) - sum(r.result in ("done", "reused") for r in self.runs)
        lines = [
            f"sweep {self.sweep}: {len(self.done)}/{len(self.runs)} done "
            f"({len(self.ran)} ran here, {reused} reused, {already} already done or done elsewhere) "
            f"in {self.wall_s:.1f} s on {self.backend} with {self.workers} workers"
        ]
        if self.blocked_by:
            n = sum(r.result == "blocked" for r in self.runs)
            lines.append(f"  blocked: {self.blocked_by}; its {n} children were not started")
        listed = 0
        for r in self.failed:
            is_parent = r.run_id.startswith(PARENTS_DIR + "/")
            if r.result == "blocked" or (is_parent and self.blocked_by):
                continue  # the blocked line above names the parent, its reason and traceback
            where = self.records / r.run_id if is_parent else self.records / self.sweep / r.run_id
            lines.append(f"  failed {r.run_id}: {r.reason or r.state}  ({where / 'traceback.txt'})")
            listed += 1
        if listed or any(r.state == "failed" for r in self.failed):
            lines.append("  rerun with --retry-failed to run the failed ones again")
        return "\n".join(lines)


# --------------------------------------------------------------------------- refusals


# --------------------------------------------------------------------------- the launch


@dataclass
class Prepared:
    """A planned, materialised launch: the parent stage's run dir (if any), then the runs."""

    sweep: str
    plan: Any  # ablate.spec.sweep.Plan (imported lazily), less the refused runs
    parent: RunDir | None
    runs: list[RunDir]
    refused: dict[str, str] = field(default_factory=dict)
    #: every planned run (the parent stage's too) was done and verified before anything was
    #: written: nothing is materialised, journalled, locked or run
    settled: bool = False

    @property
    def shown(self) -> list[RunDir]:
        return ([self.parent] if self.parent else []) + self.runs


def prepare(options: LaunchOptions, *, planned: Callable[[int], None] | None = None) -> Prepared:
    """Plan, refuse, materialise. The children of a parent not yet trained get their records
    later (:func:`bind_children`); ``Prepared.refused``: the runs refused for their files on
    disk (run id -> one line; nothing of them written).

    ``planned(n)`` is told, once the refusals have passed and before anything is written,
    how many runs may need a worker (to start workers, or to join a Ray cluster, early).
    """
    from ablate.spec import sweep as sweep_mod

    sweep = sweep_mod.load_sweep(options.sweep)
    try:
        plan = sweep_mod.plan_sweep(
            sweep, seeds=options.seeds, budget=options.budget, sets=options.sets
        )
    except UserError as err:
        if err.field not in MODEL_FIELDS:
            raise
        # Resolving needs the robot model; a sweep with nothing left to do does not.
        done = done_without_model(
            sweep,
            records=options.records,
            seeds=options.seeds,
            budget=options.budget,
            sets=options.sets,
        )
        if done is None:
            raise
        # every run is done: no parent stage to run, no plan to bind children with
        return Prepared(sweep.name, None, None, done, {}, settled=True)
    refuse_drift(options.sweep)
    refuse_dirty(options.allow_dirty)
    refused = refused_records(plan, options.records)
    if refused and options.all_or_nothing:
        run_id, why = next(iter(refused.items()))
        more = f" (and {len(refused) - 1} more runs)" if len(refused) > 1 else ""
        raise UserError(f"{why}{more}; --all-or-nothing: nothing was launched")
    if options.before_start is not None:
        options.before_start(plan)
    if planned is not None:
        root = options.records / sweep.name
        settled = {"done"} if options.retry_failed else {"done", "failed"}
        dirs = [RunDir(root / r.run_id) for r in plan.runs]
        if plan.parent is not None:
            dirs.append(plan.parent.run_dir(options.records))
        states = [d.read_status_lenient().state for d in dirs]
        planned(sum(state not in settled for state in states) - len(refused))
    sweep_dir = options.records / sweep.name
    parent = plan.parent.run_dir(options.records) if plan.parent is not None else None
    runs = [RunDir(sweep_dir / r.run_id) for r in plan.runs]
    every = [*runs, *filter(None, [parent])]
    # status.json first (cheap); the files' hashes only when every one says done
    if (
        not refused
        and all(r.read_status_lenient().state == "done" for r in every)
        and all(state_of(r).state == "done" for r in every)
        and not _rebound(options.records, runs)
    ):
        # A finished sweep's launch writes nothing (no lock, no journal entry: no run starts
        # after it), so it also succeeds on a read-only records dir.
        return Prepared(sweep.name, plan, parent, runs, {}, settled=True)
    # A read-only records dir is said now, in one line, not by the first lock or record.
    existing = next(p for p in (sweep_dir, *sweep_dir.parents) if p.exists())
    check_writable(existing, doing=f"write the records of sweep {sweep.name} there")
    # A fault (a full disk) while the records are first written removes what this launch
    # created, so the records dir is as it was and a relaunch starts afresh.
    with undone_on_fault(options.records, sweep_dir) as new_dirs:
        make_dirs(sweep_dir)
        # Two launches materialising at once must not both find a record missing and both
        # write it: the second would rewrite a record whose run the first already started.
        with FileLock(sweep_dir / ".materialize.lock"):
            new_dirs += [r.path for r in every if not r.path.exists()]
            if parent is not None and not parent.path.parent.exists():
                new_dirs.append(parent.path.parent)
            kept = replace(plan, runs=[r for r in plan.runs if r.run_id not in refused])
            paths = sweep_mod.materialize(kept, options.records)
            # The analysis is journalled before any run of this launch starts: a report can prove
            # it was fixed before the data.
            from ablate.rundir.analysis_journal import record_analysis

            record_analysis(
                sweep_dir,
                sweep.analysis,
                list(paths),
                _design_of(options)(plan),
                budget=plan.budget,
            )
    return Prepared(sweep.name, kept, parent, runs, refused)


def _design_of(options: LaunchOptions) -> Callable[[Any], Design]:
    if options.design is None:
        raise TypeError("LaunchOptions.design is required: the launch journals the sweep's design")
    return options.design


def _rebound(records: Path, runs: list[RunDir]) -> bool:
    """Whether a done child is bound to other parent bytes than its parent's folder holds:
    the sweep is not finished then, and the materialisation below refuses it in one line."""
    from ablate.spec.record import read_record
    from ablate.spec.stage import binding_problem

    return any(binding_problem(records, read_record(r.record)) is not None for r in runs)


def bind_children(options: LaunchOptions, prepared: Prepared) -> str | None:
    """After the parent stage: write the children's records with its checkpoint bound.

    Returns None, or the one line that says why the children cannot start.
    """
    from ablate.spec import sweep as sweep_mod
    from ablate.spec.stage import parent_checkpoint

    parent = prepared.plan.parent
    checkpoint = parent_checkpoint(options.records, parent)
    if not checkpoint.ready:
        problem = checkpoint.problem or "did not finish training"
        where = ""
        if (prepared.parent is not None) and prepared.parent.traceback.exists():
            where = f" ({prepared.parent.traceback})"
        return f"parent {parent.rel_dir} {problem}{where}"
    with FileLock(options.records / prepared.sweep / ".materialize.lock"):
        sweep_mod.materialize(prepared.plan, options.records)
    return None


def _note_parent_use(records: Path, sweep: str, parent_id: str, trained_here: bool) -> None:
    """``<records>/<sweep>/parents.json``: per parent, whether this sweep trained it (else reused)."""
    from ablate.io import atomic_write_json

    path = records / sweep / PARENTS_NOTE
    with FileLock(records / sweep / ".materialize.lock"):
        note = peek_json(path, what=PARENTS_NOTE)
        if not isinstance(note, dict):
            note = {}
        if parent_id not in note:
            note[parent_id] = {"trained_by_this_sweep": trained_here}
            atomic_write_json(path, note)


def launch(options: LaunchOptions) -> LaunchSummary:
    """Run every planned run of ``options.sweep`` that is not done; see the module docstring."""
    if options.workers is not None and options.workers < 1:
        raise UserError(f"--workers {options.workers}: must be at least 1")
    check_records_dir(options.records)
    workers = options.workers or default_workers()
    started = time.monotonic()
    pool = open_pool(options.backend, workers, options.address)  # refuses before any write
    try:
        prepared = prepare(options, planned=pool.warm)
    except BaseException:
        pool.shutdown()
        raise
    summary = LaunchSummary(prepared.sweep, options.records, options.backend, workers)
    outcomes: dict[str, RunOutcome] = {}
    reused: set[str] = set()
    parent_reused = False
    try:
        with LiveView(quiet=options.quiet) as view:

            def run_stage(runs: list[RunDir]) -> None:
                for run in runs:
                    if reuse(options.records, run) is not None:
                        reused.add(run.path.name)
                outcomes.update(
                    schedule(
                        pool,
                        [r for r in runs if r.path.name not in prepared.refused],
                        prepared.sweep,
                        workers,
                        view,
                        retry_failed=options.retry_failed,
                        shown=prepared.shown,
                    )
                )

            if prepared.settled:  # every run done: nothing to run (nor to write)
                if prepared.parent is not None:
                    name = prepared.parent.path.name
                    parent_reused = _parent_reused(options.records, prepared.sweep, name)
            elif prepared.parent is not None:
                run_stage([prepared.parent])
                name = prepared.parent.path.name
                trained_here = outcomes.get(name) is not None and outcomes[name].result == "done"
                summary.blocked_by = bind_children(options, prepared)
                if summary.blocked_by is None:
                    _note_parent_use(options.records, prepared.sweep, name, trained_here)
                    parent_reused = _parent_reused(options.records, prepared.sweep, name)
            if summary.blocked_by is None and not prepared.settled:
                run_stage(prepared.runs)
            else:
                view.update(sweep_progress(prepared.sweep, prepared.shown, workers=workers))
    finally:
        pool.shutdown()
    outcomes.update(
        {
            run_id: RunOutcome(run_id, "refused", reason=why)
            for run_id, why in prepared.refused.items()
        }
    )
    summary.wall_s = time.monotonic() - started
    for run in prepared.shown:
        name = run.path.name
        outcome = outcomes.get(name)
        is_parent = prepared.parent is not None and run.path == prepared.parent.path
        waiting = not run.record.exists()  # a child planned without a record (an older ablate)
        verdict = None if waiting else state_of(run)
        if name in prepared.refused:
            state = "corrupt"
        else:
            state = "planned" if verdict is None else verdict.state
        found_done = outcome is None or outcome.result == "already_done"
        if name in reused or (is_parent and parent_reused and found_done):
            result = "reused"
        elif outcome is not None:
            result = outcome.result
        elif summary.blocked_by is not None and not is_parent:
            result = "blocked"
        else:
            result = "already_done"
        reason = None
        if state != "done":
            problem = verdict.problem if verdict is not None else None
            reason = one_line((outcome.reason if outcome else None) or problem)
        if result == "blocked":
            reason = summary.blocked_by
        summary.runs.append(
            RunSummary(
                run_id=f"{PARENTS_DIR}/{name}" if is_parent else name,
                state=state,
                result=result,
                reason=reason,
                train_seconds=outcome.train_seconds if outcome else None,
                worker_seconds=outcome.worker_seconds if outcome else None,
            )
        )
    return summary


def _parent_reused(records: Path, sweep: str, parent_id: str) -> bool:
    try:
        note = peek_json(records / sweep / PARENTS_NOTE, what=PARENTS_NOTE)
        return not note[parent_id]["trained_by_this_sweep"]
    except (OSError, ValueError, KeyError, TypeError):
        return False


def schedule(
    pool: Pool,
    runs: list[RunDir],
    sweep_name: str,
    workers: int,
    view: LiveView,
    *,
    retry_failed: bool,
    refresh_s: float = 1.0,
    tick_s: float = 0.05,
    wait_check_s: float = 0.5,
    shown: list[RunDir] | None = None,
) -> dict[str, RunOutcome]:
    """Feed ``pool`` until every run has an outcome. Runs another process holds are waited for.

    ``shown``: the rows of the view (default ``runs``; a stage shows the whole sweep).
    Every ``tick_s`` the pool is polled (a finished run's slot is refilled within a tick);
    the view is redrawn every ``refresh_s``; runs held elsewhere are re-probed every
    ``wait_check_s``.
    """
    # Only runs that had failed before this launch are retried, and once: a run that
    # fails again here, or fails in a concurrent launch meanwhile, stays failed.
    verdicts = {r.path.name: state_of(r) for r in runs}
    retry = {name for name, v in verdicts.items() if retry_failed and v.state == "failed"}
    pending: deque[RunDir] = deque()
    outcomes: dict[str, RunOutcome] = {}
    for run in runs:
        verdict = verdicts[run.path.name]
        if verdict.state == "done":
            continue
        if verdict.state == "failed" and run.path.name not in retry:
            outcomes[run.path.name] = RunOutcome(
                run.path.name, "already_failed", reason=verdict.problem
            )
            continue
        pending.append(run)  # planned, interrupted, corrupt (rerun from scratch), retried
    waiting: list[RunDir] = []
    last_refresh = last_wait_check = 0.0
    while pending or waiting or pool.in_flight():
        while pending and pool.capacity() > 0:
            run = pending.popleft()
            if busy_elsewhere(run):
                waiting.append(run)
                continue
            pool.submit(run, retry_failed=run.path.name in retry)
            retry.discard(run.path.name)
        for run, outcome in pool.poll():
            if outcome.result == "busy":
                waiting.append(run)
            else:
                outcomes[run.path.name] = outcome
        now = time.monotonic()
        if waiting and now - last_wait_check >= wait_check_s:
            # Whoever held it finished or died; a fresh worker finds out which and acts.
            freed = [r for r in waiting if not busy_elsewhere(r)]
            waiting = [r for r in waiting if r not in freed]
            pending.extend(freed)
            last_wait_check = now
        if now - last_refresh >= refresh_s:
            view.update(sweep_progress(sweep_name, shown or runs, workers=workers))
            last_refresh = now
        time.sleep(tick_s)
    view.update(sweep_progress(sweep_name, shown or runs, workers=workers))
    return outcomes
