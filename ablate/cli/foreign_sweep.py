"""``ablate plan / launch / status`` of a foreign sweep (``base.trainer``; ablate.trainers.sweep).

The commands of ablate's own sweeps hand a foreign sweep file (or the name of a launched
foreign sweep) to these functions; nothing heavy is imported.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer


def is_foreign(sweep: Path | str, records: Path) -> bool:
    """A foreign sweep file, or the name of one planned under ``records``."""
    from ablate.trainers.sweep.schema import is_foreign_sweep

    path = Path(sweep)
    if path.is_file():
        return is_foreign_sweep(path)
    return (Path(records) / str(sweep) / "plan.json").is_file()


def no_sets(sets: list[str]) -> None:
    if sets:
        from ablate.errors import UserError

        raise UserError(
            "is for ablate's own sweeps; a foreign sweep's overrides are its base.overrides "
            "and budgets (the trainer's own names)",
            file="--set",
        )


def plan(
    sweep: Path, seeds: int | None, budget: str | None, records: Path | None, as_json: bool
) -> None:
    from ablate.trainers.sweep.plan import design_lines, plan_foreign, write_plan

    p = plan_foreign(sweep, seeds=seeds, budget=budget)
    out = write_plan(p, records) if records is not None else None
    if as_json:
        data = p.content | {"planned": [r.to_json() for r in p.runs]}
        if out is not None:
            data["out_dir"] = str(out)
        typer.echo(json.dumps(data, indent=2, sort_keys=True))
        return
    c = p.content
    typer.echo(
        f"foreign sweep {c['sweep']} ({sweep}): trainer {c['kind']}, budget {c['budget'] or 'none'}"
    )
    typer.echo(
        f"varied: {c['varied']} = {' | '.join(map(repr, c['values']))}; seeds {', '.join(map(str, c['seeds']))}"
    )
    typer.echo(
        "planned hash over each run's composed config (the app's --cfg job)"
        if c["resolved_before_run"]
        else f"planned hash over the command and overrides ({c['kind']} resolves its config only "
        "when it runs: the record is completed from its dump)"
    )
    width = max(len(r.run_id) for r in p.runs)
    for r in p.runs:
        typer.echo(f"{r.run_id:<{width}}  {r.value!r:<8}  {r.seed:<4}  {r.planned_hash[:8]}")
    typer.echo(f"analysis (registered before the runs): {', '.join(c['analysis']['metrics'])}")
    for line in design_lines(c):
        typer.echo(line)
    typer.echo(f"{len(p.runs)} runs")
    if out is not None:
        typer.echo(f"planned under {out}")


def launch(
    sweep: Path,
    seeds: int | None,
    budget: str | None,
    records: Path,
    workers: int | None,
    retry_failed: bool,
    as_json: bool,
) -> None:
    from ablate.trainers.sweep.launch import launch_foreign

    echo = (lambda _s: None) if as_json else typer.echo
    summary = launch_foreign(
        sweep,
        seeds=seeds,
        budget=budget,
        records=records,
        workers=workers or 1,
        retry_failed=retry_failed,
        echo=echo,
    )
    if as_json:
        typer.echo(json.dumps(summary.to_json(), indent=2, sort_keys=True))
    else:
        for line in summary.lines():
            typer.echo(line)
    raise typer.Exit(summary.exit_code)


def status(sweep: Path | str, records: Path, as_json: bool) -> None:
    """Exit 0: every run done; 1: any failed or drifted; 3: runs still to go."""
    from ablate.trainers.sweep.launch import read_status
    from ablate.trainers.sweep.plan import read_plan
    from ablate.trainers.sweep.schema import load_foreign_sweep

    path = Path(sweep)
    name = load_foreign_sweep(path).name if path.is_file() else str(sweep)
    out = Path(records) / name
    if not (out / "plan.json").is_file():
        from ablate.errors import UserError

        raise UserError(
            f"holds no plan of foreign sweep {name!r}: plan or launch it first", file=str(out)
        )
    plan = read_plan(out)
    rows = []
    for r in plan["runs"]:
        st = read_status(out / r["run_id"])
        rows.append({"run_id": r["run_id"], "value": r["value"], "seed": r["seed"], **st})
    states = [row["state"] for row in rows]
    code = (
        0
        if all(s == "done" for s in states)
        else (1 if any(s in ("failed", "drifted") for s in states) else 3)
    )
    if as_json:
        typer.echo(
            json.dumps({"sweep": name, "runs": rows, "exit_code": code}, indent=2, sort_keys=True)
        )
    else:
        width = max(len(row["run_id"]) for row in rows)
        for row in rows:
            why = f"  {row['reason']}" if row.get("reason") else ""
            typer.echo(f"{row['run_id']:<{width}}  {row['state']:<8}{why}")
    raise typer.Exit(code)
