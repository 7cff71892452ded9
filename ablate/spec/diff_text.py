"""``ablate diff`` of two ablate records as text: the verdict, each differing field by section,
a shared parent, pending bindings, what the difference implies, initial weights, derived and
ignored fields. What it prints is :func:`diff_lines`; the comparison is ``ablate.spec.diff``.
"""

from __future__ import annotations

from typing import Any

from ablate.spec.diff import DiffResult, confounds, format_value, group_by_section
from ablate.spec.record import RunRecord
from ablate.spec.stage import PENDING

#: fields shown per section (more than this: the first SHOWN_CUT and a count)
SHOWN_PER_SECTION = 12
SHOWN_CUT = 10
#: derived fields shown before "... and N more"
SHOWN_DERIVED = 12


def _bare(v: Any) -> str:
    """A sha256 or ``pending`` as it reads, unquoted."""
    return v if isinstance(v, str) else format_value(v)


def diff_lines(result: DiffResult, rec_a: RunRecord, rec_b: RunRecord, a: str, b: str) -> list[str]:
    """The lines ``ablate diff A B`` prints for ``result = diff_records(rec_a, rec_b)``."""
    out = _verdict_lines(result, a, b)
    out += _shared_parent_lines(rec_a, rec_b)
    if result.pending:
        out.append(
            "pending (bound once the parent has trained; not compared): "
            + "; ".join(f"{d.path}: {_bare(d.a)} vs {_bare(d.b)}" for d in result.pending)
        )
    if result.implied:
        causes = sorted({c for d in result.implied for c in d.cause})
        out.append(f"implied by {', '.join(causes)} (what it means for the learner, not counted):")
        out += [f"  {imp.what}: {imp.a}  vs  {imp.b}" for imp in result.implied]
    if result.init_weights is not None:
        w = result.init_weights
        out.append(
            "initial weights: started identical: "
            + (", ".join(w.identical) or "none")
            + (f"; differ: {', '.join(w.different)}" if w.different else "")
            + (f"; only in a: {', '.join(w.only_a)}" if w.only_a else "")
            + (f"; only in b: {', '.join(w.only_b)}" if w.only_b else "")
        )
    if result.derived:
        out.append(f"derived (follows from the config, not counted): {len(result.derived)} fields")
        out += [
            f"  {d.path}: {format_value(d.a)} vs {format_value(d.b)}"
            for d in result.derived[:SHOWN_DERIVED]
        ]
        if len(result.derived) > SHOWN_DERIVED:
            out.append(f"  ... and {len(result.derived) - SHOWN_DERIVED} more (--json lists all)")
    if result.ignored:
        out.append(
            f"ignored: {', '.join(result.ignored)} ({len(result.ignored_differences)} differing fields not counted)"
        )
    return out


def _verdict_lines(result: DiffResult, a: str, b: str) -> list[str]:
    n = len(result.differences)
    if n == 0:
        return [f"comparable: no field differs between {a} and {b}"]
    if n == 1:
        d = result.differences[0]
        return [
            f"comparable: exactly one field differs: {d.path}: {format_value(d.a)} vs {format_value(d.b)}"
        ]
    names = confounds(result.differences)
    out = [
        f"refused: {n} fields differ ({len(names)} settings: {', '.join(names)})",
        f"  a = {a}",
        f"  b = {b}",
    ]
    for section, diffs in group_by_section(result.differences).items():
        out.append(f"[{section}]")
        # whole settings (curriculum.schedule) before list items (levels[3].vx)
        diffs = sorted(diffs, key=lambda d: "[" in d.path)
        shown = diffs if len(diffs) <= SHOWN_PER_SECTION else diffs[:SHOWN_CUT]
        out += [f"  {d.path}: {format_value(d.a)} vs {format_value(d.b)}" for d in shown]
        if len(shown) < len(diffs):
            out.append(
                f"  ... and {len(diffs) - len(shown)} more under [{section}] (--json lists all)"
            )
    return out


def _shared_parent_lines(rec_a: RunRecord, rec_b: RunRecord) -> list[str]:
    """One line per parent stage both records start from (the same parent, the same bytes or pending)."""

    def stage(t: Any) -> Any:
        return t.model_copy(update={"checkpoint_sha256": None})

    out = []
    for t in rec_a.config.transfer:
        other = next((u for u in rec_b.config.transfer if stage(u) == stage(t)), None)
        if t.parent is None or other is None:
            continue
        how = "frozen" if t.frozen else "fine-tuned"
        if t.frozen and t.frozen_actions == "mean":
            how += ", acting on its mean"
        shas = {(x.checkpoint_sha256 or PENDING)[:12] for x in (t, other)}
        if len(shas - {PENDING}) > 1:
            continue  # other parent bytes: a counted difference above, not a shared parent
        out.append(
            f"shared parent: both start from parent {t.parent[:12]}'s {t.branch} branch ({how}), "
            f"checkpoint sha256 {' vs '.join(sorted(shas))}"
        )
    return out
