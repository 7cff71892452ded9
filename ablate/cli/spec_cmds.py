"""``ablate plan``, ``diff``, ``lock``, ``check`` and ``show`` (owner: spec layer).

None of these imports torch or ray (tests/cli/test_imports.py proves it); the spec
modules are imported inside the command bodies so that ``ablate --help`` stays light.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer

from ablate.cli.options import budget_option, seeds_option, sets_option

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()

RECORDS_DEFAULT = Path("run_records")
SWEEPS_DEFAULT = Path("sweeps")


def _echo_json(obj: Any) -> None:
    typer.echo(json.dumps(obj, indent=2, sort_keys=False, default=str))


def _value(v: Any) -> str:
    from ablate.spec.diff import format_value

    return format_value(v)


def _bare(v: Any) -> str:
    """A sha256 or ``pending`` as it reads, unquoted."""
    return v if isinstance(v, str) else _value(v)


@app.command()
def plan(
    sweep: Path = typer.Argument(..., help="sweep YAML file"),
    seeds: int | None = seeds_option(),
    budget: str | None = budget_option(),
    sets: list[str] = sets_option(),
    records: Path | None = typer.Option(
        None,
        "--records",
        metavar="DIR",
        help="also materialise every run as DIR/<sweep>/<run_id>/record.json (state planned)",
    ),
    pilot: Path | None = typer.Option(
        None,
        "--pilot",
        metavar="DIR",
        help="a finished sweep's records folder (<records>/<sweep>): its per-seed spread is the noise estimate",
    ),
    no_estimate: bool = typer.Option(
        False,
        "--no-estimate",
        help="skip the wall-time estimate (it may calibrate for a few seconds where no "
        "earlier run of the same shape is on disk)",
    ),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Resolve a sweep into its run matrix and say what the design can show and its wall time here; nothing is run."""
    from ablate.cli import foreign_sweep

    if foreign_sweep.is_foreign(sweep, records or RECORDS_DEFAULT):
        foreign_sweep.no_sets(sets)
        foreign_sweep.plan(sweep, seeds, budget, records, as_json)
        return
    from ablate.report.preregistration import design_lines, plan_design, sequential_design
    from ablate.spec.sweep import load_sweep, materialize, plan_sweep
    from ablate.study.looks import check_sequential

    if records is not None:
        from ablate.io import check_records_dir

        check_records_dir(records)
    loaded = load_sweep(sweep)
    check_sequential(loaded, seeds)
    p = plan_sweep(loaded, seeds=seeds, budget=budget, sets=sets)
    feas, left_out = plan_design(p, pilot=pilot)
    sequential = sequential_design(p.sweep.analysis, feas)
    estimate = None
    if not no_estimate:
        import time

        from ablate import STARTED
        from ablate.run.estimate import cores, plan_estimate

        estimate = plan_estimate(
            p, records or RECORDS_DEFAULT, workers=cores(), planning_s=time.monotonic() - STARTED
        )
    dirs: list[Path] = []
    before: set[Path] = set()
    if records is not None:
        before = {d for d in (records / p.sweep.name).glob("*") if (d / "record.json").exists()}
        from ablate.io import undone_on_fault

        made = [
            records,
            records / p.sweep.name,
            *(records / p.sweep.name / r.run_id for r in p.runs),
        ]
        if p.parent is not None:
            parent = p.parent.run_dir(records).path
            made += [parent.parent, parent]
        with undone_on_fault(*made):  # a full disk: what this plan wrote goes
            dirs = materialize(p, records)
    if as_json:
        out = p.summary()
        if records is not None:
            out["run_dirs"] = [str(d) for d in dirs]
        out["design"] = feas.to_json() | {"left_out": left_out}
        out["design"]["sequential"] = sequential.to_json() if sequential is not None else None
        out["estimate"] = estimate.to_json() if estimate is not None else None
        _echo_json(out)
        return
    typer.echo(f"sweep {p.sweep.name} ({sweep}), budget {p.budget or 'none'}")
    if p.sets:
        typer.echo(f"overrides: {', '.join(p.sets)}")
    if p.parent is not None:
        pp = p.parent
        how = "frozen" if pp.frozen else "fine-tuned"
        if pp.frozen:
            how += (
                ", acting on its mean" if pp.frozen_actions == "mean" else ", sampling its actions"
            )
        if p.varied.startswith("transfer["):
            how = f"frozen or fine-tuned as {p.varied} varies"
        typer.echo(
            f"parent (stage 1, trained once, then reused): {pp.rel_dir}  hash {pp.config_hash[:8]}  "
            f"seed {pp.record.config.seed}  {pp.record.config.derived.total_env_steps:,} env steps  "
            f"from {pp.source}"
        )
        typer.echo(f"children (stage 2) start from its {pp.branch} branch, {how}")
    typer.echo(f"varied: {p.varied} = {' | '.join(_value(v) for v in p.values)}")
    typer.echo(f"held constant: {p.held_constant} fields; seeds: {', '.join(map(str, p.seeds))}")
    width = max(len(r.run_id) for r in p.runs)
    vwidth = max(6, *(len(_value(r.value)) for r in p.runs))
    typer.echo(f"{'run id':<{width}}  {'value':<{vwidth}}  seed  hash")
    for r in p.runs:
        typer.echo(
            f"{r.run_id:<{width}}  {_value(r.value):<{vwidth}}  {r.seed:<4}  {r.config_hash[:8]}"
        )
    if p.parent is not None:
        steps = p.total_env_steps + p.parent.record.config.derived.total_env_steps
        typer.echo(f"1 parent + {len(p.runs)} runs, {steps:,} env steps in total")
    else:
        typer.echo(f"{len(p.runs)} runs, {p.total_env_steps:,} env steps in total")
    for line in design_lines(feas, left_out):
        typer.echo(line)
    for line in sequential.lines() if sequential is not None else []:
        typer.echo(line)
    if estimate is not None:
        typer.echo(estimate.text())
    if records is not None:
        from ablate.io import RunDir
        from ablate.run.progress import stage_pending

        new = [d for d in dirs if d not in before and (d / "record.json").exists()]
        typer.echo(
            f"materialised {len(dirs)} runs under {records / p.sweep.name} "
            f"({len(new)} new, {len(dirs) - len(new)} already there)"
        )
        if p.parent is not None:
            typer.echo(f"parent record under {records / p.parent.rel_dir}")
            waiting = [d for d in dirs if stage_pending(RunDir(d))]
            if waiting:
                typer.echo(
                    f"{len(waiting)} children's records name the parent by its config hash; its "
                    "checkpoint sha256 is pending, bound when the parent has trained (`ablate "
                    "launch` trains it first); `ablate diff` compares them now"
                )


@app.command()
def diff(
    a: str = typer.Argument(
        ...,
        help="run dir (ablate's or a foreign trainer's), record.json, run id, run-spec YAML or config file",
    ),
    b: str = typer.Argument(
        ...,
        help="run dir (ablate's or a foreign trainer's), record.json, run id, run-spec YAML or config file",
    ),
    ignore: list[str] = typer.Option(
        [],
        "--ignore",
        metavar="PATH",
        help="dotted field path not to count (and all under it), repeatable",
    ),
    records: Path = typer.Option(
        RECORDS_DEFAULT, "--records", metavar="DIR", help="where run ids are looked up"
    ),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Compare two runs field by field: exit 0 'comparable' (<= 1 field differs), 1 'refused'."""
    from ablate.spec.diff import confounds, diff_records, group_by_section
    from ablate.spec.record import RunRecord
    from ablate.trainers.lookup import load_run

    any_a = load_run(a, records_dir=records)
    any_b = load_run(b, records_dir=records)
    if not (isinstance(any_a, RunRecord) and isinstance(any_b, RunRecord)):
        _diff_foreign(any_a, any_b, a, b, ignore=ignore, as_json=as_json)
        return
    rec_a, rec_b = any_a, any_b
    result = diff_records(rec_a, rec_b, ignore=ignore)
    if Path(a).is_dir() and Path(b).is_dir():
        import dataclasses

        from ablate.spec.diff import compare_init_weights

        result = dataclasses.replace(result, init_weights=compare_init_weights(Path(a), Path(b)))
    if as_json:
        _echo_json(result.to_json())
    else:
        n = len(result.differences)
        if n == 0:
            typer.echo(f"comparable: no field differs between {a} and {b}")
        elif n == 1:
            d = result.differences[0]
            typer.echo(
                f"comparable: exactly one field differs: {d.path}: {_value(d.a)} vs {_value(d.b)}"
            )
        else:
            names = confounds(result.differences)
            typer.echo(f"refused: {n} fields differ ({len(names)} settings: {', '.join(names)})")
            typer.echo(f"  a = {a}\n  b = {b}")
            for section, diffs in group_by_section(result.differences).items():
                typer.echo(f"[{section}]")
                # whole settings (curriculum.schedule) before list items (levels[3].vx)
                diffs = sorted(diffs, key=lambda d: "[" in d.path)
                shown = diffs if len(diffs) <= 12 else diffs[:10]
                for d in shown:
                    typer.echo(f"  {d.path}: {_value(d.a)} vs {_value(d.b)}")
                if len(shown) < len(diffs):
                    typer.echo(
                        f"  ... and {len(diffs) - len(shown)} more under [{section}] (--json lists all)"
                    )
        from ablate.spec.stage import PENDING

        def stage(t: Any) -> Any:
            return t.model_copy(update={"checkpoint_sha256": None})

        for t in rec_a.config.transfer:
            other = next((u for u in rec_b.config.transfer if stage(u) == stage(t)), None)
            if t.parent is None or other is None:
                continue
            how = "frozen" if t.frozen else "fine-tuned"
            if t.frozen and t.frozen_actions == "mean":
                how += ", acting on its mean"
            shas = {(x.checkpoint_sha256 or PENDING)[:12] for x in (t, other)}
            if len(shas - {PENDING}) > 1:
                continue  # other parent bytes: a counted difference above, not a shared parent
            typer.echo(
                f"shared parent: both start from parent {t.parent[:12]}'s {t.branch} branch ({how}), "
                f"checkpoint sha256 {' vs '.join(sorted(shas))}"
            )
        if result.pending:
            typer.echo(
                "pending (bound once the parent has trained; not compared): "
                + "; ".join(f"{d.path}: {_bare(d.a)} vs {_bare(d.b)}" for d in result.pending)
            )
        if result.implied:
            causes = sorted({c for d in result.implied for c in d.cause})
            typer.echo(
                f"implied by {', '.join(causes)} (what it means for the learner, not counted):"
            )
            for imp in result.implied:
                typer.echo(f"  {imp.what}: {imp.a}  vs  {imp.b}")
        if result.init_weights is not None:
            w = result.init_weights
            typer.echo(
                "initial weights: started identical: "
                + (", ".join(w.identical) or "none")
                + (f"; differ: {', '.join(w.different)}" if w.different else "")
                + (f"; only in a: {', '.join(w.only_a)}" if w.only_a else "")
                + (f"; only in b: {', '.join(w.only_b)}" if w.only_b else "")
            )
        if result.derived:
            typer.echo(
                f"derived (follows from the config, not counted): {len(result.derived)} fields"
            )
            for d in result.derived[:12]:
                typer.echo(f"  {d.path}: {_value(d.a)} vs {_value(d.b)}")
            if len(result.derived) > 12:
                typer.echo(f"  ... and {len(result.derived) - 12} more (--json lists all)")
        if result.ignored:
            typer.echo(
                f"ignored: {', '.join(result.ignored)} ({len(result.ignored_differences)} differing fields not counted)"
            )
    if not result.comparable:
        raise typer.Exit(code=1)


def _diff_foreign(
    rec_a: Any, rec_b: Any, a: str, b: str, *, ignore: list[str], as_json: bool
) -> None:
    """``ablate diff`` of two runs of which one at least is foreign (ablate.trainers.diff)."""
    from ablate.trainers.diff import diff_foreign, diff_lines, kinds_refusal
    from ablate.trainers.lookup import kind_of

    kind_a, kind_b = kind_of(rec_a), kind_of(rec_b)
    if kind_a != kind_b:
        line = kinds_refusal(kind_a, kind_b)
        if as_json:
            _echo_json({"comparable": False, "kinds": [kind_a, kind_b], "refused": line})
        else:
            typer.echo(line)
        raise typer.Exit(code=1)
    result = diff_foreign(rec_a, rec_b, ignore=ignore)
    if as_json:
        _echo_json(result.to_json())
    else:
        for line in diff_lines(result, a, b):
            typer.echo(line)
    if not result.comparable:
        raise typer.Exit(code=1)


@app.command()
def lock(
    sweeps: list[Path] = typer.Argument(
        ..., help="sweep YAML files, or imported studies' folders (<records>/<sweep>)"
    ),
) -> None:
    """Write <sweep>.lock.json beside each sweep: the resolved config of every planned run, every budget."""
    from ablate.spec.lock import lock_sweep
    from ablate.trainers.study import is_study_dir

    for s in sweeps:
        if is_study_dir(s):
            from ablate.trainers.study_lock import lock_study

            out = lock_study(s)
            typer.echo(f"locked imported study {s} -> {out} (what nobody varied, and its analysis)")
            continue
        out = lock_sweep(s)
        doc = json.loads(out.read_text())
        n = sum(len(p["runs"]) for p in doc["plans"])
        budgets = ", ".join(p["budget"] or "none" for p in doc["plans"])
        typer.echo(f"locked {s} -> {out} ({n} runs; budgets {budgets})")


@app.command()
def check(
    sweeps: list[Path] = typer.Argument(
        None, help="sweep YAMLs (default: every sweep under sweeps/ with a lock)"
    ),
    records: Path | None = typer.Option(
        None,
        "--records",
        metavar="DIR",
        help="also verify every run under DIR: record hash and labels, a done run's artifact "
        "hashes, eval.json's binding",
    ),
    sweeps_dir: Path = typer.Option(
        SWEEPS_DEFAULT, "--sweeps-dir", metavar="DIR", help="where default sweeps are found"
    ),
    new_runs: list[Path] = typer.Option(
        [],
        "--run",
        metavar="DIR",
        help="with an imported study: a new foreign run dir checked against its lock (repeatable)",
    ),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Re-resolve locked sweeps with the current code: exit 0 when nothing drifted, 1 when anything did."""
    from ablate.spec.lock import check_locks, default_locked_sweeps
    from ablate.trainers.study import is_study_dir

    studies = [s for s in sweeps or [] if is_study_dir(s)]
    sweeps = [s for s in sweeps or [] if not is_study_dir(s)]
    if new_runs and len(studies) != 1:
        from ablate.errors import UserError

        raise UserError(
            "checks new runs against one imported study; name its folder (<records>/<sweep>)",
            file="--run",
        )

    if not sweeps and not studies and not sweeps_dir.is_dir():
        # a gate run from the wrong folder must not pass by finding nothing to check
        from ablate.errors import UserError

        raise UserError(
            f"no such folder {sweeps_dir}; run from the repository root or pass --sweeps-dir",
            file="--sweeps-dir",
        )
    paths = list(sweeps) if sweeps or studies else default_locked_sweeps(sweeps_dir)
    report = check_locks(paths)
    import dataclasses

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
    if as_json:
        _echo_json(report.to_json())
    else:
        if not paths and not studies:
            typer.echo(f"no locked sweeps under {sweeps_dir}")
        drifted = [r for r in report.runs + report.analysis if r.differences]
        for r in drifted:
            typer.echo(f"drift: {r.run_id} (budget {r.budget or 'none'})")
            for d in r.differences[:20]:
                typer.echo(f"  {d.path}: locked {_value(d.a)}, current {_value(d.b)}")
            if len(r.differences) > 20:
                typer.echo(f"  ... and {len(r.differences) - 20} more (--json lists all)")
        for rec in report.records:
            if not rec.ok:
                typer.echo(f"bad run: {rec.error}")
        n_ok = sum(r.ok for r in report.records)
        run_drift = [r for r in report.runs if r.differences]
        summary = (
            f"{len(report.runs) - len(run_drift)}/{len(report.runs)} locked runs match "
            f"({len(paths) + len(studies)} sweeps)"
        )
        if len(run_drift) < len(drifted):
            summary += f"; the analysis of {len(drifted) - len(run_drift)} sweep(s) drifted"
        if records is not None:
            summary += f"; {n_ok}/{len(report.records)} run directories verify under {records}"
        typer.echo(("drift: " if report.drift else "ok: ") + summary)
    if report.drift:
        raise typer.Exit(code=1)


def verify_records(records: Path) -> list[Any]:
    """One RecordCheck per run directory under ``records``: the whole integrity chain.

    Every run dir counts: one that cannot be read, has lost its status.json or was deleted
    (its sweep's journal names it) is a failed check; a path that is not a records dir is refused (exit 2). Hashes
    files (records, artifacts, eval.json, eval.mcap); loads no model, imports no torch.
    """
    from ablate.errors import UserError
    from ablate.evaluate.binding import verified_eval
    from ablate.io import RunDir
    from ablate.run.lookup import run_dirs_under
    from ablate.run.verify import state_of
    from ablate.spec.loading import read_json_file
    from ablate.spec.lock import RecordCheck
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


@app.command()
def show(
    run: str = typer.Argument(
        ...,
        help="run dir (ablate's or a foreign trainer's), record.json, run id, run-spec YAML or config file",
    ),
    records: Path = typer.Option(
        RECORDS_DEFAULT, "--records", metavar="DIR", help="where run ids are looked up"
    ),
    as_json: bool = typer.Option(False, "--json", help="print the record as JSON"),
) -> None:
    """Print a run record, readable: identity, provenance, dims, then the full config."""
    from ablate.spec.record import record_dict
    from ablate.spec.show import record_text
    from ablate.trainers.lookup import load_run
    from ablate.trainers.record import ForeignRecord

    rec = load_run(run, records_dir=records)
    if isinstance(rec, ForeignRecord):
        from ablate.trainers.show import foreign_record_text

        _echo_json(rec.model_dump(mode="json")) if as_json else typer.echo(foreign_record_text(rec))
        return
    if as_json:
        _echo_json(record_dict(rec))
        return
    typer.echo(record_text(rec))
