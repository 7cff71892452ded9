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
    from ablate.report.preregistration import design_lines, plan_design
    from ablate.spec.sweep import load_sweep, materialize, plan_sweep

    if records is not None:
        from ablate.io import check_records_dir

        check_records_dir(records)
    p = plan_sweep(load_sweep(sweep), seeds=seeds, budget=budget, sets=sets)
    feas, left_out = plan_design(p, pilot=pilot)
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
    if estimate is not None:
        typer.echo(estimate.text())
    if records is not None:
        new = [d for d in dirs if d not in before and (d / "record.json").exists()]
        waiting = [d for d in dirs if not (d / "record.json").exists()]
        typer.echo(
            f"materialised {len(dirs)} runs under {records / p.sweep.name} "
            f"({len(new)} new, {len(dirs) - len(new) - len(waiting)} already there"
            + (f", {len(waiting)} waiting for the parent to train)" if waiting else ")")
        )
        if p.parent is not None:
            typer.echo(f"parent record under {records / p.parent.rel_dir}")


@app.command()
def diff(
    a: str = typer.Argument(..., help="run dir, record.json, run id or run-spec YAML"),
    b: str = typer.Argument(..., help="run dir, record.json, run id or run-spec YAML"),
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
    from ablate.spec.diff import confounds, diff_records, group_by_section, load_comparable

    rec_a = load_comparable(a, records_dir=records)
    rec_b = load_comparable(b, records_dir=records)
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
        shared = [
            (t, t.parent)
            for t in rec_a.config.transfer
            if t.parent is not None and t in rec_b.config.transfer
        ]
        for t, parent in shared:
            how = "frozen" if t.frozen else "fine-tuned"
            if t.frozen and t.frozen_actions == "mean":
                how += ", acting on its mean"
            typer.echo(
                f"shared parent: both start from parent {parent[:12]}'s {t.branch} branch ({how}), "
                f"checkpoint sha256 {(t.checkpoint_sha256 or 'unbound')[:12]}"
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


@app.command()
def lock(sweeps: list[Path] = typer.Argument(..., help="sweep YAML files")) -> None:
    """Write <sweep>.lock.json beside each sweep: the resolved config of every planned run, every budget."""
    from ablate.spec.lock import lock_sweep

    for s in sweeps:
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
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Re-resolve locked sweeps with the current code: exit 0 when nothing drifted, 1 when anything did."""
    from ablate.spec.lock import check_locks, default_locked_sweeps

    if not sweeps and not sweeps_dir.is_dir():
        # a gate run from the wrong folder must not pass by finding nothing to check
        from ablate.errors import UserError

        raise UserError(
            f"no such folder {sweeps_dir}; run from the repository root or pass --sweeps-dir",
            file="--sweeps-dir",
        )
    paths = list(sweeps) if sweeps else default_locked_sweeps(sweeps_dir)
    report = check_locks(paths)
    if records is not None:
        import dataclasses

        report = dataclasses.replace(report, records=verify_records(records))
    if as_json:
        _echo_json(report.to_json())
    else:
        if not paths:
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
        summary = f"{len(report.runs) - len(run_drift)}/{len(report.runs)} locked runs match ({len(paths)} sweeps)"
        if len(run_drift) < len(drifted):
            summary += f"; the analysis of {len(drifted) - len(run_drift)} sweep(s) drifted"
        if records is not None:
            summary += f"; {n_ok}/{len(report.records)} run directories verify under {records}"
        typer.echo(("drift: " if report.drift else "ok: ") + summary)
    if report.drift:
        raise typer.Exit(code=1)


def verify_records(records: Path) -> list[Any]:
    """One RecordCheck per run directory under ``records``: the whole integrity chain.

    Hashes files (records, artifacts, eval.json); loads no model, imports no torch.
    """
    from ablate.errors import UserError
    from ablate.evaluate.binding import verified_eval
    from ablate.io import RunDir
    from ablate.run.verify import state_of
    from ablate.spec.lock import RecordCheck

    checks = []
    for record in sorted(Path(records).glob("*/*/record.json")):
        run = RunDir(record.parent)
        verdict = state_of(run)
        error = verdict.problem if verdict.state == "corrupt" else None
        if error is None and verdict.ok:
            try:
                verified_eval(run, verdict)
            except UserError as err:
                error = str(err)
        checks.append(RecordCheck(str(record), error is None, error))
    return checks


@app.command()
def show(
    run: str = typer.Argument(..., help="run dir, record.json, run id or run-spec YAML"),
    records: Path = typer.Option(
        RECORDS_DEFAULT, "--records", metavar="DIR", help="where run ids are looked up"
    ),
    as_json: bool = typer.Option(False, "--json", help="print the record as JSON"),
) -> None:
    """Print a run record, readable: identity, provenance, dims, then the full config."""
    from ablate.spec.diff import load_comparable
    from ablate.spec.record import record_dict
    from ablate.spec.show import record_text

    rec = load_comparable(run, records_dir=records)
    if as_json:
        _echo_json(record_dict(rec))
        return
    typer.echo(record_text(rec))
