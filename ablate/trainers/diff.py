"""Field-by-field comparison of two foreign runs of one kind: comparable (<= 1 field) or refused.

What is counted: every leaf of ``config`` (paths as ``a.b[3].c``) outside the adapter's
ignored paths and the ``--ignore`` paths, and ``provenance.git`` / ``provenance.versions``
(what ran, as ablate's diff compares them). The seed (the leaf at ``seed_path``) counts as
one field and is named *the seed*: two runs of one arm differ in it alone.

Shown, never counted:
- ``ignored``: each adapter-declared path with its reason, and whether it differs;
- ``derived`` differences whose last key restates a counted config difference (rl-zoo3's
  ``derived.learning_rate`` when ``config.learning_rate`` differs). A derived value that
  differs with no config field of its key differing is counted: it is a number the trainer
  used that its config dump does not show (an SB3 default that moved between versions).

Two runs of different kinds are never compared (:func:`kinds_refusal`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ablate.errors import UserError
from ablate.spec.diff import Difference, compare_data
from ablate.trainers.record import ForeignRecord, under

SEED_UNSET = "unset"
SEED_UNKNOWN = "unknown"


@dataclass(frozen=True)
class IgnoredShown:
    """One ignored path, its reason, and the differences under it (listed, not counted)."""

    path: str
    reason: str
    differences: list[Difference]

    def to_json(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "reason": self.reason,
            "differences": [d.to_json() for d in self.differences],
        }


@dataclass(frozen=True)
class SeedInfo:
    """Where each run's seed is and what it holds; ``state``: same | differs | unset | unknown."""

    path_a: str | None
    path_b: str | None
    a: Any
    b: Any

    @property
    def state(self) -> str:
        if self.path_a is None or self.path_b is None:
            return SEED_UNKNOWN
        if self.a is None or self.b is None:
            return SEED_UNSET
        return "same" if self.a == self.b and self.path_a == self.path_b else "differs"

    def text(self) -> str:
        """One line: where the seed is and whether it is set, the same, or differs."""
        if self.state == SEED_UNKNOWN:
            return (
                "seed: not located (the adapter found no seed field in "
                + " or ".join(n for n, p in (("a", self.path_a), ("b", self.path_b)) if p is None)
                + "); pass it as a config field named seed"
            )
        if self.state == SEED_UNSET:
            unset = [n for n, v in (("a", self.a), ("b", self.b)) if v is None]
            return (
                f"seed: unset in {' and '.join(unset)} ({self.path_a} is null): the trainer "
                "drew its own, so the run cannot be reproduced"
            )
        if self.state == "same":
            return f"seed: {self.path_a} = {self.a!r} in both"
        return f"seed: {self.path_a} = {self.a!r} vs {self.b!r}"

    def to_json(self) -> dict[str, Any]:
        return {
            "path_a": self.path_a,
            "path_b": self.path_b,
            "a": self.a,
            "b": self.b,
            "state": self.state,
        }


@dataclass(frozen=True)
class ForeignDiff:
    kind: str
    differences: list[Difference]  # counted
    seed: SeedInfo
    ignored: list[IgnoredShown]  # the adapter's, always listed
    user_ignored: list[str] = field(default_factory=list)  # --ignore paths
    user_ignored_differences: list[Difference] = field(default_factory=list)
    derived: list[Difference] = field(default_factory=list)  # restating a counted field

    @property
    def comparable(self) -> bool:
        return len(self.differences) <= 1

    def is_seed(self, d: Difference) -> bool:
        return self.seed.path_a is not None and under(d.path, self.seed.path_a)

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "comparable": self.comparable,
            "differences": [d.to_json() | {"seed": self.is_seed(d)} for d in self.differences],
            "seed": self.seed.to_json(),
            "ignored": [i.to_json() for i in self.ignored],
            "user_ignored": list(self.user_ignored),
            "user_ignored_differences": [d.to_json() for d in self.user_ignored_differences],
            "derived": [d.to_json() for d in self.derived],
        }


def kinds_refusal(kind_a: str, kind_b: str) -> str:
    """The one line a pair of runs of different trainers gets."""

    def article(kind: str) -> str:
        return "an" if kind[:1] in "aeiou" else "a"

    return (
        f"refused: a is {article(kind_a)} {kind_a} run, b is {article(kind_b)} {kind_b} run; "
        "runs of different trainers name their fields differently and are never compared "
        "field by field"
    )


def compared_view(record: ForeignRecord) -> dict[str, Any]:
    """The tree diff walks: the config, the derived values and the provenance compared."""
    prov = record.provenance
    return {
        "config": record.config,
        "derived": record.derived,
        "provenance": {"git": prov.git, "versions": prov.versions},
    }


def _last_key(path: str) -> str:
    tail = path.rsplit(".", 1)[-1]
    return tail.split("[", 1)[0]


def diff_foreign(a: ForeignRecord, b: ForeignRecord, *, ignore: Sequence[str] = ()) -> ForeignDiff:
    """Compare two foreign records of one kind (the caller refuses two kinds first)."""
    if a.kind != b.kind:
        raise ValueError(kinds_refusal(a.kind, b.kind))
    view_a, view_b = compared_view(a), compared_view(b)
    diffs = compare_data(view_a, view_b)
    ignored_entries = {i.path: i.reason for i in (*a.ignored, *b.ignored)}
    adapter_ignored = ["config." + p for p in ignored_entries]
    user_paths = []
    for path in ignore:
        full = path if path.startswith(("config.", "derived.", "provenance.")) else "config." + path
        if not any(under(d.path, full) for d in diffs) and not _exists(view_a, view_b, full):
            raise UserError(
                "no such field in either record; nothing to ignore", file="--ignore", field=path
            )
        user_paths.append(full)
    counted: list[Difference] = []
    user_dropped: list[Difference] = []
    derived: list[Difference] = []
    shown: dict[str, list[Difference]] = {p: [] for p in ignored_entries}
    for d in diffs:
        hit = next((p for p in adapter_ignored if under(d.path, p)), None)
        if hit is not None:
            shown[hit.removeprefix("config.")].append(_strip(d))
        elif any(under(d.path, p) for p in user_paths):
            user_dropped.append(_strip(d))
        elif d.path.startswith("derived"):
            derived.append(d)
        else:
            counted.append(_strip(d))
    config_keys = {_last_key(d.path) for d in counted}
    restating = [d for d in derived if _last_key(d.path) in config_keys]
    counted += [d for d in derived if d not in restating]
    seed = SeedInfo(a.seed_path, b.seed_path, a.seed, b.seed)
    return ForeignDiff(
        kind=a.kind,
        differences=counted,
        seed=seed,
        ignored=[IgnoredShown(p, r, shown[p]) for p, r in ignored_entries.items()],
        user_ignored=[p.removeprefix("config.") for p in user_paths],
        user_ignored_differences=user_dropped,
        derived=restating,
    )


def _strip(d: Difference) -> Difference:
    """``config.lr`` -> ``lr``: config paths print as the trainer's own (its overrides use them)."""
    return (
        Difference(d.path.removeprefix("config."), d.a, d.b) if d.path.startswith("config.") else d
    )


def _exists(view_a: dict[str, Any], view_b: dict[str, Any], path: str) -> bool:
    from ablate.spec.paths import ABSENT
    from ablate.trainers.record import subtree

    return subtree(view_a, path) is not ABSENT or subtree(view_b, path) is not ABSENT


def diff_lines(result: ForeignDiff, name_a: str, name_b: str) -> list[str]:
    """What ``ablate diff`` prints for two foreign runs."""
    from ablate.spec.diff import format_value

    out: list[str] = []
    n = len(result.differences)

    def label(d: Difference) -> str:
        return f"the seed ({d.path})" if result.is_seed(d) else d.path

    if n == 0:
        out.append(f"comparable: no field differs between {name_a} and {name_b} ({result.kind})")
    elif n == 1:
        d = result.differences[0]
        out.append(
            f"comparable: exactly one field differs: {label(d)}: "
            f"{format_value(d.a)} vs {format_value(d.b)} ({result.kind})"
        )
    else:
        names = [label(d) for d in result.differences]
        shown = names if len(names) <= 12 else names[:10] + [f"... {len(names) - 10} more"]
        out.append(f"refused: {n} fields differ ({result.kind}): {', '.join(shown)}")
        out.append(f"  a = {name_a}\n  b = {name_b}")
        for d in result.differences[:40]:
            out.append(f"  {label(d)}: {format_value(d.a)} vs {format_value(d.b)}")
        if n > 40:
            out.append(f"  ... and {n - 40} more (--json lists all)")
    out.append(result.seed.text())
    for ig in result.ignored:
        what = (
            f"{len(ig.differences)} differing field(s), not counted"
            if ig.differences
            else "the same in both"
        )
        out.append(f"ignored: {ig.path}: {ig.reason} ({what})")
    if result.derived:
        out.append(
            f"derived, restating a counted config field (not counted): {len(result.derived)}"
        )
        for d in result.derived[:12]:
            out.append(f"  {d.path}: {format_value(d.a)} vs {format_value(d.b)}")
    if result.user_ignored:
        out.append(
            f"ignored (--ignore): {', '.join(result.user_ignored)} "
            f"({len(result.user_ignored_differences)} differing fields not counted)"
        )
    return out
