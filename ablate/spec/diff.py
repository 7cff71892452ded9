"""Field-by-field comparison of two run records: comparable (<= 1 field differs) or refused.

What is compared: the whole resolved ``config`` (dotted YAML paths, list items by index),
and from ``provenance`` the git commit, dirty flag and diff hash and every package
version. Not compared: timestamps, host, platform, ``run`` (a run's identity differs by
construction) and location fields (``robot.mjcf``; its sha256 is compared).
``derived.*`` differences are listed but not counted: derived values are a function of
the rest of the config, so they never differ alone.

Implied differences: what a counted field changes in the learner's effective structure
(``derived.learner``: critic network, credit, each value head's inputs, reward, served
actors, normalisation, clamp and value clip, the optimiser/clip groups), each with the
field(s) that imply it. A pair stays comparable with implied differences: they are what the
one varied field means, listed so that nobody reads "only the critic" as "nothing else".
Of two trained runs, ``init_weights.json`` says which shared modules started identical.

Pending: a planned child's stage ``checkpoint_sha256`` before its parent has trained is
``pending`` (null in the record), listed as such and never counted, on either side; two
bound children of different parent bytes differ in it (counted).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import RunDir
from ablate.spec.loading import load_spec, load_yaml, read_json_file, with_file
from ablate.spec.paths import ABSENT, flatten_aligned, get_path, parse_path
from ablate.spec.record import (
    RunRecord,
    canonical_json,
    make_record,
    read_record,
    without_locations,
)
from ablate.spec.resolve import resolve
from ablate.spec.schema import BRANCHES, CriticHead, LearnerStructure, RunConfig
from ablate.spec.stage import PENDING, pending_paths

# provenance fields that say what ran; created_utc, host and platform say when and where.
PROVENANCE_COMPARED = ("git", "versions")


@dataclass(frozen=True)
class Difference:
    path: str
    a: Any
    b: Any

    @property
    def section(self) -> str:
        head = parse_path(self.path)[0]
        if head == "provenance":
            return "provenance"
        return str(head)

    def to_json(self, a_key: str = "a", b_key: str = "b") -> dict[str, Any]:
        return {"path": self.path, a_key: _jsonable(self.a), b_key: _jsonable(self.b)}


def _jsonable(value: Any) -> Any:
    return "<absent>" if value is ABSENT else value


@dataclass(frozen=True)
class ImpliedDifference:
    """One aspect of the learner that differs, and the counted fields that imply it."""

    what: str
    a: str
    b: str
    cause: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        return {"what": self.what, "a": self.a, "b": self.b, "cause": list(self.cause)}


@dataclass(frozen=True)
class InitWeightsComparison:
    """Of two trained runs: which modules both have, and whether each started identical."""

    identical: list[str]
    different: list[str]
    only_a: list[str]
    only_b: list[str]

    def to_json(self) -> dict[str, Any]:
        return {
            "identical": self.identical,
            "different": self.different,
            "only_a": self.only_a,
            "only_b": self.only_b,
        }


@dataclass(frozen=True)
class DiffResult:
    differences: list[Difference]  # counted
    derived: list[Difference] = field(default_factory=list)  # listed, not counted
    ignored: list[str] = field(default_factory=list)  # --ignore paths given
    ignored_differences: list[Difference] = field(default_factory=list)
    implied: list[ImpliedDifference] = field(default_factory=list)  # listed, not counted
    init_weights: InitWeightsComparison | None = None  # both trained runs have init_weights.json
    # a planned child's parent checkpoint sha256, not bound yet (PENDING): shown, never counted
    pending: list[Difference] = field(default_factory=list)

    @property
    def comparable(self) -> bool:
        return len(self.differences) <= 1

    def to_json(self) -> dict[str, Any]:
        return {
            "comparable": self.comparable,
            "differences": [d.to_json() for d in self.differences],
            "derived": [d.to_json() for d in self.derived],
            "ignored": list(self.ignored),
            "ignored_differences": [d.to_json() for d in self.ignored_differences],
            "implied": [d.to_json() for d in self.implied],
            "init_weights": None if self.init_weights is None else self.init_weights.to_json(),
            "pending": [d.to_json() for d in self.pending],
        }


def compared_view(record: RunRecord) -> dict[str, Any]:
    """The part of a record that diff compares, as plain JSON data."""
    # a parent checkpoint's sha256 is compared: two children of different parent bytes differ
    config = without_locations(record.config.model_dump(mode="json"))
    prov = record.provenance.model_dump(mode="json")
    config["provenance"] = {k: prov[k] for k in PROVENANCE_COMPARED}
    return config


def _under(path: str, root: str) -> bool:
    return path == root or path.startswith(root + ".") or path.startswith(root + "[")


def compare_data(a: Any, b: Any) -> list[Difference]:
    """Every leaf where ``a`` and ``b`` differ, by canonical JSON (as the hash sees them: 1 != 1.0)."""
    out = []
    for path, va, vb in flatten_aligned(a, b):
        if va is ABSENT or vb is ABSENT or canonical_json(va) != canonical_json(vb):
            out.append(Difference(path, va, vb))
    return out


def diff_records(a: RunRecord, b: RunRecord, *, ignore: Sequence[str] = ()) -> DiffResult:
    """Compare two records field by field. ``ignore``: paths (and everything under them) not counted."""
    view_a, view_b = compared_view(a), compared_view(b)
    all_paths = [p for p, _, _ in flatten_aligned(view_a, view_b)]
    for path in ignore:
        try:
            parse_path(path)
        except ValueError as exc:
            raise UserError(str(exc), file="--ignore", field=path) from None
        if not any(_under(p, path) for p in all_paths):
            raise UserError(
                "no such field in either record; nothing to ignore", file="--ignore", field=path
            )
    # a stage's checkpoint sha256 before the parent has trained: pending, not a value
    pending_a, pending_b = set(pending_paths(a.config)), set(pending_paths(b.config))
    pending = {
        p: Difference(
            p,
            PENDING if p in pending_a else _at(view_a, p),
            PENDING if p in pending_b else _at(view_b, p),
        )
        for p in sorted(pending_a | pending_b)
    }
    counted, derived, dropped = [], [], []
    for d in compare_data(view_a, view_b):
        if d.path in pending:
            continue
        if any(_under(d.path, p) for p in ignore):
            dropped.append(d)
        elif d.path.startswith("derived."):
            derived.append(d)
        else:
            counted.append(d)
    return DiffResult(
        differences=counted,
        derived=derived,
        ignored=list(ignore),
        ignored_differences=dropped,
        implied=implied_differences(a.config, b.config, [d.path for d in counted]),
        pending=list(pending.values()),
    )


def _at(view: dict[str, Any], path: str) -> Any:
    try:
        return get_path(view, parse_path(path))
    except (KeyError, IndexError, TypeError, ValueError):
        return ABSENT


# Fields that ablate.spec.structure reads to build derived.learner.
STRUCTURE_FIELDS = (
    "critic.topology",
    "critic.reward_routing",
    "optimizer.split",
    "ppo.advantage_normalization",
    "ppo.reward_clamp",
    "ppo.value_clip",
    "ppo.value_clip_scale",
    "ppo.max_grad_norm",
)


def _reward_text(reward: dict[str, float]) -> str:
    order = sorted(reward, key=lambda b: BRANCHES.index(b) if b in BRANCHES else len(BRANCHES))
    terms = [b if reward[b] == 1.0 else f"{reward[b]!r} {b}" for b in order if reward[b] != 0.0]
    return " + ".join(terms) if terms else "0"


def structure_aspects(learner: LearnerStructure) -> dict[str, str]:
    """The learner's structure as readable aspects (what diff, show and the report name)."""
    heads = learner.critics

    def per_head(text: Callable[[CriticHead], str]) -> str:
        return "; ".join(f"{h.name}: {text(h)}" for h in heads)

    groups = "; ".join(f"{g.name} = {' + '.join(g.modules)}" for g in learner.optimizer_groups)
    return {
        "critic network": learner.network,
        "credit": learner.credit,
        "value heads": per_head(
            lambda h: (
                f"sees {'+'.join(h.inputs)} ({h.obs}), learns {_reward_text(h.reward)}, "
                f"serves {'+'.join(h.serves)}"
            )
        ),
        "advantage normalisation": per_head(lambda h: h.advantage_normalization),
        "reward clamp": per_head(
            lambda h: (
                "none"
                if h.reward_clamp is None
                else f"{list(h.reward_clamp)} on {_reward_text(h.reward)}"
            )
        ),
        "value clip": per_head(lambda h: f"{h.value_clip} on {_reward_text(h.reward)}"),
        "optimiser and clip groups": groups,
    }


def implied_differences(
    a: RunConfig, b: RunConfig, counted: Sequence[str]
) -> list[ImpliedDifference]:
    """Aspects of ``derived.learner`` that differ, each with the counted fields that cause it."""
    aspects_a = structure_aspects(a.derived.learner)
    aspects_b = structure_aspects(b.derived.learner)
    cause = tuple(
        f for f in STRUCTURE_FIELDS if any(p == f or _under(p, f) for p in counted)
    ) or tuple(counted)
    return [
        ImpliedDifference(what, aspects_a[what], aspects_b[what], cause)
        for what in aspects_a
        if aspects_a[what] != aspects_b[what]
    ]


def read_init_weights(run_dir: Path) -> dict[str, str] | None:
    """A trained run's ``init_weights.json`` modules (name -> sha256), or None where absent."""
    path = RunDir(run_dir).init_weights
    if not path.is_file():
        return None
    data = read_json_file(path, what="init weights file")
    modules = data.get("modules") if isinstance(data, dict) else None
    if not isinstance(modules, dict):
        raise UserError("has no 'modules' object of sha256 digests", file=str(path))
    return {str(k): str(v) for k, v in modules.items()}


def compare_init_weights(dir_a: Path, dir_b: Path) -> InitWeightsComparison | None:
    """Which modules two trained runs share and whether each started identical; None if a run has no file."""
    a, b = read_init_weights(dir_a), read_init_weights(dir_b)
    if a is None or b is None:
        return None
    both = [m for m in a if m in b]
    return InitWeightsComparison(
        identical=[m for m in both if a[m] == b[m]],
        different=[m for m in both if a[m] != b[m]],
        only_a=[m for m in a if m not in b],
        only_b=[m for m in b if m not in a],
    )


def diff_runs(
    rec_a: RunRecord, rec_b: RunRecord, a: str, b: str, *, ignore: Sequence[str] = ()
) -> DiffResult:
    """:func:`diff_records` of the records ``a`` and ``b`` name, with their initial weights
    compared where both are run directories."""
    result = diff_records(rec_a, rec_b, ignore=ignore)
    if Path(a).is_dir() and Path(b).is_dir():
        result = replace(result, init_weights=compare_init_weights(Path(a), Path(b)))
    return result


def load_comparable(target: str, *, records_dir: Path) -> RunRecord:
    """A run directory, a record.json, a run id under ``records_dir``, or a run-spec YAML (resolved now)."""
    path = Path(target)
    if path.is_dir():
        return read_record(path)
    if path.suffix in (".yaml", ".yml"):
        if path.is_file() and "vary" in load_yaml(path, what="run-spec YAML file"):
            raise UserError(
                "is a sweep, not a run spec; plan it with --records and compare two of its runs by run id",
                file=str(path),
            )
        spec = load_spec(path)
        try:
            config = resolve(spec, base_dir=path.parent)
        except UserError as err:
            raise with_file(err, str(path)) from None
        return make_record(config)
    if path.suffix == ".json" or path.exists():
        return read_record(path)
    if "/" not in target and target:
        matches = sorted(Path(records_dir).glob(f"*/{target}/record.json"))
        if len(matches) == 1:
            return read_record(matches[0])
        if len(matches) > 1:
            raise UserError(
                f"run id matches {len(matches)} runs under {records_dir}: "
                + ", ".join(str(m.parent) for m in matches),
                file=target,
            )
    raise UserError(
        f"is neither a run directory, a record.json, a run-spec YAML nor a run id under {records_dir}",
        file=target,
    )


def format_value(value: Any, limit: int = 60) -> str:
    text = (
        "<absent>"
        if value is ABSENT
        else repr(value)
        if isinstance(value, str)
        else _compact(value)
    )
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _compact(value: Any) -> str:
    import json

    return json.dumps(value, separators=(", ", ": "))


def group_by_section(diffs: Sequence[Difference]) -> dict[str, list[Difference]]:
    out: dict[str, list[Difference]] = {}
    for d in diffs:
        out.setdefault(d.section, []).append(d)
    return out


def confounds(diffs: Sequence[Difference]) -> list[str]:
    """The fields behind the differences, list indices collapsed: ``curriculum.levels``, not ``[3].vx``."""
    seen: list[str] = []
    for d in diffs:
        parts = parse_path(d.path)
        head: list[str] = []
        for p in parts:
            if isinstance(p, int):
                break
            head.append(p)
        name = ".".join(head)
        if name not in seen:
            seen.append(name)
    return seen
