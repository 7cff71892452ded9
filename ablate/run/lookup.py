"""Which run directories a command's argument names: a run, a sweep by name or file, a folder.

stdlib + the spec layer: ``status``, ``eval`` and ``report`` find their runs here before
anything heavy is imported.
"""

from __future__ import annotations

from pathlib import Path

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.run.progress import (
    PARENTS_DIR,
    SweepProgress,
    is_run_dir,
    parents_of,
    planned_ids,
    runs_in,
    sweep_progress,
)
from ablate.rundir.verify import verify_done
from ablate.spec.loading import YAML_SUFFIXES, sweep_file_for
from ablate.spec.sweep.load import load_sweep, named_sweep


def sweep_runs(sweep: Path | str, records: Path) -> tuple[str, list[RunDir]]:
    """(sweep name, its run directories on disk in plan order); ``sweep`` is a file or a name.

    The runs of the sweep's own arms only: a parent stage is not an arm (see ``status_of``).
    """
    name = str(sweep)
    path = sweep_file_for(sweep)  # a sweep name: its shipped file gives the order
    values = None
    if path.suffix in YAML_SUFFIXES or path.exists():
        loaded = load_sweep(path)
        if loaded.name == name or path == Path(sweep):
            name, values = loaded.name, loaded.values
    runs = runs_in(records, name, values)
    if not runs:
        raise UserError(
            f"no runs of sweep {name!r} under {records}; launch it (or plan it with --records) first"
        )
    return name, runs


def status_of(sweep: Path | str, records: Path) -> SweepProgress:
    """The progress of a sweep from disk, in plan order, its parent stages first; ``sweep``
    is a sweep file or a name.

    Every run a launch planned is a row (the sweep's journal names them): one whose run
    dir was deleted is ``deleted``, one that cannot be read ``unreadable``, one without a
    status.json ``missing``; a done run's evaluation is verified (eval.json bound to the
    run, eval.mcap of the sha256 it binds).
    """
    name, runs = sweep_runs(sweep, records)
    return sweep_progress(name, parents_of(records, runs) + runs, with_eval=True)


def run_dirs_for(target: str, records: Path) -> list[Path]:
    """RUN (a run directory or a run id) or SWEEP (a name, a sweep YAML or a sweep folder) -> run dirs."""
    path = Path(target)
    if ".." in path.parts:
        raise UserError(
            "contains '..'; ablate writes only inside its records dir, give the run directory itself",
            file=target,
        )
    if path.is_dir() and (path / "record.json").is_file():
        return [path]
    if path.is_dir():
        runs = sorted(p for p in path.iterdir() if (p / "record.json").is_file())
        if runs:
            return runs
    name, _ = named_sweep(target)
    sweep_dir = records / name
    if sweep_dir.is_dir():
        runs = sorted(p for p in sweep_dir.iterdir() if (p / "record.json").is_file())
        if runs:
            return runs
    if records.is_dir():
        hits = sorted(p for p in records.glob(f"*/{target}") if (p / "record.json").is_file())
        if hits:
            return hits[:1]
    raise UserError(
        f"{target!r} is neither a run directory, a run id nor a sweep under {records} with run records",
        file=target,
    )


def split_done(dirs: list[Path], *, target: str) -> tuple[list[Path], list[Path]]:
    """(verified done, the others) of a sweep's run dirs; UserError naming ``target`` when none is done."""
    done = [d for d in dirs if verify_done(RunDir(d)).ok]
    if not done:
        waiting = next(((d, w) for d in dirs if (w := waiting_for_parent(d)) is not None), None)
        why = f"; {waiting[0].name} {waiting[1]}" if waiting is not None else ""
        raise UserError(f"no run of this sweep is done yet ({len(dirs)} runs){why}", file=target)
    return done, [d for d in dirs if d not in done]


def waiting_for_parent(run_dir: Path) -> str | None:
    """The one line for a planned child whose parent has not given its checkpoint, else None."""
    from ablate.spec.record import read_record
    from ablate.spec.stage import pending_stage, waiting_line

    run = RunDir(run_dir)
    if run.read_status_lenient().state != "planned":
        return None
    try:
        record = read_record(run.record)
    except UserError:
        return None
    t = pending_stage(record.config)
    return None if t is None else waiting_line(run.records_dir, record, t)


def run_dirs_under(records: Path) -> list[Path]:
    """Every run directory of the records dir ``records``, sorted: ``<sweep>/<run>/`` and
    ``_parents/<id>/`` on disk (one that cannot be looked into among them), and the runs a
    sweep's journal names whose directory is gone (paths that do not exist).

    UserError (``--records``, exit 2) where ``records`` is not a records dir: absent, not a
    folder, not readable, or holding no run directory (a gate that checked nothing must not
    pass), saying what it is instead where it is a sweep's folder or a run's.
    """
    where = str(records)
    hint = "give the records dir that `ablate launch` or `ablate plan --records` wrote"
    try:
        entries = sorted(records.iterdir())
    except FileNotFoundError:
        raise UserError(f"{where}: no such folder; {hint}", file="--records") from None
    except NotADirectoryError:
        raise UserError(
            f"{where}: is a file, not a records dir; {hint}", file="--records"
        ) from None
    except OSError as exc:
        raise UserError(
            f"{where}: cannot be read ({exc.strerror}); ablate needs read access to it",
            file="--records",
        ) from None
    found: list[Path] = []
    for sweep_dir in entries:
        if sweep_dir.name.startswith(".") or not sweep_dir.is_dir():
            continue  # .claims, a stray file
        try:
            runs = [p for p in sorted(sweep_dir.iterdir()) if is_run_dir(p)]
        except PermissionError:
            found.append(sweep_dir)  # a folder that cannot be listed: its runs are unknown
            continue
        names = {p.name for p in runs}
        planned = set() if sweep_dir.name == PARENTS_DIR else planned_ids(sweep_dir)
        found += runs + [sweep_dir / i for i in sorted(planned - names)]
    if not found:
        if (records / "record.json").exists() or (records / "status.json").exists():
            what = (
                f"is a run directory; give the records dir two levels up, {records.parent.parent}"
            )
        elif any(is_run_dir(p) for p in entries if p.is_dir()):
            what = f"is one sweep's folder; give the records dir above it, {records.parent}"
        else:
            what = f"holds no run directory (<records>/<sweep>/<run>/record.json); {hint}"
        raise UserError(f"{where}: {what}", file="--records")
    return sorted(found)
