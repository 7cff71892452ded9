"""Sweep files: one base spec, exactly one varied field, several seeds.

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

:class:`SweepFile` validates the file's shape (its validators hold every check that needs
the file alone); :func:`load_sweep` then checks each varied value and each budget against
the base spec, so that a bad one is refused now, not at plan time.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import Field, field_validator, model_validator

from ablate.errors import UserError
from ablate.spec.analysis import Analysis, arm_label
from ablate.spec.loading import (
    YAML_SUFFIXES,
    field_error,
    load_spec,
    load_yaml,
    sweep_file_for,
    validate_model,
    with_file,
)
from ablate.spec.overrides import (
    canonical,
    deep_merge,
    leaf,
    override,
    path_problem,
    relocate,
    under,
    validated,
)
from ablate.spec.schema import MAX_SEED, Frozen, RunSpec
from ablate.spec.stage import ParentStage, load_parent, placeholder_transfer, with_stage

# ``--budget none``: no budget overrides, even where the sweep names a default budget.
NO_BUDGET = "none"
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.-]*$"
# A sweep name is a folder and the prefix of every run id (a folder too): both must fit
# the file system's 255-byte names with room for the value, seed and hash.
MAX_NAME = 100
MAX_DESCRIPTION = 4000
MAX_VALUES = 100  # varied values of one sweep
MAX_SEEDS = 1000
#: runs one sweep plans: values x seeds, plus its parent stage; checked before any is resolved
MAX_RUNS = 2000
#: spec sections training does not read: a sweep varying one would train every arm alike
NOT_TRAINED = ("evaluation",)


class SweepFile(Frozen):
    """The sweep YAML as written, its shape checked (not yet against the base spec)."""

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
        description="exactly one dotted field path -> an ordered list of two or more distinct "
        "values (the first is the baseline unless analysis.baseline names another)"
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

    @field_validator("vary", mode="before")
    @classmethod
    def _values_are_lists(cls, vary: Any) -> Any:
        # pydantic would take a set (YAML !!set) as a list in the order of its hashes, which
        # changes with the interpreter's hash seed: the baseline and the direction with it
        if isinstance(vary, dict):
            for path, values in vary.items():
                if not isinstance(values, list):
                    kind = _collection_kind(values)
                    raise field_error(
                        str(path),
                        f"is {kind}; give the values as a list, e.g. [a, b]: their order decides "
                        "the baseline (the first) and the direction of the comparison",
                    )
        return vary

    @model_validator(mode="after")
    def _one_varied_field(self) -> SweepFile:
        if len(self.vary) != 1:
            got = ", ".join(self.vary) if self.vary else "none"
            raise field_error(
                "vary",
                f"must name exactly one field path, got {len(self.vary)} ({got}); "
                "a sweep varies one thing",
            )
        varied, values = self.varied, self.values
        where = f"vary.{varied}"
        problem = path_problem(varied)
        if problem is not None:
            raise field_error(where, problem)
        if len(values) > MAX_VALUES:
            raise field_error(
                where,
                f"has {len(values)} values; a sweep varies one field over at most {MAX_VALUES}",
            )
        if len(values) < 2:
            raise field_error(where, f"needs two or more distinct values, got {len(values)}")
        section = varied.split(".", 1)[0].split("[", 1)[0]
        if section in NOT_TRAINED:
            raise field_error(
                where,
                f"is an {section} field, which training does not read: every arm would train "
                "the same policy; a sweep varies what is trained (an evaluation-only study is "
                "not a training sweep)",
            )
        return self

    @model_validator(mode="after")
    def _runs_bounded(self) -> SweepFile:
        runs = len(self.values) * len(self.seed_list) + (self.parent is not None)
        if runs > MAX_RUNS:
            raise field_error(
                "seeds",
                f"{len(self.values)} values x {len(self.seed_list)} seeds"
                + (" + 1 parent" if self.parent is not None else "")
                + f" is {runs} runs; a sweep plans at most {MAX_RUNS}",
            )
        return self

    @model_validator(mode="after")
    def _seeds_in_range(self) -> SweepFile:
        if isinstance(self.seeds, int):
            if not 1 <= self.seeds <= MAX_SEEDS:
                raise field_error(
                    "seeds", f"a seed count must be 1 to {MAX_SEEDS}, got {self.seeds}"
                )
            return self
        if not self.seeds:
            raise field_error(
                "seeds", "is empty; give one or more seeds, e.g. [1, 2, 3] or a count 3"
            )
        if len(self.seeds) > MAX_SEEDS:
            raise field_error("seeds", f"has {len(self.seeds)} seeds; at most {MAX_SEEDS}")
        for i, s in enumerate(self.seeds):
            if not 0 <= s <= MAX_SEED:
                raise field_error(
                    f"seeds[{i}]", f"seed {s} is out of range; allowed: integers 0 to {MAX_SEED}"
                )
            if s in self.seeds[:i]:
                raise field_error(f"seeds[{i}]", f"seed {s} is given twice; seeds must be distinct")
        return self

    @model_validator(mode="after")
    def _budgets_named_and_apart(self) -> SweepFile:
        for name, overrides in self.budgets.items():
            where = f"budgets.{name}"
            if name == NO_BUDGET:
                raise field_error(
                    where,
                    f"'{NO_BUDGET}' is reserved (--budget {NO_BUDGET}: no overrides); pick another name",
                )
            if not re.match(NAME_PATTERN, name):
                raise field_error(where, f"budget name {name!r} must match {NAME_PATTERN}")
            for p in overrides:
                problem = path_problem(p)
                if problem is not None:
                    raise field_error(f"{where}.{p}", problem)
                if under(p, self.varied):
                    raise field_error(
                        f"{where}.{p}",
                        f"overrides the varied field {self.varied}; a budget may not touch it",
                    )
        if self.default_budget is not None and self.default_budget not in self.budgets:
            allowed = ", ".join(self.budgets) or "(no budgets defined)"
            raise field_error(
                "default_budget", f"no budget named '{self.default_budget}'; allowed: {allowed}"
            )
        return self

    @property
    def varied(self) -> str:
        return next(iter(self.vary))

    @property
    def values(self) -> list[Any]:
        return self.vary[self.varied]

    @property
    def seed_list(self) -> tuple[int, ...]:
        """The seeds: a count N means 1..N."""
        return tuple(range(1, self.seeds + 1)) if isinstance(self.seeds, int) else tuple(self.seeds)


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


def named_sweep(target: str) -> tuple[str, Sweep | None]:
    """(sweep name, its loaded file) for a sweep name or YAML; (``target``, None) where no file
    is found: records on disk may outlive their sweep file."""
    path = sweep_file_for(target)
    if path.suffix in YAML_SUFFIXES and path.is_file():
        sweep = load_sweep(path)
        return sweep.name, sweep
    return target, None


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
        extended = relocate(extended, spec_path.parent)
        base = validated(deep_merge(extended, sf.base), file=file, field_prefix="base")
    else:
        base = validated(sf.base, file=file, field_prefix="base")
    stage = None
    checked = base  # what vary and budgets are checked against: the base as each child sees it
    if sf.parent is not None:
        stage = load_parent(sf.parent, sweep_path=path, sweep_budgets=sf.budgets)
        try:
            checked = with_stage(base, placeholder_transfer(stage))
        except UserError as err:
            raise with_file(err, file) from None
    _check_values(checked, sf, file=file)
    for name, overrides in sf.budgets.items():
        data = checked
        for p, v in overrides.items():
            data = override(data, p, v, file=file, field_prefix=f"budgets.{name}")
    return Sweep(
        name=sf.name,
        path=path,
        base=base,
        varied=sf.varied,
        values=tuple(sf.values),
        seeds=sf.seed_list,
        budgets={k: dict(v) for k, v in sf.budgets.items()},
        default_budget=sf.default_budget,
        description=sf.description,
        analysis=_resolved_analysis(sf.analysis, sf.values, file=file),
        parent=stage,
    )


def _collection_kind(values: Any) -> str:
    """What a vary entry that is not a list is, in the words of YAML."""
    if isinstance(values, set | frozenset):
        return "a set (YAML !!set), which has no order"
    if isinstance(values, dict):
        return "a mapping ({a, b} in YAML is a mapping with null values), not a list"
    return f"a single {type(values).__name__} value, not a list"


def _check_values(base: dict[str, Any], sf: SweepFile, *, file: str) -> None:
    """Each varied value valid on ``base``, and no two the same once validated (``1`` is ``1.0``)."""
    varied, values = sf.varied, sf.values
    seen: dict[str, int] = {}
    for i, value in enumerate(values):
        applied = override(
            base, varied, value, file=file, field_prefix="", label=f"vary.{varied}[{i}]"
        )
        key = canonical(leaf(applied, varied))
        if key in seen:
            raise UserError(
                f"values [{seen[key]}] and [{i}] are the same ({values[i]!r}); give two or more distinct values",
                file=file,
                field=f"vary.{varied}",
            )
        seen[key] = i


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
