"""What a launch refuses before it writes anything, and the runs it refuses alone.

A refusal is one line (``UserError``, exit 2): the sweep drifted from its lock, the
checkout is dirty; a run whose files on disk cannot be trusted fails alone
(:func:`refused_records`), or refuses the whole launch with ``--all-or-nothing``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import BrokenFile, RunDir


def refuse_drift(sweep_path: Path) -> None:
    """Exit 2 with the field diff when the sweep no longer resolves as its lock says.

    A sweep without a lock has nothing to drift from and launches (``ablate lock`` makes one).
    """
    from ablate.spec.lock import check_locks, lock_path_for

    if not lock_path_for(sweep_path).exists():
        return
    report = check_locks([sweep_path])
    lines = [
        f"{r.run_id}: {d.path}: locked {_show(d.a)}, current {_show(d.b)}"
        for r in report.runs + report.analysis
        for d in r.differences
    ]
    if not lines:
        return
    shown = "; ".join(lines[:12]) + (f"; ... {len(lines) - 12} more" if len(lines) > 12 else "")
    raise UserError(
        f"drifted from its lock {lock_path_for(sweep_path)} in {len(lines)} field(s): {shown}; "
        f"nothing was launched; if the change is meant, relock with `ablate lock {sweep_path}`",
        file=str(sweep_path),
    )


def _show(value: Any) -> str:
    from ablate.spec.paths import ABSENT

    return "<absent>" if value is ABSENT else repr(value)


def refuse_dirty(allow_dirty: bool) -> None:
    """Exit 2 on a dirty ablate checkout, unless the user says so (then provenance records it)."""
    from ablate.spec.record import provenance

    git = provenance().git
    if git.dirty and not allow_dirty:
        raise UserError(
            f"the ablate checkout has uncommitted changes (HEAD {str(git.commit)[:12]}): the runs could not be "
            "reproduced from a commit; commit them, or pass --allow-dirty (the records then say dirty)"
        )


def refused_records(plan: Any, records: Path) -> dict[str, str]:
    """Run id -> why, for each planned run whose files on disk cannot be trusted to run it.

    A record that does not verify or is of another config, a symbolic link among the run's
    files, an unreadable status beside a missing record: that run fails alone.
    """
    from ablate.spec.record import read_record

    refused: dict[str, str] = {}
    for r in plan.runs:
        run = RunDir(records / plan.sweep.name / r.run_id)
        try:
            run.check_links()
            if run.record.exists():
                existing = read_record(run.record)
                if existing.config_hash != r.config_hash:
                    raise UserError(
                        f"holds a record of another config (hash {existing.config_hash[:12]}, "
                        f"planned {r.config_hash[:12]}); refusing to overwrite it",
                        file=str(run.record),
                    )
            else:
                run.read_status()
        except (UserError, BrokenFile) as err:
            refused[r.run_id] = str(err)
    return refused
