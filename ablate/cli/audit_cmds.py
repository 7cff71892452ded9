"""``ablate audit``: where two runs' first steps part (owner: learn layer, ablate.learn.audit).

torch and mujoco are imported inside the command body only.
"""

from __future__ import annotations

from pathlib import Path

import typer

from ablate.cli.options import records_option

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()


@app.command()
def audit(
    a: str = typer.Argument(
        ..., help="run dir, record.json, run id or run-spec YAML; or a sweep YAML"
    ),
    b: str | None = typer.Argument(None, help="the second run (not with a sweep)"),
    seed: int | None = typer.Option(
        None, "--seed", help="with a sweep: the seed whose arms are audited"
    ),
    budget: str | None = typer.Option(
        None, "--budget", metavar="NAME", help="with a sweep: a named budget (smoke, quick, ...)"
    ),
    sets: list[str] = typer.Option(
        [], "--set", metavar="PATH=VALUE", help="with a sweep: PATH=VALUE override, repeatable"
    ),
    envs: int | None = typer.Option(
        None,
        "--envs",
        min=1,
        help="envs per learner (default: the records'); each env is seeded alike",
    ),
    records: Path = records_option("where run ids are looked up"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Build two runs without training and report where their first steps part.

    Compared in the order the first step consumes them: first reset observations, targets,
    actor weights, the first rollout's actions, the critic. A sweep with --seed audits its
    first arm against each other arm at that seed.
    """
    import json

    from ablate.learn.audit import audit_pair, audit_pairs

    out = []
    pairs = audit_pairs(a, b, seed=seed, budget=budget, sets=sets, records=records)
    for label_a, label_b, config_a, config_b in pairs:
        result = audit_pair(config_a, config_b, n_envs=envs)
        out.append({"a": label_a, "b": label_b, **result.to_json()})
        if not as_json:
            for line in result.lines(label_a, label_b):
                typer.echo(line)
    if as_json:
        typer.echo(json.dumps(out[0] if len(out) == 1 else out, indent=2))
