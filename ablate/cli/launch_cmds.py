"""``ablate launch``, ``ablate status`` and ``ablate bench launch`` (owner: run layer)."""

from __future__ import annotations

import json
import sys
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ablate.cli.options import budget_option, records_option, seeds_option, sets_option

if TYPE_CHECKING:
    from ablate.spec.sweep.plan import Plan

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()
bench_app = typer.Typer()


class BackendName(StrEnum):
    local = "local"
    ray = "ray"


@app.command()
def launch(
    sweep: Path = typer.Argument(Path("sweeps/critic_only.yaml"), help="sweep file"),
    seeds: int | None = seeds_option(),
    budget: str | None = budget_option(),
    sets: list[str] = sets_option(),
    backend: BackendName = typer.Option(
        BackendName.local, "--backend", help="local process pool or a Ray cluster"
    ),
    workers: int | None = typer.Option(
        None, "--workers", min=1, metavar="N", help="runs at once (default: the number of cores)"
    ),
    address: str | None = typer.Option(
        None,
        "--address",
        metavar="HOST:PORT|auto",
        help="Ray: join this cluster (default: start a local one)",
    ),
    records: Path = records_option(),
    retry_failed: bool = typer.Option(
        False, "--retry-failed", help="run failed runs again, from scratch"
    ),
    allow_dirty: bool = typer.Option(
        False, "--allow-dirty", help="launch from a dirty git tree (recorded)"
    ),
    all_or_nothing: bool = typer.Option(
        False,
        "--all-or-nothing",
        help="refuse the whole launch when any run's record on disk does not verify "
        "(default: that run fails alone)",
    ),
    yes: bool = typer.Option(
        False, "--yes", "-y", help="launch without asking, however long the estimate"
    ),
    as_json: bool = typer.Option(False, "--json", help="no live view; print a JSON summary"),
) -> None:
    """Run every planned run of SWEEP that is not done yet; resumable, crash-safe, idempotent.

    The estimated wall time is printed first; beyond 3 hours a terminal is asked to confirm (--yes skips the question; off a terminal the launch goes on and says so).
    """
    from ablate.study import foreign_sweep

    if foreign_sweep.is_foreign(sweep, records):
        foreign_sweep.no_sets(sets)
        lines, code = foreign_sweep.launch(
            sweep,
            seeds,
            budget,
            records,
            workers,
            retry_failed,
            as_json,
            echo=typer.echo,
            backend=backend.value,
            address=address,
        )
        for line in lines:
            typer.echo(line)
        raise typer.Exit(code)
    from ablate.run.launch import LaunchOptions
    from ablate.run.pools import default_workers
    from ablate.study.launch import launch_design, launch_study

    def before_start(plan: Plan) -> None:
        import time

        from ablate import STARTED
        from ablate.run.estimate import plan_estimate

        estimate = plan_estimate(
            plan,
            records,
            workers=workers or default_workers(),
            backend=backend.value,
            retry_failed=retry_failed,
            planning_s=time.monotonic() - STARTED,  # already spent, part of the launch
        )
        typer.echo(estimate.text(), err=as_json)
        if not estimate.needs_confirmation or yes:
            return
        if sys.stdin.isatty():
            if not typer.confirm("launch it?", default=False, err=as_json):
                typer.echo("ablate: not launched; nothing was written", err=True)
                raise typer.Exit(1)
        else:
            typer.echo(
                "ablate: not a terminal, so not asking: launching (--yes says so explicitly; "
                "Ctrl-C or a kill leaves the runs resumable)",
                err=True,
            )

    options = LaunchOptions(
        sweep=sweep,
        seeds=seeds,
        budget=budget,
        sets=tuple(sets),
        backend=backend.value,  # type: ignore[arg-type]
        workers=workers,
        address=address,
        records=records,
        retry_failed=retry_failed,
        allow_dirty=allow_dirty,
        quiet=as_json,
        all_or_nothing=all_or_nothing,
        before_start=before_start,
    )
    design = launch_design(options)
    if design is not None and not as_json:
        for line in design.lines():
            typer.echo(line)
    try:
        summary = launch_study(options)
    except KeyboardInterrupt:
        # The pool has stopped its workers; their runs are interrupted, not failed.
        typer.echo("ablate: interrupted; launch the same sweep again to resume", err=True)
        raise typer.Exit(130) from None
    if as_json:
        out = summary.to_json() | {"design": design.to_json() if design is not None else None}
        typer.echo(json.dumps(out, indent=2))
    else:
        typer.echo(summary.text())
    raise typer.Exit(summary.exit_code)


@app.command()
def status(
    sweep: str = typer.Argument("sweeps/critic_only.yaml", help="sweep file or sweep name"),
    records: Path = records_option(),
    as_json: bool = typer.Option(False, "--json", help="print JSON"),
) -> None:
    """Print the progress table of a sweep from its run directories: every run it planned.

    Exit code 0 when every run is done (or reused) and verified, with any evaluation
    verified too; 1 when any needs you (failed, corrupt, blocked, missing, unreadable,
    deleted, a corrupt evaluation); 3 while runs are under way (planned, waiting, running,
    interrupted: a launch carries on) and none needs you; 2 for a bad argument.
    """
    from ablate.study import foreign_sweep

    if foreign_sweep.is_foreign(sweep, records):
        lines, code = foreign_sweep.status(sweep, records, as_json)
        for line in lines:
            typer.echo(line)
        raise typer.Exit(code)
    from ablate.run.lookup import status_of

    progress = status_of(sweep, records)
    if as_json:
        typer.echo(json.dumps(progress.to_json(), indent=2))
    else:
        from rich.console import Console

        from ablate.run.progress import render_table

        Console().print(render_table(progress))
    raise typer.Exit(progress.exit_code)


@bench_app.command("launch")
def bench_launch(
    sweep: Path = typer.Argument(Path("sweeps/critic_only.yaml"), help="sweep file"),
    budget: str = typer.Option(
        "smoke", "--budget", metavar="NAME", help="a budget named in the sweep's budgets:"
    ),
    seeds: int = typer.Option(3, "--seeds", min=1, metavar="N", help="runs = values x seeds"),
    workers: int = typer.Option(2, "--workers", min=1, metavar="N", help="runs at once"),
    sets: list[str] = typer.Option(
        [], "--set", metavar="PATH=VALUE", help="override a dotted field, repeatable"
    ),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Launch overhead: wall time of a fresh sweep against the ideal, sum of run times / workers."""
    from ablate.report.preregistration import plan_feasibility
    from ablate.run.bench import bench_launch as run_bench

    result = run_bench(
        sweep,
        budget=budget,
        seeds=seeds,
        workers=workers,
        design=plan_feasibility,
        sets=tuple(sets),
    )
    if as_json:
        typer.echo(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            typer.echo(f"{key}: {value}")
