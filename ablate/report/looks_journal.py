"""The looks journal of a sequential study: ``<records>/<sweep>/looks_journal.json``.

Append-only and hash-chained: each entry holds the analysis hash, the look's statistic,
level and decision, the run ids it used with each eval.json's ``content_sha256``, the
previous entry's sha256 and its own. ``ablate launch`` (:mod:`ablate.study.looks`) appends;
the report (:mod:`ablate.report.sequential_verdict`) reads. Unlike the analysis journal
(:mod:`ablate.rundir.analysis_journal`), which the launch below the report writes, it
lives with the report: only the study above the report writes it.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import atomic_write_json
from ablate.spec.loading import read_json_file

LOOKS_JOURNAL = "looks_journal.json"


@dataclass(frozen=True)
class LookEntry:
    """One journalled look."""

    look: int
    seeds_per_arm: int
    metric: str
    baseline: str
    other: str
    level: float
    p: float
    difference: float
    decision: str  # efficacy | futility | continue | none
    runs: dict[str, str]  # run id -> its eval.json content_sha256
    values: dict[str, list[float]]  # arm -> per-seed values, seed order


def _entry_sha256(entry: dict[str, Any]) -> str:
    from ablate.spec.record import canonical_json

    body = {k: v for k, v in entry.items() if k != "entry_sha256"}
    return hashlib.sha256(canonical_json(body).encode("utf-8")).hexdigest()


def read_looks(sweep_dir: Path, analysis_sha: str | None = None) -> list[dict[str, Any]]:
    """The journalled looks, each verified (its hash, the chain, the analysis hash if given)."""
    path = Path(sweep_dir) / LOOKS_JOURNAL
    if not path.exists():
        return []
    data = read_json_file(path, what="looks journal")
    if not isinstance(data, list):
        raise UserError("is not a list of looks; it was changed by hand", file=str(path))
    previous = None
    for i, entry in enumerate(data):
        where = f"[{i}]"
        if not isinstance(entry, dict) or entry.get("entry_sha256") != _entry_sha256(entry):
            raise UserError(
                "does not match its sha256: a journalled look was changed; refusing it",
                file=str(path),
                field=where,
            )
        if entry.get("previous_sha256") != previous or entry.get("look") != i + 1:
            raise UserError(
                "breaks the journal's chain (a look removed, reordered or inserted); refusing it",
                file=str(path),
                field=where,
            )
        if analysis_sha is not None and entry.get("analysis_hash") != analysis_sha:
            raise UserError(
                f"was taken under analysis {str(entry.get('analysis_hash'))[:12]}, but the sweep's "
                f"analysis is now {analysis_sha[:12]}: a sequential design cannot change after "
                "its first look (restore the analysis, or start the study in a new records dir)",
                file=str(path),
                field=where + ".analysis_hash",
            )
        previous = entry["entry_sha256"]
    return data


def append_look(sweep_dir: Path, entry: LookEntry, analysis_sha: str) -> None:
    looks = read_looks(sweep_dir, analysis_sha)
    record: dict[str, Any] = {
        **vars(entry),
        "analysis_hash": analysis_sha,
        "taken_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "previous_sha256": looks[-1]["entry_sha256"] if looks else None,
    }
    record["entry_sha256"] = _entry_sha256(record)
    atomic_write_json(Path(sweep_dir) / LOOKS_JOURNAL, [*looks, record])


def as_entry(data: dict[str, Any]) -> LookEntry:
    keys = LookEntry.__dataclass_fields__
    return LookEntry(**{k: data[k] for k in keys})
