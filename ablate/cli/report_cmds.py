"""``ablate eval`` and ``ablate report`` (owner: evaluate and report layers)."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path

import typer

from ablate.cli.options import records_option

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()


class EvalMode(StrEnum):
    standing = "standing"
    walking = "walking"
    both = "both"


@app.command("eval")
def eval_cmd(
    target: str = typer.Argument(
        ..., metavar="RUN|SWEEP", help="run dir or id, or sweep name / YAML"
    ),
    mode: EvalMode | None = typer.Option(
        None,
        "--mode",
        help="protocol modes to run (default: the record's evaluation.modes)",
    ),
    records: Path = records_option(),
    as_json: bool = typer.Option(False, "--json", help="print the eval.json of each run as JSON"),
    render: bool = typer.Option(
        False, "--render", help="also write eval_render.png (offscreen MuJoCo)"
    ),
    force: bool = typer.Option(
        False, "--force", help="evaluate again a run whose eval.json verifies (same bytes)"
    ),
) -> None:
    """Evaluate done runs under their record's standardized protocol: eval.json and eval.mcap."""
    import os
    import sys

    if (
        render
        and "MUJOCO_GL" not in os.environ
        and "mujoco" not in sys.modules
        and not os.environ.get("DISPLAY")
    ):
        # No display: MuJoCo's offscreen renderer through OSMesa (Debian: libosmesa6).
        os.environ["MUJOCO_GL"] = "osmesa"
    from ablate.evaluate.harness import current_eval, eval_line, evaluate_run
    from ablate.run.lookup import run_dirs_for, split_done

    dirs = run_dirs_for(target, records)
    modes: tuple[str, ...] | None = (
        None
        if mode is None
        else ("standing", "walking")
        if mode == EvalMode.both
        else (mode.value,)
    )
    if len(dirs) > 1:
        dirs, skipped = split_done(dirs, target=target)
        for d in skipped:
            typer.echo(f"{d.name}: not verified done, skipped", err=True)
    results = {}
    for d in dirs:
        # the record's protocol as it is, already evaluated and verified: nothing to recompute
        kept = None if force or render or modes is not None else current_eval(d)
        out = kept if kept is not None else evaluate_run(d, modes, render=render)
        results[d.name] = out
        if not as_json:
            line = eval_line(d.name, out, d / "eval.json")
            typer.echo(line + (" (verified, not recomputed)" if kept is not None else ""))
    if as_json:
        typer.echo(
            json.dumps(results if len(results) > 1 else next(iter(results.values())), indent=2)
        )


@app.command("report")
def report_cmd(
    sweep: str = typer.Argument(..., help="sweep name under --records, or the sweep YAML"),
    metric: list[str] = typer.Option(
        [],
        "--metric",
        metavar="MODE.METRIC",
        help="MODE.METRIC to test (repeatable; default: the rates and speeds of Table II)",
    ),
    records: Path = records_option(),
    baseline: str | None = typer.Option(
        None,
        "--baseline",
        metavar="VALUE",
        help="the varied value (arm) others are compared to (default: the sweep file's first)",
    ),
    metric_json: list[str] = typer.Option(
        [],
        "--metric-json",
        metavar="FILE:KEY",
        help="an imported study only: a number in a JSON file of each run dir (repeatable)",
    ),
    as_json: bool = typer.Option(False, "--json", help="print report.json"),
) -> None:
    """Compare the arms of an evaluated sweep: report.md, report.json and figures in <records>/<sweep>/report/.

    An imported study (ablate import): its registered metrics, or TAG:REDUCTION --metric and
    FILE:KEY --metric-json given here."""
    from ablate.trainers.study import is_study_dir

    if is_study_dir(records / sweep) or (records / sweep / "plan.json").is_file():
        from ablate.trainers.study_report import import_report, report_lines

        imported = import_report(
            records, sweep, metrics=list(metric), json_metrics=list(metric_json)
        )
        if as_json:
            typer.echo(json.dumps(imported, indent=2, sort_keys=True))
            return
        for line in report_lines(imported):
            typer.echo(line)
        return
    if metric_json:
        from ablate.errors import UserError

        raise UserError(
            f"is for an imported study; {sweep!r} is none under {records}", file="--metric-json"
        )
    from ablate.report.build import report_sweep

    report = report_sweep(records, sweep, list(metric) or None, baseline=baseline)
    if as_json:
        typer.echo(json.dumps(report, indent=2, sort_keys=True))
        return
    typer.echo(f"report: {report['out_dir']}/report.md")
    for why in report["exploratory_why"]:
        typer.echo(f"exploratory: {why}")
    for v in report["verdicts"]:
        typer.echo(f"- {v}")
