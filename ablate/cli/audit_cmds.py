"""``ablate audit``: where two runs' first steps part (owner: learn layer, ablate.learn.audit).

torch and mujoco are imported inside the command body only.
"""

from __future__ import annotations

from pathlib import Path

import typer

from ablate.errors import UserError

# composed into the `ablate` app by ablate/cli/__init__.py
app = typer.Typer()

RECORDS_DEFAULT = Path("run_records")


def _pairs(
    a: str, b: str | None, seed: int | None, budget: str | None, sets: list[str], records: Path
) -> list[tuple[str, str, object, object]]:
    """(label a, label b, config a, config b) for each pair to audit."""
    from ablate.spec.diff import load_comparable
    from ablate.spec.loading import load_yaml

    path = Path(a)
    if path.suffix in (".yaml", ".yml") and path.is_file() and "vary" in load_yaml(path):
        from ablate.spec.sweep import load_sweep, plan_sweep

        if b is not None:
            raise UserError("give a sweep alone (with --seed), or two runs", file=b)
        if seed is None:
            raise UserError("a sweep needs --seed N: the seed whose arms are audited", file=a)
        plan = plan_sweep(load_sweep(path), budget=budget, sets=sets)
        runs = {r.value: r for r in plan.runs if r.seed == seed}
        if not runs:
            seeds = sorted({r.seed for r in plan.runs})
            raise UserError(
                f"has no runs with seed {seed}; allowed: {', '.join(map(str, seeds))}", file=a
            )
        values = [v for v in plan.values if v in runs]
        base = runs[values[0]]
        return [
            (base.run_id, runs[v].run_id, base.record.config, runs[v].record.config)
            for v in values[1:]
        ]
    if b is None:
        raise UserError("needs a second run to compare with (or a sweep YAML with --seed)", file=a)
    if budget is not None or sets or seed is not None:
        raise UserError("--budget, --set and --seed apply to a sweep, not to two runs", file=a)
    rec_a = load_comparable(a, records_dir=records)
    rec_b = load_comparable(b, records_dir=records)
    return [(a, b, rec_a.config, rec_b.config)]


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
    records: Path = typer.Option(RECORDS_DEFAULT, "--records", help="where run ids are looked up"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Build two runs without training and report where their first steps part.

    Compared in the order the first step consumes them: first reset observations, targets,
    actor weights, the first rollout's actions, the critic. A sweep with --seed audits its
    first arm against each other arm at that seed.
    """
    import json

    from ablate.learn.audit import audit_pair

    out = []
    for label_a, label_b, config_a, config_b in _pairs(a, b, seed, budget, sets, records):
        result = audit_pair(config_a, config_b, n_envs=envs)  # type: ignore[arg-type]
        out.append({"a": label_a, "b": label_b, **result.to_json()})
        if as_json:
            continue
        where = result.first_divergence
        typer.echo(f"a = {label_a}\nb = {label_b}")
        typer.echo(f"  ({result.n_envs} envs, first rollout of {result.rollout_steps} steps)")
        for s in result.stages:
            typer.echo(f"  {'agree ' if s.agree else 'DIFFER'}  {s.stage}: {s.detail}")
        typer.echo(f"first divergence: {where}" if where else "no divergence in the first rollout")
    if as_json:
        typer.echo(json.dumps(out[0] if len(out) == 1 else out, indent=2))
