"""``ablate launch``, ``ablate status`` and ``ablate bench launch`` (owner: run layer)."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path

import typer

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()
bench_app = typer.Typer()


class BackendName(StrEnum):
    local = "local"
    ray = "ray"


@app.command()
def launch(
    sweep: Path = typer.Argument(Path("sweeps/critic_only.yaml"), help="sweep file"),
    seeds: int | None = typer.Option(
        None, "--seeds", help="number of seeds (overrides the sweep's)"
    ),
    budget: str | None = typer.Option(
        None, "--budget", help="a named budget of the sweep (smoke, quick, ...)"
    ),
    sets: list[str] = typer.Option([], "--set", help="PATH=VALUE override, repeatable"),
    backend: BackendName = typer.Option(
        BackendName.local, "--backend", help="local process pool or a Ray cluster"
    ),
    workers: int | None = typer.Option(
        None, "--workers", help="runs at once (default: the number of cores)"
    ),
    address: str | None = typer.Option(
        None, "--address", help="Ray: join this cluster (default: start a local one)"
    ),
    records: Path = typer.Option(Path("run_records"), "--records", help="records directory"),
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
    as_json: bool = typer.Option(False, "--json", help="no live view; print a JSON summary"),
) -> None:
    """Run every planned run of SWEEP that is not done yet; resumable, crash-safe, idempotent."""
    from ablate.run.launch import LaunchOptions
    from ablate.run.launch import launch as run_launch

    feas, left_out = _design(sweep, seeds, budget, sets)
    if not as_json:
        from ablate.cli.spec_cmds import echo_design

        echo_design(feas, left_out)
        if feas.exploratory:
            typer.echo("launching anyway: the sweep's journal marks it exploratory")
    try:
        summary = run_launch(
            LaunchOptions(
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
            )
        )
    except KeyboardInterrupt:
        # The pool has stopped its workers; their runs are interrupted, not failed.
        typer.echo("ablate: interrupted; launch the same sweep again to resume", err=True)
        raise typer.Exit(130) from None
    if as_json:
        out = summary.to_json() | {"design": feas.to_json() | {"left_out": left_out}}
        typer.echo(json.dumps(out, indent=2))
    else:
        typer.echo(summary.text())
    raise typer.Exit(summary.exit_code)


def _design(sweep: Path, seeds: int | None, budget: str | None, sets: list[str]) -> tuple:
    """What the design can show, said before anything is started (refusals come from the plan)."""
    from ablate.report.preregistration import plan_design
    from ablate.spec.sweep import load_sweep, plan_sweep

    return plan_design(plan_sweep(load_sweep(sweep), seeds=seeds, budget=budget, sets=tuple(sets)))


@app.command()
def status(
    sweep: str = typer.Argument("sweeps/critic_only.yaml", help="sweep file or sweep name"),
    records: Path = typer.Option(Path("run_records"), "--records", help="records directory"),
    as_json: bool = typer.Option(False, "--json", help="print JSON"),
) -> None:
    """Print the progress table of a sweep from its run directories."""
    from ablate.run.launch import status_of

    progress = status_of(sweep, records)
    if as_json:
        typer.echo(json.dumps(progress.to_json(), indent=2))
        return
    from rich.console import Console

    from ablate.run.progress import render_table

    Console().print(render_table(progress))


@bench_app.command("launch")
def bench_launch(
    sweep: Path = typer.Argument(Path("sweeps/critic_only.yaml"), help="sweep file"),
    budget: str = typer.Option("smoke", "--budget"),
    seeds: int = typer.Option(3, "--seeds", help="runs = values x seeds"),
    workers: int = typer.Option(2, "--workers"),
    sets: list[str] = typer.Option([], "--set", help="PATH=VALUE override, repeatable"),
    as_json: bool = typer.Option(False, "--json"),
) -> None:
    """Launch overhead: wall time of a fresh sweep against the ideal, sum of run times / workers."""
    from ablate.run.bench import bench_launch as run_bench

    result = run_bench(sweep, budget=budget, seeds=seeds, workers=workers, sets=tuple(sets))
    if as_json:
        typer.echo(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            typer.echo(f"{key}: {value}")
