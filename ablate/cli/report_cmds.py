"""``ablate eval`` and ``ablate report`` (owner: evaluate and report layers)."""

from __future__ import annotations

import json
from enum import StrEnum
from pathlib import Path
from typing import Any

import typer

from ablate.errors import UserError

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()


class EvalMode(StrEnum):
    standing = "standing"
    walking = "walking"
    both = "both"


def _sweep_name_and_baseline(target: str) -> tuple[str, str | None]:
    """A sweep name or YAML -> (name, baseline): the first varied value of the sweep file, if found."""
    path = Path(target)
    if path.suffix not in (".yaml", ".yml") and (Path("sweeps") / f"{target}.yaml").is_file():
        path = Path("sweeps") / f"{target}.yaml"  # a sweep name: its shipped file gives the order
    if path.suffix in (".yaml", ".yml") and path.is_file():
        from ablate.spec.sweep import load_sweep

        sweep = load_sweep(path)
        first = sweep.values[0]
        return sweep.name, first if isinstance(first, str) else json.dumps(first, sort_keys=True)
    return target, None


def _sweep_analysis(target: str) -> Any:
    """The pre-registered analysis of the sweep file ``target`` names, if it names one."""
    path = Path(target)
    if path.suffix not in (".yaml", ".yml") and (Path("sweeps") / f"{target}.yaml").is_file():
        path = Path("sweeps") / f"{target}.yaml"
    if path.suffix in (".yaml", ".yml") and path.is_file():
        from ablate.spec.sweep import load_sweep

        return load_sweep(path).analysis
    return None


def _run_dirs(target: str, records: Path) -> list[Path]:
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
    name, _ = _sweep_name_and_baseline(target)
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
    records: Path = typer.Option(
        Path("run_records"), "--records", metavar="DIR", help="records directory"
    ),
    as_json: bool = typer.Option(False, "--json", help="print the eval.json of each run as JSON"),
    render: bool = typer.Option(
        False, "--render", help="also write eval_render.png (offscreen MuJoCo)"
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
    from ablate.evaluate.harness import evaluate_run

    dirs = _run_dirs(target, records)
    modes: tuple[str, ...] | None = (
        None
        if mode is None
        else ("standing", "walking")
        if mode == EvalMode.both
        else (mode.value,)
    )
    if len(dirs) > 1:
        from ablate.io import RunDir
        from ablate.run.verify import verify_done

        done = [d for d in dirs if verify_done(RunDir(d)).ok]
        if not done:
            raise UserError(f"no run of this sweep is done yet ({len(dirs)} runs)", file=target)
        for d in dirs:
            if d not in done:
                typer.echo(f"{d.name}: not verified done, skipped", err=True)
        dirs = done
    results = {}
    for d in dirs:
        out = evaluate_run(d, modes, render=render)
        results[d.name] = out
        if not as_json:
            parts = []
            for m in out["modes"]:
                r = out[m]
                vrr = r["validated_reach_rate"]
                parts.append(
                    f"{m}: validated {r['validated']}/{r['targets']} "
                    f"({'n/a' if vrr is None else f'{100 * vrr:.1f}%'}), falls {r['falls']}"
                )
            typer.echo(f"{d.name}: " + "; ".join(parts) + f" -> {d / 'eval.json'}")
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
    records: Path = typer.Option(
        Path("run_records"), "--records", metavar="DIR", help="records directory"
    ),
    baseline: str | None = typer.Option(
        None,
        "--baseline",
        metavar="VALUE",
        help="the varied value (arm) others are compared to (default: the sweep file's first)",
    ),
    as_json: bool = typer.Option(False, "--json", help="print report.json"),
) -> None:
    """Compare the arms of an evaluated sweep: report.md, report.json and figures in <records>/<sweep>/report/."""
    from ablate.report.build import make_report

    name, first_value = _sweep_name_and_baseline(sweep)
    analysis = _sweep_analysis(sweep)
    report = make_report(
        records,
        name,
        list(metric) or None,
        baseline=baseline or (None if analysis else first_value),
        analysis=analysis,
    )
    if as_json:
        typer.echo(json.dumps(report, indent=2, sort_keys=True))
        return
    typer.echo(f"report: {report['out_dir']}/report.md")
    for why in report["exploratory_why"]:
        typer.echo(f"exploratory: {why}")
    for v in report["verdicts"]:
        typer.echo(f"- {v}")
