"""``ablate bench env``: the task env against its physics limit and a gymnasium peer."""

from __future__ import annotations

import json
from typing import Annotated, Literal

import typer

# composed into the `ablate` app by ablate/cli/__init__.py
bench_app = typer.Typer()


@bench_app.command("env")
def bench_env_cmd(
    robot: Annotated[
        Literal["humanoid", "unitree_g1_23dof"],
        typer.Option(help="robot preset to build the task for"),
    ] = "humanoid",
    n_envs: Annotated[int, typer.Option(min=1, help="parallel simulations")] = 64,
    steps: Annotated[
        int, typer.Option(min=1, help="control steps timed per round and measurement")
    ] = 20,
    rounds: Annotated[
        int, typer.Option(min=1, help="interleaved rounds; rates are totals over all of them")
    ] = 25,
    threads: Annotated[int, typer.Option(min=0, help="batch threads; 0: all CPUs")] = 0,
    mjcf: Annotated[
        str | None,
        typer.Option(
            metavar="PATH",
            help="MJCF file (G1: else $ABLATE_G1_MJCF, else the bundled mesh-free G1)",
        ),
    ] = None,
    contacts: Annotated[
        Literal["full", "floor_only", "feet_only"] | None,
        typer.Option(help="robot.contacts; default: the robot's"),
    ] = None,
    baseline: Annotated[
        bool,
        typer.Option(
            "--baseline",
            help="also time the robot under its MJCF's own physics (its <option> and armature, "
            "same policy dt) in the same rounds, and report env_over_baseline",
        ),
    ] = False,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
) -> None:
    """Env steps/s of the task, of its physics alone and of Humanoid-v5 under DummyVecEnv, in one run."""
    from ablate.sim.bench import bench_env, mjcf_physics, preset_spec
    from ablate.spec.resolve import resolve

    spec = preset_spec(robot, n_envs=n_envs, mjcf=mjcf, contacts=contacts)
    result = bench_env(
        resolve(spec),
        n_envs=n_envs,
        steps=steps,
        rounds=rounds,
        n_threads=threads or None,
        baseline=resolve(mjcf_physics(spec)) if baseline else None,
    )
    out = result.as_dict()
    if as_json:
        typer.echo(json.dumps(out, sort_keys=True))
        return
    for key in (
        "robot",
        "contacts",
        "contact_geoms",
        "mjcf_sha256",
        "physics",
        "n_envs",
        "n_threads",
        "steps",
        "rounds",
        "env_steps_per_s",
        "physics_only_steps_per_s",
        "peer_steps_per_s",
        "env_over_physics",
        "env_over_peer",
        "baseline_physics",
        "baseline_env_steps_per_s",
        "baseline_physics_only_steps_per_s",
        "env_over_baseline",
    ):
        if key not in out:
            continue
        value = out[key]
        typer.echo(f"{key:34s} {value:.3f}" if isinstance(value, float) else f"{key:34s} {value}")
