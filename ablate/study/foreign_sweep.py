"""``ablate plan / launch / status`` of a foreign sweep (``base.trainer``; ablate.trainers.sweep).

The commands of ablate's own sweeps hand a foreign sweep file (or the name of a launched
foreign sweep) to these functions, which return the lines to print and the exit code;
nothing heavy is imported.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path


def is_foreign(sweep: Path | str, records: Path) -> bool:
    """A foreign sweep file, or the name of one planned under ``records``."""
    from ablate.trainers.sweep.schema import is_foreign_sweep

    path = Path(sweep)
    if path.is_file():
        return is_foreign_sweep(path)
    return (Path(records) / str(sweep) / "plan.json").is_file()


def no_sets(sets: list[str]) -> None:
    if sets:
        from ablate.errors import UserError

        raise UserError(
            "is for ablate's own sweeps; a foreign sweep's overrides are its base.overrides "
            "and budgets (the trainer's own names)",
            file="--set",
        )


def plan(
    sweep: Path, seeds: int | None, budget: str | None, records: Path | None, as_json: bool
) -> list[str]:
    """The lines ``ablate plan`` prints of a foreign sweep (``as_json``: one JSON document)."""
    from ablate.trainers.sweep.plan import design_lines, plan_foreign, write_plan

    p = plan_foreign(sweep, seeds=seeds, budget=budget)
    out = write_plan(p, records) if records is not None else None
    if as_json:
        data = p.content | {"planned": [r.to_json() for r in p.runs]}
        if out is not None:
            data["out_dir"] = str(out)
        return [json.dumps(data, indent=2, sort_keys=True)]
    c = p.content
    lines = [
        f"foreign sweep {c['sweep']} ({sweep}): trainer {c['kind']}, budget {c['budget'] or 'none'}",
        f"varied: {c['varied']} = {' | '.join(map(repr, c['values']))}; "
        f"seeds {', '.join(map(str, c['seeds']))}",
        "planned hash over each run's composed config (the app's --cfg job)"
        if c["resolved_before_run"]
        else f"planned hash over the command and overrides ({c['kind']} resolves its config only "
        "when it runs: the record is completed from its dump)",
    ]
    width = max(len(r.run_id) for r in p.runs)
    lines += [
        f"{r.run_id:<{width}}  {r.value!r:<8}  {r.seed:<4}  {r.planned_hash[:8]}" for r in p.runs
    ]
    lines.append(f"analysis (registered before the runs): {', '.join(c['analysis']['metrics'])}")
    lines += design_lines(c)
    lines.append(f"{len(p.runs)} runs")
    if out is not None:
        lines.append(f"planned under {out}")
    return lines


def launch(
    sweep: Path,
    seeds: int | None,
    budget: str | None,
    records: Path,
    workers: int | None,
    retry_failed: bool,
    as_json: bool,
    echo: Callable[[str], None],
    backend: str = "local",
    address: str | None = None,
) -> tuple[list[str], int]:
    """Launch a foreign sweep (``echo`` takes its progress lines); its summary lines and exit
    code. ``backend``: ``local`` (a thread per run, each the trainer's subprocess) or ``ray``
    (each run a Ray task; ``address`` joins a cluster, None starts a local instance)."""
    from ablate.trainers.sweep.launch import launch_foreign

    summary = launch_foreign(
        sweep,
        seeds=seeds,
        budget=budget,
        records=records,
        workers=workers or 1,
        retry_failed=retry_failed,
        echo=(lambda _s: None) if as_json else echo,
        backend=backend,
        address=address,
    )
    if as_json:
        return [json.dumps(summary.to_json(), indent=2, sort_keys=True)], summary.exit_code
    return list(summary.lines()), summary.exit_code


def status(sweep: Path | str, records: Path, as_json: bool) -> tuple[list[str], int]:
    """Its lines and exit code: 0 every run done; 1 any failed or drifted; 3 runs still to go."""
    from ablate.trainers.sweep.launch import read_status
    from ablate.trainers.sweep.plan import read_plan
    from ablate.trainers.sweep.schema import load_foreign_sweep

    path = Path(sweep)
    name = load_foreign_sweep(path).name if path.is_file() else str(sweep)
    out = Path(records) / name
    if not (out / "plan.json").is_file():
        from ablate.errors import UserError

        raise UserError(
            f"holds no plan of foreign sweep {name!r}: plan or launch it first", file=str(out)
        )
    plan = read_plan(out)
    rows = []
    for r in plan["runs"]:
        st = read_status(out / r["run_id"])
        rows.append({"run_id": r["run_id"], "value": r["value"], "seed": r["seed"], **st})
    states = [row["state"] for row in rows]
    code = (
        0
        if all(s == "done" for s in states)
        else (1 if any(s in ("failed", "drifted") for s in states) else 3)
    )
    if as_json:
        doc = {"sweep": name, "runs": rows, "exit_code": code}
        return [json.dumps(doc, indent=2, sort_keys=True)], code
    width = max(len(row["run_id"]) for row in rows)
    lines = []
    for row in rows:
        why = f"  {row['reason']}" if row.get("reason") else ""
        lines.append(f"{row['run_id']:<{width}}  {row['state']:<8}{why}")
    return lines, code
