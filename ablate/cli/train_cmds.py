"""``ablate train`` and ``ablate bench train``. Heavy imports stay inside the command bodies."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Annotated, Literal

import typer

from ablate.errors import UserError
from ablate.io import RunDir

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()
bench_app = typer.Typer()


def _record_from_spec(spec_path: Path, out: Path | None) -> Path:
    """Resolve a run-spec YAML and write its record to ``out`` before any training step."""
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
    if target.is_dir():
        if out is not None:
            raise UserError("is only for a spec; a run directory trains in place", file="--out")
        run_dir = target
    elif target.is_file():
        run_dir = _record_from_spec(target, out)
    else:
        raise UserError("does not exist; give a run directory or a run-spec YAML", file=str(target))

    from ablate.run.journal import clear_attempt, hold_run_lock
    from ablate.rundir.verify import state_of

    run = RunDir(run_dir)
    run.check_links()
    with hold_run_lock(run) as claimed:
        if not claimed:
            raise UserError(
                "is held by another process (a launch worker is training it); wait for it, "
                "or stop that launch first",
                file=str(run_dir),
            )
        verdict = state_of(run)
        if verdict.state == "done" and not force:
            raise UserError(
                "is done and its files verify; nothing to train. `ablate train --force` retrains "
                "it from scratch, replacing its checkpoints, telemetry and evaluation",
                file=str(run_dir),
            )
        from ablate.spec.stage import bind_at_start

        bind_at_start(run)  # a child: its parent's checkpoint bound first, or one line why not
        outputs = _outputs(run)
        if outputs:
            what = "done run" if verdict.state == "done" else f"{verdict.state} run"
            typer.echo(
                f"ablate: retraining the {what} {run_dir} from scratch; removing "
                + ", ".join(outputs),
                err=True,
            )
        clear_attempt(run, overwrite_done=True)
        from ablate.learn.train import TrainingFailed, train_run

        try:
            train_run(run_dir, sim_threads=sim_threads or (os.cpu_count() or 1))
        except TrainingFailed as exc:
            typer.echo(
                f"ablate: training failed: {exc} (see {run_dir / 'traceback.txt'})", err=True
            )
            raise typer.Exit(1) from None
    typer.echo(f"done: {run_dir}")


def _outputs(run: RunDir) -> list[str]:
    """What an earlier attempt left that a retrain removes, for the user to see."""
    out = []
    if run.checkpoints.is_dir():
        n = sum(1 for p in run.checkpoints.iterdir() if p.is_file())
        out.append(f"{run.checkpoints.name}/ ({n} files)")
    for path in (run.telemetry, run.eval_json, run.eval_mcap, run.traceback):
        if path.exists():
            out.append(path.name)
    return out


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
