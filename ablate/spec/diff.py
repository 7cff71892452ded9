"""Field-by-field comparison of two run records: comparable (<= 1 field differs) or refused.

What is compared: the whole resolved ``config`` (dotted YAML paths, list items by index),
and from ``provenance`` the git commit, dirty flag and diff hash and every package
version. Not compared: timestamps, host, platform, ``run`` (a run's identity differs by
construction) and location fields (``robot.mjcf``; its sha256 is compared).
``derived.*`` differences are listed but not counted: derived values are a function of
the rest of the config, so they never differ alone.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.spec.loading import load_spec, load_yaml, with_file
from ablate.spec.paths import ABSENT, flatten_aligned, parse_path
from ablate.spec.record import (
    RunRecord,
    canonical_json,
    make_record,
    read_record,
    without_locations,
)
from ablate.spec.resolve import resolve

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
class DiffResult:
    differences: list[Difference]  # counted
    derived: list[Difference] = field(default_factory=list)  # listed, not counted
    ignored: list[str] = field(default_factory=list)  # --ignore paths given
    ignored_differences: list[Difference] = field(default_factory=list)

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
    counted, derived, dropped = [], [], []
    for d in compare_data(view_a, view_b):
        if any(_under(d.path, p) for p in ignore):
            dropped.append(d)
        elif d.path.startswith("derived."):
            derived.append(d)
        else:
            counted.append(d)
    return DiffResult(
        differences=counted, derived=derived, ignored=list(ignore), ignored_differences=dropped
    )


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
