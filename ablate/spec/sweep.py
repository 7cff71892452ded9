"""Sweeps: one base spec, exactly one varied field, several seeds -> a plan of run records.

A sweep file (YAML)::

    name: critic_only
    extends: ../specs/base.yaml     # optional: a run-spec YAML, relative to this file
    base: {critic: {network: {hidden: [256, 256]}}}   # inline spec, or overrides of extends
    vary:
      critic.topology: [unified, per_branch]   # exactly one dotted path, >= 2 distinct values
    seeds: 3                                   # or a list [1, 2, 3]; 3 means 1..3
    budgets:                                   # optional named overrides, dotted paths
      smoke: {budget.n_envs: 8, budget.iterations: 3}
    default_budget: smoke                      # optional

Overrides are applied in the order base, budget, ``--set``, varied value, seed; each step
is validated, so an error names the file and the dotted path that caused it. Planning
asserts that runs with the same seed differ in the varied field only (and in what
resolution derives from it).
"""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import Field, ValidationError

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.spec.analysis import Analysis, arm_label
from ablate.spec.loading import (
    dotted,
    load_spec,
    load_yaml,
    validate_model,
    validation_message,
    with_file,
)
from ablate.spec.paths import flatten, parse_path, set_path
from ablate.spec.record import (
    Provenance,
    RunInfo,
    RunRecord,
    Varied,
    is_location,
    make_record,
    provenance,
    read_record,
    write_record,
)
from ablate.spec.resolve import resolve
from ablate.spec.schema import MAX_SEED, Frozen, RunSpec
from ablate.spec.stage import (
    ParentStage,
    PlannedParent,
    check_compatible,
    load_parent,
    placeholder_transfer,
    plan_parent,
    with_stage,
)

# ``--budget none``: no budget overrides, even where the sweep names a default budget.
NO_BUDGET = "none"
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"
# A sweep name is a folder and the prefix of every run id (a folder too): both must fit
# the file system's 255-byte names with room for the value, seed and hash.
MAX_NAME = 100
MAX_DESCRIPTION = 4000
MAX_VALUES = 100  # varied values of one sweep
MAX_SEEDS = 1000
# Mappings whose keys are names (reward terms), where an override may add a key.
NAME_KEYED: frozenset[str] = frozenset({"rewards.loco", "rewards.arm"})


class SweepFile(Frozen):
    """The sweep YAML as written."""

    name: str = Field(
        pattern=NAME_PATTERN,
        max_length=MAX_NAME,
        description="names the records folder and prefixes run ids",
    )
    description: str | None = Field(None, max_length=MAX_DESCRIPTION)
    extends: str | None = Field(
        None, description="run-spec YAML the base starts from, relative to the sweep file"
    )
    base: dict[str, Any] = Field(
        default_factory=dict, description="inline spec, or overrides of extends"
    )
    vary: dict[str, list[Any]] = Field(
        description="exactly one dotted field path -> two or more distinct values"
    )
    seeds: list[int] | int = Field(description="list of seeds, or a count N meaning 1..N")
    budgets: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="name -> {dotted.path: value}"
    )
    default_budget: str | None = None
    analysis: Analysis = Field(
        default_factory=Analysis,
        description="the pre-registered analysis its report applies (ablate.spec.analysis)",
    )
    parent: dict[str, Any] | None = Field(
        None,
        description="a parent stage (ablate/spec/stage.py): spec, base or run; budgets; branch; frozen",
    )


@dataclass(frozen=True)
class Sweep:
    """A loaded, validated sweep. ``base`` is the full spec mapping (defaults filled)."""

    name: str
    path: Path | None
    base: dict[str, Any]
    varied: str
    values: tuple[Any, ...]
    seeds: tuple[int, ...]
    budgets: dict[str, dict[str, Any]]
    default_budget: str | None
    description: str | None = None
    analysis: Analysis = field(default_factory=Analysis)  # baseline resolved
    parent: ParentStage | None = None

    @property
    def file(self) -> str:
        return str(self.path) if self.path else f"sweep {self.name}"

    @property
    def base_dir(self) -> Path | None:
        return self.path.parent if self.path else None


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


# --------------------------------------------------------------------------- loading


def _spec_dump(spec: RunSpec) -> dict[str, Any]:
    return spec.model_dump(mode="json")


def _validated(data: dict[str, Any], *, file: str, field_prefix: str) -> dict[str, Any]:
    """Validate a spec mapping; errors name ``file`` and ``field_prefix`` + the spec path."""
    try:
        return _spec_dump(RunSpec.model_validate(data))
    except ValidationError as err:
        path, msg = validation_message(err, RunSpec)
        full = f"{field_prefix}.{path}" if field_prefix else path
        raise UserError(msg, file=file, field=full) from None


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _override(
    data: dict[str, Any],
    path: str,
    value: Any,
    *,
    file: str,
    field_prefix: str,
    label: str | None = None,
) -> dict[str, Any]:
    """``data`` with ``path`` set to ``value``, validated; errors name ``label`` (default prefix.path)."""
    out = copy.deepcopy(data)
    if label is None:
        label = f"{field_prefix}.{path}" if field_prefix else path
    try:
        set_path(out, path, value, new_keys_under=NAME_KEYED, file=file)
    except UserError as err:
        raise UserError(err.message, file=file, field=label) from None
    try:
        return _spec_dump(RunSpec.model_validate(out))
    except ValidationError as err:
        sub, msg = validation_message(err, RunSpec)
        raise UserError(
            msg, file=file, field=label if sub.startswith(path) or sub == "(top level)" else sub
        ) from None


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _check_path_syntax(path: str, *, file: str, field: str) -> None:
    try:
        parts = parse_path(path)
    except ValueError as exc:
        raise UserError(str(exc), file=file, field=field) from None
    if parts[0] == "seed":
        raise UserError(
            "the seed is not a field to vary or override here; use seeds: (or --seeds N)",
            file=file,
            field=field,
        )


def load_sweep(path: Path) -> Sweep:
    """Read and validate a sweep YAML (every budget and every varied value is checked now)."""
    path = Path(path)
    file = str(path)
    raw = load_yaml(path, what="sweep YAML file")
    if "vary" not in raw and "name" not in raw and set(raw) & set(RunSpec.model_fields):
        raise UserError(
            "is a run spec, not a sweep (a sweep has name, base or extends, vary, seeds); "
            "use it as a sweep's extends:, or give it to ablate diff / show",
            file=file,
        )
    sf: SweepFile = validate_model(SweepFile, raw, file=file)

    if sf.extends is not None:
        spec_path = Path(sf.extends)
        if not spec_path.is_absolute():
            spec_path = path.parent / spec_path
        extended = load_spec(spec_path).model_dump(mode="json", exclude_unset=False)
        extended = _relocate(extended, spec_path.parent)
        base = _validated(_deep_merge(extended, sf.base), file=file, field_prefix="base")
    else:
        base = _validated(sf.base, file=file, field_prefix="base")
    stage = None
    checked = base  # what vary and budgets are checked against: the base as each child sees it
    if sf.parent is not None:
        stage = load_parent(sf.parent, sweep_path=path, sweep_budgets=sf.budgets)
        try:
            checked = with_stage(base, placeholder_transfer(stage))
        except UserError as err:
            raise with_file(err, file) from None

    if len(sf.vary) != 1:
        got = ", ".join(sf.vary) if sf.vary else "none"
        raise UserError(
            f"must name exactly one field path, got {len(sf.vary)} ({got}); a sweep varies one thing",
            file=file,
            field="vary",
        )
    ((varied, values),) = sf.vary.items()
    _check_path_syntax(varied, file=file, field=f"vary.{varied}")
    if len(values) > MAX_VALUES:
        raise UserError(
            f"has {len(values)} values; a sweep varies one field over at most {MAX_VALUES}",
            file=file,
            field=f"vary.{varied}",
        )
    if len(values) < 2:
        raise UserError(
            f"needs two or more distinct values, got {len(values)}",
            file=file,
            field=f"vary.{varied}",
        )
    seen: dict[str, int] = {}
    for i, value in enumerate(values):
        applied = _override(
            checked, varied, value, file=file, field_prefix="", label=f"vary.{varied}[{i}]"
        )
        key = _canonical(_leaf(applied, varied))
        if key in seen:
            raise UserError(
                f"values [{seen[key]}] and [{i}] are the same ({values[i]!r}); give two or more distinct values",
                file=file,
                field=f"vary.{varied}",
            )
        seen[key] = i

    if isinstance(sf.seeds, int):
        if not 1 <= sf.seeds <= MAX_SEEDS:
            raise UserError(
                f"a seed count must be 1 to {MAX_SEEDS}, got {sf.seeds}", file=file, field="seeds"
            )
        seeds = tuple(range(1, sf.seeds + 1))
    else:
        seeds = _check_seeds(sf.seeds, file=file, field="seeds")

    for name, overrides in sf.budgets.items():
        if name == NO_BUDGET:
            raise UserError(
                f"'{NO_BUDGET}' is reserved (--budget {NO_BUDGET}: no overrides); pick another name",
                file=file,
                field=f"budgets.{name}",
            )
        if not re.match(NAME_PATTERN, name):
            raise UserError(
                f"budget name {name!r} must match {NAME_PATTERN}",
                file=file,
                field=f"budgets.{name}",
            )
        data = checked
        for p, v in overrides.items():
            _check_path_syntax(p, file=file, field=f"budgets.{name}.{p}")
            if p == varied or p.startswith(varied + ".") or p.startswith(varied + "["):
                raise UserError(
                    f"overrides the varied field {varied}; a budget may not touch it",
                    file=file,
                    field=f"budgets.{name}.{p}",
                )
            data = _override(data, p, v, file=file, field_prefix=f"budgets.{name}")
    if sf.default_budget is not None and sf.default_budget not in sf.budgets:
        allowed = ", ".join(sf.budgets) or "(no budgets defined)"
        raise UserError(
            f"no budget named '{sf.default_budget}'; allowed: {allowed}",
            file=file,
            field="default_budget",
        )
    return Sweep(
        name=sf.name,
        path=path,
        base=base,
        varied=varied,
        values=tuple(values),
        seeds=seeds,
        budgets={k: dict(v) for k, v in sf.budgets.items()},
        default_budget=sf.default_budget,
        description=sf.description,
        analysis=_resolved_analysis(sf.analysis, values, file=file),
        parent=stage,
    )


def _resolved_analysis(analysis: Analysis, values: Sequence[Any], *, file: str) -> Analysis:
    """The analysis with its baseline named: one of the varied values (default the first)."""
    labels = [arm_label(v) for v in values]
    if analysis.baseline is None:
        return analysis.model_copy(update={"baseline": labels[0]})
    label = arm_label(analysis.baseline)
    if label not in labels:
        raise UserError(
            f"{analysis.baseline!r} is not a varied value; allowed: {', '.join(labels)}",
            file=file,
            field="analysis.baseline",
        )
    return analysis.model_copy(update={"baseline": label})


def _relocate(spec: dict[str, Any], spec_dir: Path) -> dict[str, Any]:
    """Relative paths inside an extended spec are relative to that spec's own folder."""
    robot = spec.get("robot") or {}
    mjcf = robot.get("mjcf")
    if isinstance(mjcf, str) and not Path(mjcf).is_absolute() and not mjcf.startswith(("$", "~")):
        robot["mjcf"] = str((spec_dir / mjcf).resolve())
    for t in spec.get("transfer") or []:
        ckpt = t.get("checkpoint")
        if (
            isinstance(ckpt, str)
            and not Path(ckpt).is_absolute()
            and not ckpt.startswith(("$", "~"))
        ):
            t["checkpoint"] = str((spec_dir / ckpt).resolve())
    return spec


def _leaf(data: dict[str, Any], path: str) -> Any:
    current: Any = data
    for p in parse_path(path):
        current = current[p]
    return current


def _check_seeds(seeds: Sequence[int], *, file: str, field: str) -> tuple[int, ...]:
    if not seeds:
        raise UserError(
            "is empty; give one or more seeds, e.g. [1, 2, 3] or a count 3", file=file, field=field
        )
    if len(seeds) > MAX_SEEDS:
        raise UserError(f"has {len(seeds)} seeds; at most {MAX_SEEDS}", file=file, field=field)
    for i, s in enumerate(seeds):
        if not 0 <= s <= MAX_SEED:
            raise UserError(
                f"seed {s} is out of range; allowed: integers 0 to {MAX_SEED}",
                file=file,
                field=f"{field}[{i}]",
            )
        if s in seeds[:i]:
            raise UserError(
                f"seed {s} is given twice; seeds must be distinct", file=file, field=f"{field}[{i}]"
            )
    return tuple(seeds)


# --------------------------------------------------------------------------- planning


def parse_set(item: str) -> tuple[str, Any]:
    """``'ppo.gamma=0.98'`` -> ``('ppo.gamma', 0.98)``; the value is read as YAML."""
    path, sep, text = item.partition("=")
    path = path.strip()
    if not sep or not path:
        raise UserError(f"'{item}' is not PATH=VALUE (e.g. --set ppo.gamma=0.98)", file="--set")
    try:
        value = yaml.safe_load(text) if text.strip() else ""
    except yaml.YAMLError:
        raise UserError(f"value {text!r} is not valid YAML", file="--set", field=path) from None
    return path, value


def run_id_for(sweep: str, value: Any, seed: int, config_hash: str) -> str:
    """``<sweep>-<varied-value>-s<seed>-<hash8>``; the value made filename-safe."""
    if isinstance(value, str):
        text = value
    elif isinstance(value, bool) or value is None:
        text = json.dumps(value)
    elif isinstance(value, int | float):
        text = repr(value)
    else:
        text = _canonical(value)
    slug = re.sub(r"[^A-Za-z0-9.]+", "_", text).strip("_") or "value"
    return f"{sweep}-{slug[:40]}-s{seed}-{config_hash[:8]}"


def _under(path: str, root: str) -> bool:
    return path == root or path.startswith(root + ".") or path.startswith(root + "[")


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
            data = _override(data, p, v, file=file, field_prefix=f"budgets.{budget_name}")
    for item in sets:
        p, v = parse_set(item)
        _check_path_syntax(p, file="--set", field=p)
        if _under(p, sweep.varied):
            raise UserError(
                f"is the varied field of sweep {sweep.name}; it cannot be overridden",
                file="--set",
                field=p,
            )
        data = _override(data, p, v, file="--set", field_prefix="")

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
        with_value = _override(
            data, sweep.varied, value, file=sweep.file, field_prefix=f"vary.{sweep.varied}"
        )
        for seed in seed_list:
            spec = _spec_dump(RunSpec.model_validate(dict(with_value, seed=seed)))
            out.append((_leaf(spec, sweep.varied), seed, spec))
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
        with_value = _override(
            data, sweep.varied, value, file=file, field_prefix=f"vary.{sweep.varied}"
        )
        for seed in seed_list:
            spec_data = dict(with_value, seed=seed)
            spec = RunSpec.model_validate(spec_data)
            specs[(vi, seed)] = _spec_dump(spec)
            try:
                config = resolve(spec, base_dir=sweep.base_dir)
            except UserError as err:
                raise with_file(err, file) from None
            if parent is not None and not runs:
                check_compatible(parent, config, file=file)
            rec = make_record(config, prov=prov)
            value_json = _leaf(specs[(vi, seed)], sweep.varied)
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
            _leaf(specs[(vi, seed_list[0])], sweep.varied) for vi in range(len(sweep.values))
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
            vals = {_canonical(f.get(p)) for f in flat_specs}
            if len(vals) > 1 and not _under(p, sweep.varied):
                raise RuntimeError(
                    f"planning bug: runs of seed {seed} differ in {p}, not only in {sweep.varied}"
                )
        configs = [_flat_config(r) for r in runs if r.seed == seed]
        differ = sorted(
            p for p in set().union(*configs) if len({_canonical(c.get(p)) for c in configs}) > 1
        )
        for p in differ:
            # derived, or filled by resolution where the spec said None (or had no such leaf)
            filled = p.startswith("derived.") or any(f.get(p) is None for f in flat_specs)
            if not (_under(p, sweep.varied) or filled or is_location(p)):
                raise RuntimeError(f"planning bug: resolved runs of seed {seed} differ in {p}")
        out[str(seed)] = differ
    return out


def _held_constant(varied: str, runs: list[PlannedRun]) -> int:
    configs = [_flat_config(r) for r in runs]
    paths = set().union(*configs)
    held = 0
    for p in paths:
        if p.startswith("derived.") or p == "seed" or _under(p, varied) or is_location(p):
            continue
        if len({_canonical(c.get(p)) for c in configs}) == 1:
            held += 1
    return held


# --------------------------------------------------------------------------- materialising


def materialize(plan: Plan, records_dir: Path) -> list[Path]:
    """Write ``<records>/<sweep>/<run_id>/record.json`` and a ``planned`` status.json per run.

    Idempotent: a run whose record already exists (and verifies) is left untouched, so a
    second call changes no byte, and a run already running or done is never touched.
    Returns the run directories, in plan order.

    With a parent stage, its record goes to ``<records>/_parents/<id>/``; a child's record
    is written once the parent's final checkpoint exists and verifies (its sha256 is then
    bound into the child's stage transfer); until then the child's run dir holds only its
    status.json (``planned``, ``parent: _parents/<id>``), and a later call writes the record.
    """
    from ablate.spec.stage import bind_parent_checkpoint, parent_checkpoint, stage_transfer_of

    records_dir = Path(records_dir)
    dirs: list[Path] = []
    pending: list[tuple[RunDir, RunRecord | None, int, str | None]] = []
    sha256: str | None = None
    if plan.parent is not None:
        prd = plan.parent.run_dir(records_dir)
        if _check_existing(prd, plan.parent.config_hash):
            pending.append(
                (prd, plan.parent.record, plan.parent.record.config.budget.iterations, None)
            )
        sha256 = parent_checkpoint(records_dir, plan.parent).sha256
    run_steps = {r.run_id: r.record.config.derived.total_env_steps for r in plan.runs}
    for run in plan.runs:
        rd = RunDir(records_dir / plan.sweep.name / run.run_id)
        dirs.append(rd.path)
        record: RunRecord | None = run.record
        parent_dir = None
        if plan.parent is not None:
            parent_dir = plan.parent.rel_dir
            record = (
                None if sha256 is None else bind_parent_checkpoint(run.record, plan.parent, sha256)
            )
        if rd.record.exists() and plan.parent is not None and sha256 is not None:
            existing = read_record(rd.path)
            pinned = stage_transfer_of(existing.config)
            if pinned is not None and pinned.checkpoint_sha256 not in (None, sha256):
                raise UserError(
                    f"pins the parent checkpoint sha256 {pinned.checkpoint_sha256[:12]}, but "
                    f"{parent_dir} now holds {sha256[:12]} (the parent was trained again, "
                    "elsewhere?); remove this run dir to plan it from the parent as it is",
                    file=str(rd.record),
                )
        if not _check_existing(rd, run.config_hash):
            continue
        pending.append((rd, record, run.record.config.budget.iterations, parent_dir))
    # Checked everything first: a refusal above leaves nothing half-materialised.
    for rd, record, iterations, parent_dir in pending:
        if record is not None:
            write_record(rd.path, record)
        if rd.read_status() is None:
            extra = {}
            if parent_dir is not None:  # a child: its size, for progress before its record exists
                steps = run_steps.get(rd.path.name)
                extra = {"parent": parent_dir, "env_steps_total": steps}
            rd.write_status("planned", iteration=0, iterations=iterations, reason=None, **extra)
    return dirs


def _check_existing(rd: RunDir, config_hash: str) -> bool:
    """Whether ``rd`` still needs its record: refuses a record of another config there."""
    if rd.record.exists():
        existing = read_record(rd.path)
        if existing.config_hash != config_hash:
            raise UserError(
                f"holds a record of another config (hash {existing.config_hash[:12]}, planned "
                f"{config_hash[:12]}); refusing to overwrite it",
                file=str(rd.record),
            )
        return False
    status = rd.read_status()
    # a run that started elsewhere without its record here is left alone; a waiting child
    # (planned, no record yet) gets its record once its parent has trained
    return status is None or status.get("state") == "planned"


__all__ = [
    "SweepFile",
    "Sweep",
    "PlannedRun",
    "Plan",
    "load_sweep",
    "plan_sweep",
    "materialize",
    "unresolved_specs",
    "parse_set",
    "run_id_for",
    "dotted",
    "NO_BUDGET",
]
