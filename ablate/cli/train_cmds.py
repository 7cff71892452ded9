"""``ablate train`` and ``ablate bench train``. Heavy imports stay inside the command bodies."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated, Literal

import typer

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()
bench_app = typer.Typer()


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
    force: Annotated[
        bool,
        typer.Option(
            "--force", help="retrain a done run from scratch, replacing its outputs (it says which)"
        ),
    ] = False,
) -> None:
    """Train one run; its record is frozen and written before the first step.

    The run's lock is held throughout (the one launch workers take), so a run a launch is
    training is refused, and a done run is refused unless ``--force``.
    """
    from ablate.run.worker import run_dir_of, train_in_place

    run_dir = run_dir_of(target, out)
    failure = train_in_place(
        run_dir,
        force=force,
        sim_threads=sim_threads or (os.cpu_count() or 1),
        say=lambda line: typer.echo(line, err=True),
    )
    if failure is not None:
        typer.echo(
            f"ablate: training failed: {failure} (see {run_dir / 'traceback.txt'})", err=True
        )
        raise typer.Exit(1)
    typer.echo(f"done: {run_dir}")


@bench_app.command("train")
def bench_train(
    robot: Annotated[
        Literal["humanoid", "unitree_g1_23dof"], typer.Option(help="robot preset to train on")
    ] = "humanoid",
    n_envs: Annotated[
        int | None, typer.Option("--n-envs", min=1, help="default: the quick budget's")
    ] = None,
    iterations: Annotated[int, typer.Option(min=1, help="measured iterations per topology")] = 5,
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
