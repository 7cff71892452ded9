"""``ablate export csv``: a sweep's telemetry for tools outside ablate (owner: report layer)."""

from __future__ import annotations

from pathlib import Path

import typer

from ablate.cli.options import records_option

# composed into the `ablate` app, as `ablate export`, by ablate/cli/__init__.py
export_app = typer.Typer(
    help="A sweep's data for other tools (spreadsheets).", no_args_is_help=True
)


@export_app.command("csv")
def export_csv_cmd(
    sweep: str = typer.Argument(..., help="sweep file or sweep name"),
    records: Path = records_option(),
    out: Path | None = typer.Option(
        None, "--out", metavar="FILE", help="default: <records>/<sweep>/telemetry.csv"
    ),
) -> None:
    """Every run's per-iteration telemetry as one CSV: run_id, value, seed, state, then every key."""
    from ablate.report.export import export_csv
    from ablate.run.lookup import sweep_runs

    name, runs = sweep_runs(sweep, records)
    target = out or records / name / "telemetry.csv"
    rows = export_csv(runs, target)
    typer.echo(f"wrote {target} ({rows} rows, {len(runs)} runs)")
