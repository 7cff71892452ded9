"""``ablate import`` (owner: trainers layer): finished foreign runs gathered as one study.

Imports nothing heavy: the adapters read dumps with the stdlib, PyYAML and, for a W&B
transaction log, W&B's message definitions.
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path

import typer

from ablate.cli.options import records_option

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()


class AlternativeName(StrEnum):
    two_sided = "two-sided"
    greater = "greater"
    less = "less"


@app.command("import")
def import_cmd(
    dirs: list[Path] = typer.Argument(..., help="finished run directories of one trainer"),
    sweep: str = typer.Option(..., "--sweep", metavar="NAME", help="the study's name"),
    records: Path = records_option(),
    metric: list[str] = typer.Option(
        [],
        "--metric",
        metavar="TAG:REDUCTION",
        help="a TensorBoard scalar and its reduction: last, max, min, mean, mean_last:K (repeatable)",
    ),
    metric_json: list[str] = typer.Option(
        [],
        "--metric-json",
        metavar="FILE:KEY",
        help="a number in a JSON file of each run dir, by dotted key (repeatable)",
    ),
    baseline: str | None = typer.Option(
        None, "--baseline", metavar="VALUE", help="the arm the others are compared with"
    ),
    alpha: float = typer.Option(0.05, "--alpha", help="the family-wise error rate"),
    alternative: AlternativeName = typer.Option(
        AlternativeName.two_sided,
        "--alternative",
        help="the sign of other arm - baseline the verdict may establish",
    ),
) -> None:
    """Import finished runs of another trainer as one study: the varied field found, arms and seeds grouped."""
    from ablate.errors import UserError
    from ablate.trainers.study import ImportRefused, import_runs, read_study

    if not 0 < alpha < 1:
        raise UserError(f"is {alpha}; alpha lies between 0 and 1", file="--alpha")
    try:
        out = import_runs(
            list(dirs),
            sweep=sweep,
            records=records,
            metrics=list(metric),
            json_metrics=list(metric_json),
            baseline=baseline,
            alpha=alpha,
            alternative=alternative.value,
        )
    except ImportRefused as refused:
        for line in refused.lines:
            typer.echo(line)
        raise typer.Exit(code=1) from None
    study = read_study(out)
    seeds = sorted({r.seed for r in study.runs})
    typer.echo(
        f"imported {len(study.runs)} {study.kind} runs as {study.sweep} under {out}: varied "
        f"{study.varied} = {' | '.join(repr(a) for a in study.arms)} (baseline {study.baseline!r}); "
        f"seeds {', '.join(map(str, seeds))}"
    )
    typer.echo(
        "analysis registered after the runs (not pre-registered): "
        + ", ".join(study.analysis.metrics)
    )
