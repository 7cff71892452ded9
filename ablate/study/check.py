"""``ablate check``: locked sweeps and imported studies re-resolved, and every run under a records dir verified.

Above run/ and trainers/ because a records dir holds both ablate's runs and imported ones:
each is verified by its own chain. No torch, no ray: the check hashes files and resolves
records, it loads no model.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from ablate.errors import UserError
from ablate.spec.diff import format_value
from ablate.spec.lock import DriftReport, RecordCheck, check_locks, default_locked_sweeps

#: drifted fields shown per run before "... and N more"
SHOWN_DIFFERENCES = 20


@dataclass(frozen=True)
class Checked:
    """What one ``ablate check`` found: the report, and what it looked at (for its summary)."""

    report: DriftReport
    sweeps: list[Path]
    studies: list[Path]
    sweeps_dir: Path
    records: Path | None

    def lines(self) -> list[str]:
        """The text ``ablate check`` prints: each drift, each bad run, then the summary."""
        report = self.report
        out = []
        if not self.sweeps and not self.studies:
            out.append(f"no locked sweeps under {self.sweeps_dir}")
        drifted = [r for r in report.runs + report.analysis if r.differences]
        for r in drifted:
            out.append(f"drift: {r.run_id} (budget {r.budget or 'none'})")
            for d in r.differences[:SHOWN_DIFFERENCES]:
                out.append(f"  {d.path}: locked {format_value(d.a)}, current {format_value(d.b)}")
            if len(r.differences) > SHOWN_DIFFERENCES:
                out.append(
                    f"  ... and {len(r.differences) - SHOWN_DIFFERENCES} more (--json lists all)"
                )
        for rec in report.records:
            if not rec.ok:
                out.append(f"bad run: {rec.error}")
        n_ok = sum(r.ok for r in report.records)
        run_drift = [r for r in report.runs if r.differences]
        summary = (
            f"{len(report.runs) - len(run_drift)}/{len(report.runs)} locked runs match "
            f"({len(self.sweeps) + len(self.studies)} sweeps)"
        )
        if len(run_drift) < len(drifted):
            summary += f"; the analysis of {len(drifted) - len(run_drift)} sweep(s) drifted"
        if self.records is not None:
            summary += f"; {n_ok}/{len(report.records)} run directories verify under {self.records}"
        out.append(("drift: " if report.drift else "ok: ") + summary)
        return out


def check(
    targets: list[Path], *, records: Path | None, sweeps_dir: Path, new_runs: list[Path]
) -> Checked:
    """Check ``targets`` (sweep YAMLs and imported studies' folders; none: every locked sweep
    under ``sweeps_dir``), ``new_runs`` against the one study named, and every run under
    ``records`` when given. UserError (exit 2) for arguments that would check nothing."""
    from ablate.trainers.study import is_study_dir

    studies = [s for s in targets if is_study_dir(s)]
    sweeps = [s for s in targets if not is_study_dir(s)]
    if new_runs and len(studies) != 1:
        raise UserError(
            "checks new runs against one imported study; name its folder (<records>/<sweep>)",
            file="--run",
        )
    if not sweeps and not studies and not sweeps_dir.is_dir():
        # a gate run from the wrong folder must not pass by finding nothing to check
        raise UserError(
            f"no such folder {sweeps_dir}; run from the repository root or pass --sweeps-dir",
            file="--sweeps-dir",
        )
    paths = list(sweeps) if sweeps or studies else default_locked_sweeps(sweeps_dir)
    report = check_locks(paths)
    for study in studies:
        from ablate.trainers.study_lock import LOCK_FILE, check_study

        runs, analysis, checks = check_study(study, list(new_runs))
        report = dataclasses.replace(
            report,
            runs=report.runs + runs,
            analysis=report.analysis + [analysis],
            records=report.records + checks,
            locks=report.locks + [str(study / LOCK_FILE)],
        )
    if records is not None:
        report = dataclasses.replace(report, records=report.records + verify_records(records))
    return Checked(report, paths, studies, sweeps_dir, records)


def verify_records(records: Path) -> list[RecordCheck]:
    """One RecordCheck per run directory under ``records``: the whole integrity chain.

    Every run dir counts: one that cannot be read, has lost its status.json or was deleted
    (its sweep's journal names it) is a failed check; a path that is not a records dir is refused (exit 2). Hashes
    files (records, artifacts, eval.json, eval.mcap); loads no model, imports no torch.
    """
    from ablate.io import RunDir
    from ablate.run.lookup import run_dirs_under
    from ablate.rundir.binding import verified_eval
    from ablate.rundir.verify import state_of
    from ablate.spec.loading import read_json_file
    from ablate.spec.record import read_record
    from ablate.spec.stage import binding_problem
    from ablate.trainers.record import foreign_from_dict, is_foreign_data

    checks = []
    for path in run_dirs_under(Path(records)):
        run = RunDir(path)
        if not path.exists() and not path.is_symlink():
            error: str | None = f"{path}: is gone, though its sweep's journal names it as planned"
            checks.append(RecordCheck(str(run.record), False, error))
            continue
        try:
            has_record = run.record.is_file()
        except OSError:  # a run dir that cannot be entered: state_of says unreadable
            has_record = False
        if has_record:
            try:
                data = read_json_file(run.record, what="record.json")
            except UserError as err:
                checks.append(RecordCheck(str(run.record), False, str(err)))
                continue
            if is_foreign_data(data):  # an imported run: its record verifies and binds to its study
                from ablate.trainers.study import bound_to_study

                try:
                    bound_to_study(foreign_from_dict(data, file=str(run.record)), run.record)
                except UserError as err:
                    checks.append(RecordCheck(str(run.record), False, str(err)))
                    continue
                checks.append(RecordCheck(str(run.record), True))
                continue
        verdict = state_of(run)
        error = verdict.problem if verdict.state in ("corrupt", "unreadable", "missing") else None
        if error is None and has_record:
            try:
                # a child bound to other parent bytes than its parent's folder holds
                problem = binding_problem(Path(records), read_record(run.record))
                error = None if problem is None else f"{run.record}: {problem}"
            except UserError as err:
                error = str(err)
        if error is None and verdict.ok:
            try:
                verified_eval(run, verdict)
            except UserError as err:
                error = str(err)
        checks.append(RecordCheck(str(run.record), error is None, error))
    return checks
