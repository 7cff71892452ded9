"""Planning: a sweep's values x seeds, each resolved into a run record.

Overrides are applied in the order base, budget, ``--set``, varied value, seed; each step
is validated, so an error names the file and the dotted path that caused it. Planning
asserts that runs with the same seed differ in the varied field only (and in what
resolution derives from it).
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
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
    canonical_json,
    config_hash,
    hashed_view,
    is_location,
    make_record,
    provenance,
    run_id_for,
)
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunConfig, RunSpec
from ablate.spec.stage import (
    PARENTS_DIR,
    ParentStage,
    PlannedParent,
    check_compatible,
    parent_override,
    parent_run_id,
    with_stage,
)
from ablate.spec.sweep.design import check_design
from ablate.spec.sweep.load import MAX_RUNS, MAX_SEEDS, NO_BUDGET, Sweep, load_sweep

# stands for the seed in a config's canonical JSON while the text around it is built
_SEED_MARK = "\u0000seed\u0000"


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
    runs = len(sweep.values) * len(seed_list) + (sweep.parent is not None)
    if runs > MAX_RUNS:  # before anything is resolved: a plan's cost is its runs
        parent = " + 1 parent" if sweep.parent is not None else ""
        raise UserError(
            f"{len(sweep.values)} values x {len(seed_list)} seeds{parent} is {runs} runs; "
            f"a sweep plans at most {MAX_RUNS}",
            file="--seeds",
        )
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
        # validated once per value: a seed's spec is that one with its seed
        spec = spec_dump(RunSpec.model_validate(dict(with_value, seed=seed_list[0])))
        for seed in seed_list:
            out.append((leaf(spec, sweep.varied), seed, dict(spec, seed=seed)))
    return budget_name, out


def plan_sweep(
    sweep: Sweep,
    *,
    seeds: int | None = None,
    budget: str | None = None,
    sets: Sequence[str] = (),
    prov: Provenance | None = None,
) -> Plan:
    """Resolve every run of ``sweep``: values x seeds, in that order (value-major); each
    value resolved once, its seeds' records derived. A design whose arms cannot be told
    apart is refused (:func:`ablate.spec.sweep.design.check_design`) before it is returned,
    so before anything is written.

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
    specs: list[dict[str, Any]] = []  # per value index: its spec at the first seed
    configs: list[dict[str, Any]] = []  # per value index: its config's JSON at the first seed
    first_seed = seed_list[0]
    for vi, value in enumerate(sweep.values):
        with_value = override(
            data, sweep.varied, value, file=file, field_prefix=f"vary.{sweep.varied}"
        )
        # Resolution does not read the seed: one resolution per value, each seed's record
        # derived from it (tests/spec/test_design_checks.py holds it to per-seed resolution).
        spec = RunSpec.model_validate(dict(with_value, seed=first_seed))
        specs.append(spec_dump(spec))
        try:
            config = resolve(spec, base_dir=sweep.base_dir)
        except UserError as err:
            raise with_file(err, file) from None
        if parent is not None and vi == 0:
            check_compatible(parent, config, file=file)
        configs.append(config.model_dump(mode="json"))
        hash_at = _seed_hasher(config, configs[vi], checked=vi == 0)
        value_json = leaf(specs[vi], sweep.varied)
        varied = Varied(path=sweep.varied, value=value_json)
        for seed in seed_list:
            seeded = config if seed == first_seed else config.model_copy(update={"seed": seed})
            digest = hash_at(seed)
            run_id = run_id_for(sweep.name, value_json, seed, digest)
            rec = RunRecord(
                config=seeded,
                config_hash=digest,
                provenance=prov,
                run=RunInfo(run_id=run_id, sweep=sweep.name, varied=varied),
            )
            runs.append(PlannedRun(run_id=run_id, seed=seed, value=value_json, record=rec))

    per_seed = len(seed_list)
    check_design(
        file=file,
        varied=sweep.varied,
        values=sweep.values,
        runs=[(i // per_seed, r.seed, r.run_id, r.config_hash) for i, r in enumerate(runs)],
        labels=[leaf(s, sweep.varied) for s in specs],
        configs=configs,
    )
    differing, held = _assert_single_variable(sweep, first_seed, configs, specs)
    return Plan(
        sweep=sweep,
        varied=sweep.varied,
        values=tuple(leaf(s, sweep.varied) for s in specs),
        seeds=seed_list,
        budget=budget_name,
        sets=tuple(sets),
        runs=runs,
        held_constant=held,
        total_env_steps=sum(r.record.config.derived.total_env_steps for r in runs),
        # every seed's runs differ from each other as the first seed's do: they are its copies
        differing={str(seed): differing for seed in seed_list},
        parent=parent,
    )


def plan_parent(stage: ParentStage, *, budget: str | None, prov: Provenance) -> PlannedParent:
    """Resolve the parent for the sweep budget ``budget`` (None: no budget overrides)."""
    if stage.run is not None:
        config = _referenced_config(stage, budget=budget, prov=prov)
    else:
        assert stage.base is not None
        data = stage.base
        if budget is not None and stage.budgets is not None:
            for p, v in stage.budgets[budget].items():
                data = parent_override(
                    data, p, v, file=stage.file, label=f"parent.budgets.{budget}.{p}"
                )
        try:
            config = resolve(RunSpec.model_validate(data), base_dir=stage.base_dir)
        except UserError as err:
            if err.file is not None:
                raise
            field = f"parent.{err.field}" if err.field else "parent"
            raise UserError(err.message, file=stage.file, field=field) from None
    record = make_record(config, prov=prov)
    run_id = parent_run_id(config, record.config_hash)
    record = record.model_copy(update={"run": RunInfo(run_id=run_id, sweep=PARENTS_DIR)})
    return PlannedParent(
        run_id=run_id,
        record=record,
        branch=stage.branch,
        frozen=stage.frozen,
        frozen_actions=stage.frozen_actions,
        source=stage.source,
    )


def _referenced_config(stage: ParentStage, *, budget: str | None, prov: Provenance) -> RunConfig:
    ref = stage.run
    assert ref is not None and stage.run_base_dir is not None
    path = Path(ref.sweep)
    if not path.is_absolute():
        path = stage.run_base_dir / path
    other = load_sweep(path)
    if other.parent is not None:
        raise UserError(
            f"{path} has a parent stage of its own; one stage is supported",
            file=stage.file,
            field="parent.run.sweep",
        )
    name = ref.budget if ref.budget is not None else budget
    if name is not None and name not in other.budgets:
        raise UserError(
            f"{path} has no budget {name!r}; allowed: {', '.join(other.budgets) or '(none)'} "
            "(set parent.run.budget)",
            file=stage.file,
            field="parent.run.budget",
        )
    plan = plan_sweep(other, budget=name or "none", prov=prov)
    for r in plan.runs:
        if r.seed == ref.seed and canonical(r.value) == canonical(ref.value):
            return r.record.config
    values = ", ".join(canonical(v) for v in plan.values)
    raise UserError(
        f"{path} has no run with value {ref.value!r} and seed {ref.seed}; values: {values}; "
        f"seeds: {', '.join(map(str, plan.seeds))}",
        file=stage.file,
        field="parent.run",
    )


def _seed_hasher(
    config: RunConfig, dumped: dict[str, Any], *, checked: bool
) -> Callable[[int], str]:
    """``seed -> config_hash`` of ``config`` with that seed, its canonical JSON built once.

    The seed is a top-level integer of the hashed view, so a seed's canonical JSON is the
    text before the seed, the seed's digits, and the text after it: sha256 is fed the
    first part once. ``checked``: the first seed's hash is checked against
    :func:`config_hash` (a plan checks its first value's; tests hold every seed's to it).
    """
    view = hashed_view(dumped)  # ``dumped``: config.model_dump(mode="json"), a copy is hashed
    view["seed"] = _SEED_MARK
    before, mark, after = canonical_json(view).partition(canonical_json(_SEED_MARK))
    if not mark or canonical_json(_SEED_MARK) in after:
        raise RuntimeError("planning bug: the seed's place in the canonical config is not one")
    head = hashlib.sha256(before.encode("utf-8"))
    tail = after.encode("utf-8")

    def hash_at(seed: int) -> str:
        digest = head.copy()
        digest.update(canonical_json(seed).encode("utf-8") + tail)
        return digest.hexdigest()

    if config.seed is None or (checked and hash_at(config.seed) != config_hash(config)):
        raise RuntimeError("planning bug: a seed's hash differs from its config's config_hash")
    return hash_at


def _same_key(value: Any) -> Any:
    """What tells two config leaves apart as their canonical JSON does (``1`` is not ``1.0``
    nor ``true``), without writing JSON for every scalar."""
    if isinstance(value, list | dict):
        return canonical(value)
    return type(value), repr(value)


def _assert_single_variable(
    sweep: Sweep,
    seed: int,
    configs: list[dict[str, Any]],
    specs: list[dict[str, Any]],
) -> tuple[list[str], int]:
    """The runs of one seed (one per value, as JSON) differ in the varied field and in
    nothing a user wrote besides. Every other seed's runs are copies of these with that seed.

    Returns the config paths that differ (the varied field, and what resolution fills from
    it: derived sizes, joint lists of another robot, ...), and how many config fields are
    held constant (derived, seed and locations not counted).
    """
    _, spec_differ, _ = _compared(specs)
    for p in spec_differ:
        if not under(p, sweep.varied):
            raise RuntimeError(
                f"planning bug: runs of seed {seed} differ in {p}, not only in {sweep.varied}"
            )
    paths, differ, _ = _compared(configs)
    # the specs' leaves in the sections where resolved runs differ: what resolution filled
    _, _, flat_specs = _compared(specs, only={_section(p) for p in differ})
    for p in sorted(differ):
        # derived, or filled by resolution where the spec said None (or had no such leaf)
        filled = p.startswith("derived.") or any(f.get(p) is None for f in flat_specs)
        if not (under(p, sweep.varied) or filled or is_location(p)):
            raise RuntimeError(f"planning bug: resolved runs of seed {seed} differ in {p}")
    held = sum(
        1
        for p in paths - differ
        if not (p.startswith("derived.") or p == "seed" or under(p, sweep.varied))
        and not is_location(p)
    )
    return sorted(differ), held


def _section(path: str) -> str:
    """The top-level key a flattened path lies under (``ppo.gamma``, ``transfer[0].branch``)."""
    return re.split(r"[.\[]", path, maxsplit=1)[0]


def _compared(
    data: list[dict[str, Any]], *, only: set[str] | None = None
) -> tuple[set[str], set[str], list[dict[str, Any]]]:
    """(every leaf path, the paths whose value is not the same in every one of ``data``, and
    per item its flattened leaves of the sections compared leaf by leaf), as
    :func:`ablate.spec.paths.flatten` names them; a leaf absent from one item counts as
    null there. A top-level section equal in all items (one canonical JSON) is not
    compared leaf by leaf, unless ``only`` names the sections to look at (then each is).
    """
    paths: set[str] = set()
    differ: set[str] = set()
    flat: list[dict[str, Any]] = [{} for _ in data]
    keys = set().union(*data) if only is None else only
    for key in sorted(keys):
        sections = [d.get(key) for d in data]
        if only is None and len({canonical(s) for s in sections}) == 1:
            paths.update(p for p, _ in flatten(sections[0], key))
            continue
        leaves = [dict(flatten(s, key)) for s in sections]
        here = set().union(*leaves)
        paths |= here
        differ |= {p for p in here if len({_same_key(f.get(p)) for f in leaves}) > 1}
        for f, section in zip(flat, leaves, strict=True):
            f.update(section)
    return paths, differ, flat
