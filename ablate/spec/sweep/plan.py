"""Planning: a sweep's values x seeds, each resolved into a run record.

Overrides are applied in the order base, budget, ``--set``, varied value, seed; each step
is validated, so an error names the file and the dotted path that caused it. Planning
asserts that runs with the same seed differ in the varied field only (and in what
resolution derives from it).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ablate.errors import UserError
from ablate.spec.loading import with_file
from ablate.spec.overrides import (
    canonical,
    leaf,
    override,
    parse_set,
    path_problem,
    spec_dump,
    under,
)
from ablate.spec.paths import flatten
from ablate.spec.record import (
    Provenance,
    RunInfo,
    RunRecord,
    Varied,
    is_location,
    make_record,
    provenance,
)
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec
from ablate.spec.stage import PlannedParent, check_compatible, plan_parent, with_stage
from ablate.spec.sweep.load import MAX_SEEDS, NO_BUDGET, Sweep


@dataclass(frozen=True)
class PlannedRun:
    run_id: str
    seed: int
    value: Any
    record: RunRecord

    @property
    def config_hash(self) -> str:
        return self.record.config_hash


@dataclass(frozen=True)
class Plan:
    sweep: Sweep
    varied: str
    values: tuple[Any, ...]
    seeds: tuple[int, ...]
    budget: str | None
    sets: tuple[str, ...]
    runs: list[PlannedRun]
    held_constant: int  # config fields equal in every run (derived, seed, location excluded)
    total_env_steps: int = 0
    differing: dict[str, list[str]] = field(default_factory=dict)
    parent: PlannedParent | None = None

    def summary(self) -> dict[str, Any]:
        """The JSON form printed by ``ablate plan --json``."""
        return {
            "sweep": self.sweep.name,
            "sweep_file": str(self.sweep.path) if self.sweep.path else None,
            "varied": self.varied,
            "values": list(self.values),
            "seeds": list(self.seeds),
            "budget": self.budget,
            "sets": list(self.sets),
            "held_constant": self.held_constant,
            "total_env_steps": self.total_env_steps,
            "parent": self.parent.summary() if self.parent else None,
            "runs": [
                {
                    "run_id": r.run_id,
                    "config_hash": r.config_hash,
                    "seed": r.seed,
                    "value": r.value,
                    "env_steps": r.record.config.derived.total_env_steps,
                }
                for r in self.runs
            ],
        }


def run_id_for(sweep: str, value: Any, seed: int, config_hash: str) -> str:
    """``<sweep>-<varied-value>-s<seed>-<hash8>``; the value made filename-safe."""
    if isinstance(value, str):
        text = value
    elif isinstance(value, bool) or value is None:
        text = json.dumps(value)
    elif isinstance(value, int | float):
        text = repr(value)
    else:
        text = canonical(value)
    slug = re.sub(r"[^A-Za-z0-9.]+", "_", text).strip("_") or "value"
    return f"{sweep}-{slug[:40]}-s{seed}-{config_hash[:8]}"


def _unresolved_base(
    sweep: Sweep, *, seeds: int | None, budget: str | None, sets: Sequence[str]
) -> tuple[tuple[int, ...], str | None, dict[str, Any]]:
    """(seeds, budget name, base spec mapping with the budget and ``--set`` applied)."""
    file = sweep.file
    if seeds is not None:
        if not 1 <= seeds <= MAX_SEEDS:
            raise UserError(f"must be 1 to {MAX_SEEDS}, got {seeds}", file="--seeds")
        seed_list = tuple(range(1, seeds + 1))
    else:
        seed_list = sweep.seeds
    budget_name = budget if budget is not None else sweep.default_budget
    if budget_name == NO_BUDGET:
        budget_name = None
    data = sweep.base
    if budget_name is not None:
        if budget_name not in sweep.budgets:
            allowed = ", ".join(sweep.budgets) or "(this sweep defines none)"
            raise UserError(
                f"no budget named '{budget_name}' in {file}; allowed: {allowed}", file="--budget"
            )
        for p, v in sweep.budgets[budget_name].items():
            data = override(data, p, v, file=file, field_prefix=f"budgets.{budget_name}")
    for item in sets:
        p, v = parse_set(item)
        problem = path_problem(p)
        if problem is not None:
            raise UserError(problem, file="--set", field=p)
        if under(p, sweep.varied):
            raise UserError(
                f"is the varied field of sweep {sweep.name}; it cannot be overridden",
                file="--set",
                field=p,
            )
        data = override(data, p, v, file="--set", field_prefix="")

    return seed_list, budget_name, data


def unresolved_specs(
    sweep: Sweep, *, seeds: int | None = None, budget: str | None = None, sets: Sequence[str] = ()
) -> tuple[str | None, list[tuple[Any, int, dict[str, Any]]]]:
    """The plan's matrix before resolution: (budget, [(varied value as JSON, seed, spec)]).

    No robot model is read: this is what a launch can check against done records when
    the model is not at hand (a finished sweep needs none).
    """
    seed_list, budget_name, data = _unresolved_base(sweep, seeds=seeds, budget=budget, sets=sets)
    out = []
    for value in sweep.values:
        with_value = override(
            data, sweep.varied, value, file=sweep.file, field_prefix=f"vary.{sweep.varied}"
        )
        for seed in seed_list:
            spec = spec_dump(RunSpec.model_validate(dict(with_value, seed=seed)))
            out.append((leaf(spec, sweep.varied), seed, spec))
    return budget_name, out


def plan_sweep(
    sweep: Sweep,
    *,
    seeds: int | None = None,
    budget: str | None = None,
    sets: Sequence[str] = (),
    prov: Provenance | None = None,
) -> Plan:
    """Resolve every run of ``sweep``: values x seeds, in that order (value-major).

    ``seeds``: override with 1..N. ``budget``: a named budget (default: the sweep's
    ``default_budget``). ``sets``: ``PATH=VALUE`` overrides, applied after the budget.
    """
    file = sweep.file
    seed_list, budget_name, data = _unresolved_base(sweep, seeds=seeds, budget=budget, sets=sets)

    prov = prov or provenance()
    parent = None
    if sweep.parent is not None:
        # the parent before the children: their stage transfer names its config hash
        parent = plan_parent(sweep.parent, budget=budget_name, prov=prov)
        try:
            data = with_stage(data, parent.transfer())
        except UserError as err:
            raise with_file(err, file) from None
    runs: list[PlannedRun] = []
    specs: dict[tuple[int, int], dict[str, Any]] = {}
    for vi, value in enumerate(sweep.values):
        with_value = override(
            data, sweep.varied, value, file=file, field_prefix=f"vary.{sweep.varied}"
        )
        for seed in seed_list:
            spec_data = dict(with_value, seed=seed)
            spec = RunSpec.model_validate(spec_data)
            specs[(vi, seed)] = spec_dump(spec)
            try:
                config = resolve(spec, base_dir=sweep.base_dir)
            except UserError as err:
                raise with_file(err, file) from None
            if parent is not None and not runs:
                check_compatible(parent, config, file=file)
            rec = make_record(config, prov=prov)
            value_json = leaf(specs[(vi, seed)], sweep.varied)
            run_id = run_id_for(sweep.name, value_json, seed, rec.config_hash)
            rec = rec.model_copy(
                update={
                    "run": RunInfo(
                        run_id=run_id,
                        sweep=sweep.name,
                        varied=Varied(path=sweep.varied, value=value_json),
                    )
                }
            )
            runs.append(PlannedRun(run_id=run_id, seed=seed, value=value_json, record=rec))

    differing = _assert_single_variable(sweep, runs, specs, seed_list)
    held = _held_constant(sweep.varied, runs)
    return Plan(
        sweep=sweep,
        varied=sweep.varied,
        values=tuple(
            leaf(specs[(vi, seed_list[0])], sweep.varied) for vi in range(len(sweep.values))
        ),
        seeds=seed_list,
        budget=budget_name,
        sets=tuple(sets),
        runs=runs,
        held_constant=held,
        total_env_steps=sum(r.record.config.derived.total_env_steps for r in runs),
        differing=differing,
        parent=parent,
    )


def _flat_config(run: PlannedRun) -> dict[str, Any]:
    return dict(flatten(run.record.config.model_dump(mode="json")))


def _assert_single_variable(
    sweep: Sweep,
    runs: list[PlannedRun],
    specs: dict[tuple[int, int], dict[str, Any]],
    seeds: tuple[int, ...],
) -> dict[str, list[str]]:
    """Runs with one seed differ in the varied field and in nothing a user wrote besides.

    Returns, per seed, the config paths that differ (the varied field, and what
    resolution fills from it: derived sizes, joint lists of another robot, ...).
    """
    n_values = len(sweep.values)
    out: dict[str, list[str]] = {}
    for seed in seeds:
        flat_specs = [dict(flatten(specs[(vi, seed)])) for vi in range(n_values)]
        spec_paths = set().union(*flat_specs)
        for p in spec_paths:
            vals = {canonical(f.get(p)) for f in flat_specs}
            if len(vals) > 1 and not under(p, sweep.varied):
                raise RuntimeError(
                    f"planning bug: runs of seed {seed} differ in {p}, not only in {sweep.varied}"
                )
        configs = [_flat_config(r) for r in runs if r.seed == seed]
        differ = sorted(
            p for p in set().union(*configs) if len({canonical(c.get(p)) for c in configs}) > 1
        )
        for p in differ:
            # derived, or filled by resolution where the spec said None (or had no such leaf)
            filled = p.startswith("derived.") or any(f.get(p) is None for f in flat_specs)
            if not (under(p, sweep.varied) or filled or is_location(p)):
                raise RuntimeError(f"planning bug: resolved runs of seed {seed} differ in {p}")
        out[str(seed)] = differ
    return out


def _held_constant(varied: str, runs: list[PlannedRun]) -> int:
    configs = [_flat_config(r) for r in runs]
    paths = set().union(*configs)
    held = 0
    for p in paths:
        if p.startswith("derived.") or p == "seed" or under(p, varied) or is_location(p):
            continue
        if len({canonical(c.get(p)) for c in configs}) == 1:
            held += 1
    return held
