"""Stages: a sweep's ``parent:`` run, trained once, whose branch every child starts from.

A sweep file may name one parent::

    parent:
      spec: parents/loco_humanoid.yaml   # a run-spec YAML, relative to the sweep file; or
      base: {budget: {n_envs: 64}}       # an inline spec (with spec: overrides merged into it); or
      run: {sweep: other.yaml, value: per_branch, seed: 1}   # another sweep's run
      budgets:                           # the parent's overrides for each of the sweep's budgets
        smoke: {budget.iterations: 3}
      branch: loco                       # the branch the children take (default loco)
      frozen: true                       # frozen (default) or fine-tuned in the children
      frozen_actions: sample             # a frozen branch samples (default) or acts on its mean

Planning a sweep with budget B resolves the parent with ``parent.budgets[B]`` into a record
of its own, stored content-addressed at ``<records>/_parents/<robot>-<hash16>/`` (two
sweeps naming the same parent share it), and gives every child one more transfer, a
*stage transfer*: ``{branch, parent: <parent config hash>, checkpoint:
_parents/<id>/checkpoints/final.safetensors, checkpoint_sha256: null, frozen,
frozen_actions}``. The parent's
hash is in each child's hash; the checkpoint's sha256 is outside it (docs/record.md says
why): *pending* (null) in a planned child's record, bound into the record at start once the
parent has trained (``bind_parent_checkpoint`` at plan/launch, ``bind_at_start`` before a
child trains), and checked against the parent's folder by readers (``binding_problem``).

No torch: imported by plan, lock and check.
"""

from __future__ import annotations

import copy
import json
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import Field

from ablate.errors import UserError
from ablate.io import RunDir, sha256_file
from ablate.spec.loading import load_spec, sweep_file_for, validate_model, with_file
from ablate.spec.overrides import deep_merge, override, relocate, validated
from ablate.spec.record import (
    RunRecord,
    make_record,
    parent_run_id_for,
    read_record,
    write_record,
)
from ablate.spec.schema import BranchName, BranchTransfer, Frozen, RunConfig

#: Where parents live in a records dir (a sweep name cannot start with ``_``).
PARENTS_DIR = "_parents"
FINAL_CHECKPOINT = "checkpoints/final.safetensors"
_STAGE_CHECKPOINT = re.compile(
    rf"^{PARENTS_DIR}/([A-Za-z0-9][A-Za-z0-9_.-]*)/{re.escape(FINAL_CHECKPOINT)}$"
)
#: Stands in for the parent's config hash while a sweep file is validated (no budget yet).
PLACEHOLDER_HASH = "0" * 64


class ParentRun(Frozen):
    """``parent.run``: a run of another sweep, by its varied value and seed."""

    sweep: str = Field(description="that sweep's YAML, relative to this sweep file")
    value: Any = Field(description="the run's value of that sweep's varied field")
    seed: int = Field(ge=0)
    budget: str | None = Field(
        None, description="that sweep's budget; default: the one of this sweep's name"
    )


class ParentFile(Frozen):
    """The ``parent:`` section as written."""

    spec: str | None = Field(None, description="run-spec YAML, relative to the sweep file")
    base: dict[str, Any] = Field(
        default_factory=dict, description="inline spec, or overrides of spec"
    )
    run: ParentRun | None = None
    budgets: dict[str, dict[str, Any]] | None = Field(
        None, description="sweep budget name -> {dotted.path: value} for the parent"
    )
    branch: BranchName = "loco"
    frozen: bool = True
    frozen_actions: Literal["sample", "mean"] = Field(
        "sample", description="the stage transfer's frozen_actions (schema.BranchTransfer)"
    )


@dataclass(frozen=True)
class ParentStage:
    """A loaded ``parent:``. ``base`` is the full spec mapping (``None`` for a ``run`` reference)."""

    file: str
    source: str
    base: dict[str, Any] | None
    base_dir: Path | None
    run: ParentRun | None
    run_base_dir: Path | None
    budgets: dict[str, dict[str, Any]] | None
    branch: BranchName
    frozen: bool
    frozen_actions: Literal["sample", "mean"]


@dataclass(frozen=True)
class PlannedParent:
    """The parent of one plan: its record and where it lives under a records dir."""

    run_id: str
    record: RunRecord
    branch: BranchName
    frozen: bool
    frozen_actions: Literal["sample", "mean"]
    source: str

    @property
    def config_hash(self) -> str:
        return self.record.config_hash

    @property
    def rel_dir(self) -> str:
        return f"{PARENTS_DIR}/{self.run_id}"

    @property
    def checkpoint(self) -> str:
        """The final checkpoint, relative to the records dir."""
        return f"{self.rel_dir}/{FINAL_CHECKPOINT}"

    def run_dir(self, records: Path) -> RunDir:
        return RunDir(Path(records) / PARENTS_DIR / self.run_id)

    def transfer(self, checkpoint_sha256: str | None = None) -> dict[str, Any]:
        """The stage transfer every child gets (spec form)."""
        return {
            "branch": self.branch,
            "checkpoint": self.checkpoint,
            "checkpoint_sha256": checkpoint_sha256,
            "parent": self.config_hash,
            "frozen": self.frozen,
            "frozen_actions": self.frozen_actions,
        }

    def summary(self) -> dict[str, Any]:
        return {
            "run_id": self.run_id,
            "dir": self.rel_dir,
            "config_hash": self.config_hash,
            "source": self.source,
            "branch": self.branch,
            "frozen": self.frozen,
            "frozen_actions": self.frozen_actions,
            "seed": self.record.config.seed,
            "env_steps": self.record.config.derived.total_env_steps,
        }


def parent_run_id(config: RunConfig, config_hash: str) -> str:
    """``<robot>-<hash16>``: a function of the config only, so equal parents share a folder."""
    return parent_run_id_for(config.robot.name, config_hash)


# --------------------------------------------------------------------------- loading


def load_parent(
    raw: Any, *, sweep_path: Path, sweep_budgets: dict[str, dict[str, Any]]
) -> ParentStage:
    """Validate a sweep's ``parent:`` section (the parent spec is resolved per plan)."""
    file = str(sweep_path)
    pf: ParentFile = validate_model(ParentFile, raw, file=file, prefix="parent")
    if pf.run is not None and (pf.spec is not None or pf.base):
        raise UserError(
            "names both a run of another sweep and a spec; give run, or spec and/or base",
            file=file,
            field="parent.run",
        )
    if pf.frozen_actions == "mean" and not pf.frozen:
        raise UserError(
            "is mean, but the branch is fine-tuned (frozen: false), and a branch that trains "
            "samples its actions; allowed: frozen: true, or frozen_actions: sample",
            file=file,
            field="parent.frozen_actions",
        )
    if pf.run is None and pf.spec is None and not pf.base:
        raise UserError(
            "needs spec (a run-spec YAML), base (an inline spec) or run (another sweep's run)",
            file=file,
            field="parent",
        )
    if pf.budgets is not None and pf.run is None:
        missing = [b for b in sweep_budgets if b not in pf.budgets]
        if missing:
            raise UserError(
                f"has no entry for the sweep's budget(s) {', '.join(missing)}; give each "
                "(an empty mapping {} trains the parent spec as it is)",
                file=file,
                field="parent.budgets",
            )
    base: dict[str, Any] | None = None
    base_dir: Path | None = sweep_path.parent
    run_base_dir: Path | None = None
    if pf.run is not None:
        source = f"run {pf.run.value!r} seed {pf.run.seed} of {pf.run.sweep}"
        run_base_dir = sweep_path.parent
    elif pf.spec is not None:
        spec_path = Path(pf.spec)
        if not spec_path.is_absolute():
            spec_path = sweep_path.parent / spec_path
        extended = load_spec(spec_path).model_dump(mode="json")
        extended = relocate(extended, spec_path.parent)
        base = validated(deep_merge(extended, pf.base), file=file, field_prefix="parent.base")
        source = str(pf.spec) + (" + parent.base" if pf.base else "")
    else:
        base = validated(pf.base, file=file, field_prefix="parent.base")
        source = "parent.base (inline)"
    if base is not None:
        if base.get("seed") is None:
            raise UserError(
                "the parent spec has no seed; a parent is trained once, from one seed: set seed",
                file=file,
                field="parent.seed",
            )
        if any(t.get("parent") is not None for t in base.get("transfer") or []):
            raise UserError(
                "the parent has a parent of its own; one stage is supported",
                file=file,
                field="parent.transfer",
            )
    for name, overrides in (pf.budgets or {}).items():
        data = base
        for p, v in overrides.items():
            if p == "seed":
                raise UserError(
                    "the parent's seed is set in its spec, not per budget",
                    file=file,
                    field=f"parent.budgets.{name}.{p}",
                )
            if data is not None:
                data = parent_override(data, p, v, file=file, label=f"parent.budgets.{name}.{p}")
    return ParentStage(
        file=file,
        source=source,
        base=base,
        base_dir=base_dir,
        run=pf.run,
        run_base_dir=run_base_dir,
        budgets=None if pf.budgets is None else {k: dict(v) for k, v in pf.budgets.items()},
        branch=pf.branch,
        frozen=pf.frozen,
        frozen_actions=pf.frozen_actions,
    )


def parent_override(
    data: dict[str, Any], path: str, value: Any, *, file: str, label: str
) -> dict[str, Any]:
    return override(data, path, value, file=file, field_prefix="", label=label)


def with_stage(data: dict[str, Any], transfer: dict[str, Any]) -> dict[str, Any]:
    """``data`` (a child spec mapping) with the stage transfer appended, validated."""
    out = copy.deepcopy(data)
    existing = out.get("transfer") or []
    if any(t.get("branch") == transfer["branch"] for t in existing):
        raise UserError(
            f"the children already transfer the {transfer['branch']} branch; the parent "
            "stage gives it to them",
            field="base.transfer",
        )
    out["transfer"] = [*existing, transfer]
    return validated(out, file="", field_prefix="")


def placeholder_transfer(stage: ParentStage) -> dict[str, Any]:
    """The stage transfer with a stand-in hash: lets a sweep file be checked before planning."""
    return {
        "branch": stage.branch,
        "checkpoint": f"{PARENTS_DIR}/(planned)/{FINAL_CHECKPOINT}",
        "checkpoint_sha256": None,
        "parent": PLACEHOLDER_HASH,
        "frozen": stage.frozen,
        "frozen_actions": stage.frozen_actions,
    }


def check_compatible(parent: PlannedParent, child: RunConfig, *, file: str) -> None:
    """The child's branch actor has the parent's shape (else the transfer could not load)."""
    b = parent.branch
    pc = parent.record.config
    pairs = {
        "robot.mjcf_sha256": (pc.robot.mjcf_sha256, child.robot.mjcf_sha256),
        f"derived.{b}.joints": (getattr(pc.derived, b).joints, getattr(child.derived, b).joints),
        f"derived.{b}.obs_terms": (
            getattr(pc.derived, b).obs_terms,
            getattr(child.derived, b).obs_terms,
        ),
        f"derived.{b}.action": (getattr(pc.derived, b).action, getattr(child.derived, b).action),
        "actor.network": (pc.actor.network, child.actor.network),
        "actor.std.mode": (pc.actor.std.mode, child.actor.std.mode),
    }
    for path, (a, c) in pairs.items():
        if a != c:
            raise UserError(
                f"the parent's {b} actor does not fit the children's: {path} is {_short(a)} in the "
                f"parent, {_short(c)} in the children; a branch transfers only to an actor of its shape",
                file=file,
                field="parent",
            )


def _short(value: Any) -> str:
    text = json.dumps(value.model_dump(mode="json") if hasattr(value, "model_dump") else value)
    return text if len(text) <= 60 else text[:57] + "..."


# --------------------------------------------------------------------------- after training


#: How every reader shows a stage transfer's ``checkpoint_sha256`` before it is bound.
PENDING = "pending"


@dataclass(frozen=True)
class ParentCheckpoint:
    """The parent's trained checkpoint, or why the children cannot start from it."""

    sha256: str | None = None
    problem: str | None = None  # None and no sha256: not trained yet

    @property
    def ready(self) -> bool:
        return self.sha256 is not None


def parent_checkpoint(records: Path, parent: PlannedParent) -> ParentCheckpoint:
    """Done, and its final checkpoint has the sha256 its trainer recorded: ready. stdlib only."""
    return _trained_checkpoint(parent.run_dir(records))


def _trained_checkpoint(run: RunDir) -> ParentCheckpoint:
    status = run.read_status_lenient()
    if status.state == "failed":
        return ParentCheckpoint(problem=f"failed: {status.reason or 'no reason recorded'}")
    if status.state != "done":
        return ParentCheckpoint()
    ckpt = run.final_checkpoint
    if not ckpt.is_file():
        return ParentCheckpoint(problem=f"is done but has no {FINAL_CHECKPOINT}")
    digest = sha256_file(ckpt)
    # the trainer's own record of it (its artifact manifest, where there is one)
    recorded = status.checkpoint_sha256 or (status.artifacts or {}).get(FINAL_CHECKPOINT)
    if recorded is not None and recorded != digest:
        return ParentCheckpoint(
            problem=f"{FINAL_CHECKPOINT} has sha256 {digest[:12]}, its trainer recorded "
            f"{recorded[:12]}: the checkpoint was changed after training"
        )
    return ParentCheckpoint(sha256=digest)


def bind_parent_checkpoint(record: RunRecord, parent: PlannedParent, sha256: str) -> RunRecord:
    """A child's record with its stage transfer's sha256 bound; the config hash is unchanged."""
    return _bound(record, parent.config_hash, sha256)


def _bound(record: RunRecord, parent_hash: str, sha256: str) -> RunRecord:
    data = record.config.model_dump(mode="json")
    for t in data["transfer"]:
        if t.get("parent") == parent_hash:
            t["checkpoint_sha256"] = sha256
    config = RunConfig.model_validate(data)
    bound = make_record(config, run=record.run, prov=record.provenance)
    assert bound.config_hash == record.config_hash, "a stage's sha256 must stay outside the hash"
    return bound


def stage_transfer_of(config: RunConfig) -> BranchTransfer | None:
    """The stage transfer of a child config, or None."""
    return next((t for t in config.transfer if t.parent is not None), None)


def pending_stage(config: RunConfig) -> BranchTransfer | None:
    """The stage transfer of a planned child whose parent checkpoint is not bound yet, or None."""
    t = stage_transfer_of(config)
    return t if t is not None and t.checkpoint_sha256 is None else None


def pending_paths(config: RunConfig) -> list[str]:
    """The config paths that are pending in ``config``: an unbound stage's checkpoint_sha256."""
    return [
        f"transfer[{i}].checkpoint_sha256"
        for i, t in enumerate(config.transfer)
        if t.parent is not None and t.checkpoint_sha256 is None
    ]


def parent_dir_of(t: BranchTransfer) -> str | None:
    """``_parents/<id>``: the parent's run dir (relative to the records dir) a stage names.

    None where ``checkpoint`` (a location, outside the hash) is not the final checkpoint of
    a parent folder named by the stage's parent hash: a hand-edited path is never followed.
    """
    match = _STAGE_CHECKPOINT.match(t.checkpoint)
    if match is None or t.parent is None or not match.group(1).endswith("-" + t.parent[:16]):
        return None
    return f"{PARENTS_DIR}/{match.group(1)}"


def stage_parent(records: Path, t: BranchTransfer) -> ParentCheckpoint:
    """The trained checkpoint of the parent the stage ``t`` names under ``records``, or why not.

    The parent's record must be there and have the config hash the child names: another
    parent in its folder is never given to the child.
    """
    rel = parent_dir_of(t)
    if rel is None:
        return ParentCheckpoint(
            problem=f"is not where the stage's parent lies (checkpoint {t.checkpoint!r}, expected "
            f"{PARENTS_DIR}/<robot>-{str(t.parent)[:16]}/{FINAL_CHECKPOINT})"
        )
    run = RunDir(Path(records) / rel)
    if not run.record.is_file():
        return ParentCheckpoint(
            problem=f"has no record under {records}: it was never planned there"
        )
    try:
        held = read_record(run.record).config_hash
    except UserError as err:
        return ParentCheckpoint(problem=f"does not verify ({err})")
    if held != t.parent:
        return ParentCheckpoint(
            problem=f"holds a record of config {held[:12]}, not the parent {str(t.parent)[:12]} "
            "this run names"
        )
    return _trained_checkpoint(run)


def waiting_line(records: Path, record: RunRecord, t: BranchTransfer) -> str:
    """One line for a child whose parent has not given its checkpoint: which parent, how to train it."""
    why = stage_parent(records, t).problem or "has not trained yet"
    sweep = record.run.sweep if record.run is not None else None
    how = (
        f"`ablate launch {sweep_file_for(sweep)} --records {records}` (with the --budget it was "
        "planned with) trains the parent first, then binds its checkpoint into its children"
        if sweep is not None
        else "`ablate launch` of its sweep trains the parent first, then its children"
    )
    return (
        f"waits for its parent {parent_dir_of(t) or t.checkpoint} (config {str(t.parent)[:12]}), "
        f"which {why}; "
        f"{how}"
    )


def bind_at_start(run: RunDir) -> RunRecord:
    """The run's record, its parent's checkpoint bound into it first where it is pending.

    Called before a child trains (a launch worker, ``ablate train``), under the run's lock:
    the sha256 of the parent's final checkpoint, as the parent's trainer recorded it, is
    written into the child's stage transfer (record.json rewritten atomically; its config
    hash, run id and provenance unchanged). A parent that has not trained, failed, or whose
    checkpoint changed is a UserError: one line naming the parent and how to train it.
    """
    record = read_record(run.record)
    t = pending_stage(record.config)
    if t is None:
        return record
    checkpoint = stage_parent(run.records_dir, t)
    if checkpoint.sha256 is None:
        raise UserError(waiting_line(run.records_dir, record, t), file=str(run.path))
    assert t.parent is not None
    bound = _bound(record, t.parent, checkpoint.sha256)
    write_record(run.path, bound)
    return bound


def binding_problem(records: Path, record: RunRecord) -> str | None:
    """Why a bound child is not a child of the parent under ``records`` as it is now (None: it is).

    A child bound to the parent's checkpoint sha256 X, where the parent's folder now holds a
    trained checkpoint Y (retrained, or trained on another machine), started from weights
    that are not this parent's: it cannot pass as the planned child. A parent not trained
    here (or absent) proves nothing either way and is no problem.
    """
    t = stage_transfer_of(record.config)
    if t is None or t.checkpoint_sha256 is None:
        return None
    now = stage_parent(records, t).sha256
    if now is None or now == t.checkpoint_sha256:
        return None
    return (
        f"was bound to parent checkpoint sha256 {t.checkpoint_sha256[:12]}, but "
        f"{parent_dir_of(t)} now holds {now[:12]} (the parent was trained again, or on another "
        "machine): it started from other weights than this parent's"
    )


__all__ = [
    "PARENTS_DIR",
    "ParentStage",
    "PlannedParent",
    "ParentCheckpoint",
    "load_parent",
    "with_stage",
    "placeholder_transfer",
    "check_compatible",
    "parent_checkpoint",
    "bind_parent_checkpoint",
    "stage_transfer_of",
    "PENDING",
    "pending_stage",
    "pending_paths",
    "parent_dir_of",
    "stage_parent",
    "waiting_line",
    "bind_at_start",
    "binding_problem",
    "with_file",
]
