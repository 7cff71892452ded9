"""The foreign sweep file: a sweep whose ``base.trainer`` names another trainer.

::

    name: zoo_cartpole_lr
    base:
      trainer:
        kind: rl_zoo3            # rl_zoo3 | hydra | mjlab | isaaclab | command
        algo: ppo                # rl_zoo3: --algo, --env
        env: CartPole-v1
        command: [python, train_app.py]   # hydra: the app; mjlab, isaaclab: the train script
        task: Mjlab-Cartpole-Balance      # mjlab, isaaclab: the task
        seed: seed               # hydra, command: the seed's config key (mjlab, isaaclab: agent.seed)
        args: [--device, cpu]    # fixed arguments, passed as written
        dump: config.json        # command: the config file it leaves, relative to {out_dir}
        override_format: "--{key}={value}"  # command: one override's argument(s)
      overrides: {n_timesteps: 20000}     # fixed overrides of the trainer's own config
    budgets:
      smoke: {n_timesteps: 512}           # named sets of overrides, as ablate's budgets
    vary:
      learning_rate: [0.001, 0.003]       # exactly one field
    seeds: 5                              # or a list of seeds
    analysis:
      metrics: ["eval/mean_reward:last"]  # TAG:REDUCTION, or FILE:KEY in json_metrics
      json_metrics: []
      baseline: 0.001                     # default: the first value
      alpha: 0.05
      alternative: two-sided
    evaluation:                           # optional, run after training in the run dir
      command: [python, eval.py, "{out_dir}", "{seed}"]
    audit:                                # optional: record paths the pair audit does not
      ignore: [provenance.git]            # count (hashed into the plan, listed in the report)

A sweep YAML is foreign when ``base`` holds ``trainer``; ablate's own sweeps never do,
so their loading, hashes and locks are untouched. Paths of overrides and of the varied
field are the trainer's own names: Hydra's dotted keys, rl-zoo3's hyperparameter names,
mjlab's tyro flags without the dashes (``env.rewards.smooth-reward.weight``), Isaac Lab's
Hydra keys (``env.rewards.track_lin_vel_xy_exp.weight``, ``agent.algorithm.entropy_coef``), the
dotted keys of a ``command`` trainer's dump.

``command`` is any trainer that leaves a config dump: ``command`` is a template whose
placeholders are ``{seed}``, ``{overrides}`` (an argument of its own: one argument per
override, or several where ``override_format`` is a list), ``{run_dir}`` and ``{out_dir}``
(ablate.trainers.sweep.commands).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ablate.errors import UserError
from ablate.spec.loading import load_yaml, validate_model

__all__ = ["ForeignSweep", "KINDS", "TrainerSpec", "is_foreign_sweep", "load_foreign_sweep"]

KINDS = ("rl_zoo3", "hydra", "mjlab", "isaaclab", "command")
MAX_SEEDS = 64


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TrainerSpec(_Strict):
    kind: Literal["rl_zoo3", "hydra", "mjlab", "isaaclab", "command"]
    command: tuple[str, ...] = Field(
        default=(), description="hydra / mjlab / isaaclab: the program; command: the template"
    )
    algo: str | None = None
    env: str | None = None
    task: str | None = None
    seed: str | None = Field(None, description="hydra: the seed's config key")
    args: tuple[str, ...] = ()
    dump: str | None = Field(None, description="command: the config file under {out_dir}")
    override_format: str | tuple[str, ...] | None = Field(
        None, description='command: one override as argument(s), default "--{key}={value}"'
    )


class Base(_Strict):
    trainer: TrainerSpec
    overrides: dict[str, Any] = Field(default_factory=dict)


class Analysis(_Strict):
    metrics: tuple[str, ...] = ()
    json_metrics: tuple[str, ...] = ()
    baseline: Any = None
    alpha: float = Field(0.05, gt=0.0, lt=1.0)
    alternative: Literal["two-sided", "greater", "less"] = "two-sided"


class Evaluation(_Strict):
    command: tuple[str, ...]


class Audit(_Strict):
    ignore: tuple[str, ...] = Field(
        default=(),
        description="record paths the pair audit does not count (listed in the plan and "
        "the report), as ablate diff --ignore",
    )


class ForeignSweep(_Strict):
    name: str
    description: str | None = None
    base: Base
    budgets: dict[str, dict[str, Any]] = Field(default_factory=dict)
    vary: dict[str, tuple[Any, ...]]
    seeds: int | tuple[int, ...] = 3
    analysis: Analysis
    evaluation: Evaluation | None = None
    audit: Audit = Field(default_factory=Audit)

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not v or v.startswith(".") or not all(c.isalnum() or c in "-_." for c in v):
            raise ValueError("a sweep name is letters, digits, '-', '_' and '.'")
        return v

    @property
    def varied(self) -> str:
        return next(iter(self.vary))

    @property
    def values(self) -> tuple[Any, ...]:
        return self.vary[self.varied]


def is_foreign_sweep(path: Path) -> bool:
    """Whether the YAML at ``path`` is a foreign sweep (``base.trainer``); False for any
    file that is not a readable YAML mapping (ablate's own loader then says why)."""
    try:
        raw = load_yaml(Path(path), what="sweep YAML file")
    except UserError:
        return False
    base = raw.get("base")
    return isinstance(base, dict) and "trainer" in base


def load_foreign_sweep(path: Path) -> ForeignSweep:
    """Read and check a foreign sweep; every refusal is one line naming the file and field."""
    file = str(path)
    raw = load_yaml(Path(path), what="sweep YAML file")
    sweep: ForeignSweep = validate_model(ForeignSweep, raw, file=file)
    t = sweep.base.trainer
    if len(sweep.vary) != 1:
        raise UserError(
            f"names {len(sweep.vary)} fields; a single-variable study varies exactly one",
            file=file,
            field="vary",
        )
    values = sweep.values
    if len(values) < 2:
        raise UserError(
            "needs at least two values (two arms)", file=file, field=f"vary.{sweep.varied}"
        )
    if len({repr(v) for v in values}) != len(values):
        raise UserError("repeats a value", file=file, field=f"vary.{sweep.varied}")
    if t.kind == "rl_zoo3" and (not t.algo or not t.env):
        raise UserError("rl_zoo3 needs algo and env", file=file, field="base.trainer")
    if t.kind in ("hydra", "mjlab", "isaaclab", "command") and not t.command:
        raise UserError(
            f"{t.kind} needs command (the program to run)", file=file, field="base.trainer.command"
        )
    if t.kind in ("hydra", "command") and not t.seed:
        raise UserError(
            f"{t.kind} needs seed (the config key of the seed)",
            file=file,
            field="base.trainer.seed",
        )
    if t.kind in ("mjlab", "isaaclab") and not t.task:
        raise UserError(f"{t.kind} needs task", file=file, field="base.trainer.task")
    if t.kind == "command":
        _check_command_trainer(t, file=file)
    else:
        for name in ("dump", "override_format"):
            if getattr(t, name) is not None:
                raise UserError(
                    f"is for kind command only; {t.kind} finds its own dump",
                    file=file,
                    field=f"base.trainer.{name}",
                )
    seed_key = seed_key_of(t)
    for where, paths in (
        ("base.overrides", list(sweep.base.overrides)),
        ("vary", [sweep.varied]),
        *((f"budgets.{n}", list(b)) for n, b in sweep.budgets.items()),
    ):
        for p in paths:
            if p == seed_key:
                raise UserError(
                    f"sets the seed ({p}); the seeds come from seeds:", file=file, field=where
                )
            if not p or any(c.isspace() for c in p) or p.startswith("-"):
                raise UserError(f"has a bad path {p!r}", file=file, field=where)
    if isinstance(sweep.seeds, int):
        if not 1 <= sweep.seeds <= MAX_SEEDS:
            raise UserError(
                f"is {sweep.seeds}; allowed: 1 to {MAX_SEEDS}", file=file, field="seeds"
            )
    elif len(set(sweep.seeds)) != len(sweep.seeds) or not sweep.seeds:
        raise UserError("lists a seed twice or none", file=file, field="seeds")
    a = sweep.analysis
    if not a.metrics and not a.json_metrics:
        raise UserError(
            "names no metric (TAG:REDUCTION in metrics, FILE:KEY in json_metrics)",
            file=file,
            field="analysis",
        )
    from ablate.trainers.metrics import parse_json_metric, parse_tb_metric

    for m in a.metrics:
        try:
            parse_tb_metric(m)
        except UserError as err:
            raise UserError(err.message, file=file, field="analysis.metrics") from None
    for m in a.json_metrics:
        try:
            parse_json_metric(m)
        except UserError as err:
            raise UserError(err.message, file=file, field="analysis.json_metrics") from None
    if a.baseline is not None and all(repr(a.baseline) != repr(v) for v in values):
        raise UserError(
            f"is {a.baseline!r}, which is no value of vary.{sweep.varied}",
            file=file,
            field="analysis.baseline",
        )
    return sweep


PLACEHOLDERS = ("seed", "overrides", "run_dir", "out_dir")
OVERRIDE_FORMAT = "--{key}={value}"
_PLACEHOLDER = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")
DUMP_SUFFIXES = (".json", ".yaml", ".yml")


def placeholders(arg: str) -> list[str]:
    """The ``{name}`` placeholders in one argument (other braces are the argument's own)."""
    return _PLACEHOLDER.findall(arg)


def override_format_of(t: TrainerSpec) -> tuple[str, ...]:
    """A ``command`` trainer's override format as the argument(s) of one override."""
    f = t.override_format or OVERRIDE_FORMAT
    return (f,) if isinstance(f, str) else tuple(f)


def _check_command_trainer(t: TrainerSpec, *, file: str) -> None:
    """A ``command`` trainer's template, dump and override format, or one line why not."""
    where = "base.trainer.command"
    for arg in t.command:
        for name in placeholders(arg):
            if name not in PLACEHOLDERS:
                raise UserError(
                    f"has the unknown placeholder {{{name}}} in {arg!r}; allowed: "
                    + ", ".join(f"{{{p}}}" for p in PLACEHOLDERS),
                    file=file,
                    field=where,
                )
        if "{overrides}" in arg and arg != "{overrides}":
            raise UserError(
                f"has {{overrides}} inside {arg!r}; it is an argument of its own (it expands "
                "to one or more arguments per override)",
                file=file,
                field=where,
            )
    for needed in ("{seed}", "{overrides}"):
        if not any(needed in arg for arg in t.command):
            raise UserError(
                f"has no {needed}; the seed and the overrides reach the trainer through it",
                file=file,
                field=where,
            )
    if t.args:
        raise UserError(
            "is for rl_zoo3, hydra, mjlab and isaaclab; a command trainer's arguments are its command",
            file=file,
            field="base.trainer.args",
        )
    if not t.dump:
        raise UserError(
            "is missing; a command trainer declares the config file it leaves under {out_dir} "
            f"(one of {', '.join(DUMP_SUFFIXES)}), which the audit reads",
            file=file,
            field="base.trainer.dump",
        )
    dump = Path(t.dump)
    if dump.is_absolute() or ".." in dump.parts or dump.suffix not in DUMP_SUFFIXES:
        raise UserError(
            f"is {t.dump!r}; allowed: a {', '.join(DUMP_SUFFIXES)} file relative to {{out_dir}}",
            file=file,
            field="base.trainer.dump",
        )
    fmt = override_format_of(t)
    joined = " ".join(fmt)
    bad = [n for a in fmt for n in placeholders(a) if n not in ("key", "value")]
    shown = t.override_format if isinstance(t.override_format, str) else list(fmt)
    if not fmt or bad or "{key}" not in joined or "{value}" not in joined:
        raise UserError(
            f"is {shown!r}; an override format holds {{key}} and {{value}} and no "
            'other placeholder, as one argument ("--{key}={value}") or a list of them '
            '(["--{key}", "{value}"])',
            file=file,
            field="base.trainer.override_format",
        )


def seed_key_of(t: TrainerSpec) -> str:
    """The path of the seed in the trainer's own names."""
    if t.kind == "rl_zoo3":
        return "seed"
    if t.kind in ("mjlab", "isaaclab"):
        return "agent.seed"
    assert t.seed is not None
    return t.seed


def seeds_of(sweep: ForeignSweep, seeds: int | None) -> tuple[int, ...]:
    """The seeds to run: ``--seeds N`` (1..N) or the sweep's own."""
    if seeds is not None:
        if not 1 <= seeds <= MAX_SEEDS:
            raise UserError(f"is {seeds}; allowed: 1 to {MAX_SEEDS}", file="--seeds")
        return tuple(range(1, seeds + 1))
    if isinstance(sweep.seeds, int):
        return tuple(range(1, sweep.seeds + 1))
    return tuple(sweep.seeds)


def budget_of(sweep: ForeignSweep, budget: str | None, *, file: str) -> dict[str, Any]:
    """The overrides of the named budget (none when ``budget`` is None)."""
    if budget is None:
        return {}
    if budget not in sweep.budgets:
        raise UserError(
            f"is {budget!r}; the sweep's budgets: {', '.join(sweep.budgets) or 'none'}",
            file="--budget",
        )
    return dict(sweep.budgets[budget])
