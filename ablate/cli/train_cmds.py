"""``ablate train`` and ``ablate bench train``. Heavy imports stay inside the command bodies."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated

import typer

from ablate.errors import UserError

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()
bench_app = typer.Typer()


def _record_from_spec(spec_path: Path, out: Path | None) -> Path:
    """Resolve a run-spec YAML and write its record to ``out`` before any training step."""
    from ablate.io import RunDir
    from ablate.spec.record import load_spec, make_record, write_record
    from ablate.spec.resolve import resolve

    spec = load_spec(spec_path)
    if spec.seed is None:
        raise UserError(
            "is null; training needs a seed: set seed to an integer >= 0",
            file=str(spec_path),
            field="seed",
        )
    if out is None:
        raise UserError(
            "is required when training from a spec: the run directory to create", file="--out"
        )
    try:
        config = resolve(spec, base_dir=spec_path.parent)
    except UserError as err:
        raise UserError(str(err), file=str(spec_path)) from None
    run = RunDir(out)
    if run.record.exists() or run.status.exists():
        raise UserError(
            f"{out} already holds a run; choose an empty or new directory", file="--out"
        )
    write_record(out, make_record(config))
    return out


@app.command("train")
def train(
    target: Annotated[
        Path, typer.Argument(help="run directory with record.json, or a run-spec YAML")
    ],
    out: Annotated[
        Path | None, typer.Option("--out", help="run directory to create when TARGET is a spec")
    ] = None,
    sim_threads: Annotated[
        int | None,
        typer.Option(
            "--sim-threads",
            min=1,
            help="physics threads (default: all cores); results are bit-identical at any count",
        ),
    ] = None,
) -> None:
    """Train one run; its record is frozen and written before the first step."""
    if target.is_dir():
        if out is not None:
            raise UserError("is only for a spec; a run directory trains in place", file="--out")
        run_dir = target
    elif target.is_file():
        run_dir = _record_from_spec(target, out)
    else:
        raise UserError("does not exist; give a run directory or a run-spec YAML", file=str(target))

    from ablate.learn.train import TrainingFailed, train_run

    try:
        train_run(run_dir, sim_threads=sim_threads or (os.cpu_count() or 1))
    except TrainingFailed as exc:
        typer.echo(f"ablate: training failed: {exc} (see {run_dir / 'traceback.txt'})", err=True)
        raise typer.Exit(1) from None
    typer.echo(f"done: {run_dir}")


@bench_app.command("train")
def bench_train(
    robot: Annotated[str, typer.Option(help="humanoid or unitree_g1_23dof")] = "humanoid",
    n_envs: Annotated[
        int | None, typer.Option("--n-envs", help="default: the quick budget's")
    ] = None,
    iterations: Annotated[int, typer.Option(help="measured iterations per topology")] = 5,
    sim_threads: Annotated[
        int | None,
        typer.Option(
            "--sim-threads", min=1, help="physics threads of ours (default: all cores); torch: 1"
        ),
    ] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print the result as JSON")] = False,
) -> None:
    """Training fps per topology, env-only steps/s and SB3 PPO's fps on Humanoid-v5, in one run."""
    from ablate.learn.bench import bench_train as run_bench

    result = run_bench(
        robot=robot,
        n_envs=n_envs,
        iterations=iterations,
        sim_threads=sim_threads or (os.cpu_count() or 1),
    )
    if as_json:
        typer.echo(json.dumps(result, indent=2, sort_keys=True))
        return
    for key, value in result.items():
        typer.echo(f"{key}: {value}")
