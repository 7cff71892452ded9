"""A sweep whose every run is done needs no robot model: its runs are found without resolving."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ablate.io import RunDir, peek_json
from ablate.rundir.verify import verify_done

# Resolution errors that only say the robot model is not at hand.
MODEL_FIELDS = frozenset({"robot.mjcf", "robot.mjcf_sha256"})


def _agrees(written: Any, resolved: Any) -> bool:
    """A spec value (None: left to resolution) agrees with a resolved config value."""
    if written is None:
        return True
    if isinstance(written, dict):
        return isinstance(resolved, dict) and all(
            k in resolved and _agrees(v, resolved[k]) for k, v in written.items()
        )
    if isinstance(written, list | tuple):
        return (
            isinstance(resolved, list | tuple)
            and len(written) == len(resolved)
            and all(_agrees(a, b) for a, b in zip(written, resolved, strict=True))
        )
    return bool(written == resolved)


def done_without_model(
    sweep: Any,
    *,
    records: Path,
    seeds: int | None,
    budget: str | None,
    sets: tuple[str, ...],
) -> list[RunDir] | None:
    """The run directories of the plan when every one is done on disk, else None.

    Matched without resolving (no robot model): per varied value and seed, a done
    record of this sweep whose config agrees with every field the spec writes (budget and
    ``--set`` overrides included; what the spec leaves to resolution is not compared).
    """
    from ablate.spec import sweep as sweep_mod

    _, matrix = sweep_mod.unresolved_specs(sweep, seeds=seeds, budget=budget, sets=sets)
    done: list[tuple[Any, int, dict[str, Any], RunDir]] = []
    root = records / sweep.name
    for path in sorted(root.glob("*/record.json")) if root.is_dir() else []:
        run = RunDir(path.parent)
        if not verify_done(run).ok:  # reused only when its files prove it done
            continue
        try:
            record = peek_json(path, what="record.json")
            value = record["run"]["varied"]["value"]
            config = record["config"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        done.append((value, config.get("seed"), config, run))
    found: list[RunDir] = []
    for value, seed, spec in matrix:
        match = next(
            (
                run
                for v, s, config, run in done
                if v == value and s == seed and _agrees(spec, config)
            ),
            None,
        )
        if match is None:
            return None
        found.append(match)
    return found
