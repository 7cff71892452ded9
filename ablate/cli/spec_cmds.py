"""``ablate plan``, ``diff``, ``lock``, ``check`` and ``show`` (owner: spec layer).

None of these imports torch or ray (tests/cli/test_imports.py proves it); the spec
modules are imported inside the command bodies so that ``ablate --help`` stays light.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import typer

from ablate.cli.options import (
    RECORDS_DEFAULT,
    budget_option,
    records_option,
    seeds_option,
    sets_option,
)

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()

SWEEPS_DEFAULT = Path("sweeps")


def _echo_json(obj: Any) -> None:
    typer.echo(json.dumps(obj, indent=2, sort_keys=False, default=str))


@app.command()
def plan(
    sweep: Path = typer.Argument(..., help="sweep YAML file"),
    seeds: int | None = seeds_option(),
    budget: str | None = budget_option(),
    sets: list[str] = sets_option(),
    records: Path | None = records_option(
        "also materialise every run as DIR/<sweep>/<run_id>/record.json (state planned)", also=True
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
    from ablate.study import foreign_sweep

    if foreign_sweep.is_foreign(sweep, records or RECORDS_DEFAULT):
        foreign_sweep.no_sets(sets)
        for line in foreign_sweep.plan(sweep, seeds, budget, records, as_json):
            typer.echo(line)
        return
    from ablate.study.plan import plan_study

    planned = plan_study(
        sweep,
        seeds=seeds,
        budget=budget,
        sets=sets,
        records=records,
        pilot=pilot,
        estimate_from=None if no_estimate else (records or RECORDS_DEFAULT),
    )
    if as_json:
        _echo_json(planned.to_json())
        return
    for line in planned.lines():
        typer.echo(line)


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
    records: Path = records_option("where run ids are looked up"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Compare two runs field by field: exit 0 'comparable' (<= 1 field differs), 1 'refused'."""
    from ablate.spec.diff import diff_runs
    from ablate.spec.diff_text import diff_lines
    from ablate.spec.record import RunRecord
    from ablate.trainers.lookup import load_run

    rec_a = load_run(a, records_dir=records)
    rec_b = load_run(b, records_dir=records)
    if not (isinstance(rec_a, RunRecord) and isinstance(rec_b, RunRecord)):
        _diff_foreign(rec_a, rec_b, a, b, ignore=ignore, as_json=as_json)
        return
    result = diff_runs(rec_a, rec_b, a, b, ignore=ignore)
    if as_json:
        _echo_json(result.to_json())
    else:
        for line in diff_lines(result, rec_a, rec_b, a, b):
            typer.echo(line)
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
    records: Path | None = records_option(
        "also verify every run under DIR: record hash and labels, a done run's artifact "
        "hashes, eval.json's binding",
        also=True,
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
    from ablate.study.check import check as run_check

    checked = run_check(
        list(sweeps or []), records=records, sweeps_dir=sweeps_dir, new_runs=list(new_runs)
    )
    if as_json:
        _echo_json(checked.report.to_json())
    else:
        for line in checked.lines():
            typer.echo(line)
    if checked.report.drift:
        raise typer.Exit(code=1)


@app.command()
def show(
    run: str = typer.Argument(
        ...,
        help="run dir (ablate's or a foreign trainer's), record.json, run id, run-spec YAML or config file",
    ),
    records: Path = records_option("where run ids are looked up"),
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
