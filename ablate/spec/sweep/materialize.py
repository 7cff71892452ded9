"""Run directories from a plan: ``record.json`` and a ``planned`` status.json per run."""

from __future__ import annotations

from pathlib import Path

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.spec.record import RunRecord, read_record, write_record
from ablate.spec.sweep.plan import Plan


def materialize(plan: Plan, records_dir: Path) -> list[Path]:
    """Write ``<records>/<sweep>/<run_id>/record.json`` and a ``planned`` status.json per run.

    Idempotent: a run whose record already exists (and verifies) is left untouched, so a
    second call changes no byte, and a run already running or done is never touched.
    Returns the run directories, in plan order.

    With a parent stage, its record goes to ``<records>/_parents/<id>/`` and every child
    gets its complete record at once: the parent named by its config hash, the checkpoint's
    sha256 pending (null) until the parent has trained. Once the parent's final checkpoint
    exists and verifies, a call binds its sha256 into each planned child's record (its
    config hash unchanged) and refuses a child bound to other parent bytes. A child's
    status.json also says ``parent: _parents/<id>``.
    """
    from ablate.spec.stage import bind_parent_checkpoint, parent_checkpoint, stage_transfer_of

    records_dir = Path(records_dir)
    dirs: list[Path] = []
    pending: list[tuple[RunDir, RunRecord, int, str | None]] = []
    sha256: str | None = None
    if plan.parent is not None:
        prd = plan.parent.run_dir(records_dir)
        if _check_existing(prd, plan.parent.config_hash):
            pending.append(
                (prd, plan.parent.record, plan.parent.record.config.budget.iterations, None)
            )
        sha256 = parent_checkpoint(records_dir, plan.parent).sha256
    run_steps = {r.run_id: r.record.config.derived.total_env_steps for r in plan.runs}
    for run in plan.runs:
        rd = RunDir(records_dir / plan.sweep.name / run.run_id)
        dirs.append(rd.path)
        record: RunRecord = run.record
        parent_dir = None
        if plan.parent is not None:
            parent_dir = plan.parent.rel_dir
            if sha256 is not None:
                record = bind_parent_checkpoint(run.record, plan.parent, sha256)
        needed = _check_existing(rd, run.config_hash)
        if not needed and plan.parent is not None and sha256 is not None and rd.record.exists():
            existing = read_record(rd.path)
            pinned = stage_transfer_of(existing.config)
            if pinned is not None and pinned.checkpoint_sha256 not in (None, sha256):
                raise UserError(
                    f"pins the parent checkpoint sha256 {pinned.checkpoint_sha256[:12]}, but "
                    f"{parent_dir} now holds {sha256[:12]} (the parent was trained again, "
                    "elsewhere?); remove this run dir to plan it from the parent as it is",
                    file=str(rd.record),
                )
            # a planned child, its parent trained since: bound now, before it can start
            planned = rd.read_status_lenient().state == "planned"
            needed = planned and pinned is not None and pinned.checkpoint_sha256 is None
        if not needed:
            continue
        pending.append((rd, record, run.record.config.budget.iterations, parent_dir))
    # Checked everything first: a refusal above leaves nothing half-materialised.
    for rd, record, iterations, parent_dir in pending:
        write_record(rd.path, record)
        if rd.read_status() is None:
            extra = {}
            if parent_dir is not None:  # a child: which parent it waits for, and its size
                steps = run_steps.get(rd.path.name)
                extra = {"parent": parent_dir, "env_steps_total": steps}
            rd.write_status("planned", iteration=0, iterations=iterations, reason=None, **extra)
    return dirs


def _check_existing(rd: RunDir, config_hash: str) -> bool:
    """Whether ``rd`` still needs its record: refuses a record of another config there."""
    if rd.record.exists():
        existing = read_record(rd.path)
        if existing.config_hash != config_hash:
            raise UserError(
                f"holds a record of another config (hash {existing.config_hash[:12]}, planned "
                f"{config_hash[:12]}); refusing to overwrite it",
                file=str(rd.record),
            )
        return False
    status = rd.read_status()
    # a run that started elsewhere without its record here is left alone; a child planned
    # before children had records (planned, no record) gets its record now
    return status is None or status.state == "planned"
