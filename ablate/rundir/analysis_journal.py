"""The sweep's analysis journal: ``<records>/<sweep>/analysis_journal.json``.

``ablate launch`` appends to it after its refusals and before any run starts: the analysis
hash, the analysis itself, the runs the launch covers, how many of them had already started,
and the design's feasibility. A launch with the same analysis over the same runs adds
nothing (a relaunch changes no byte). The report compares the analysis it applies with the
first entry recorded before any of its runs started.

Below the launch and the report, which both use it: the design it records is computed above
(``ablate.report.preregistration``) and handed in as a :class:`Design`. No torch.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Protocol

from ablate.errors import UserError
from ablate.io import RunDir, atomic_write_json
from ablate.spec.analysis import Analysis, analysis_hash
from ablate.spec.loading import read_json_file

JOURNAL = "analysis_journal.json"


class Design(Protocol):
    """What the journal records of a design (``ablate.report.design.Feasibility``)."""

    @property
    def exploratory(self) -> bool: ...

    def to_json(self) -> dict[str, Any]: ...


def read_journal(sweep_dir: Path) -> list[dict[str, Any]]:
    path = Path(sweep_dir) / JOURNAL
    if not path.is_file():
        return []
    doc = read_json_file(path, what="analysis journal")
    if not isinstance(doc, dict) or not isinstance(doc.get("entries"), list):
        raise UserError("is not an ablate analysis journal (no entries list)", file=str(path))
    return doc["entries"]


def record_analysis(
    sweep_dir: Path,
    analysis: Analysis,
    run_dirs: list[Path],
    feasibility: Design,
    *,
    budget: str | None,
) -> dict[str, Any]:
    """Append the analysis to the journal unless its last entry for these runs has the same hash."""
    run_ids = sorted(Path(d).name for d in run_dirs)
    started_ids = sorted(
        Path(d).name for d in run_dirs if RunDir(Path(d)).read_state() not in (None, "planned")
    )
    started = len(started_ids)
    h = analysis_hash(analysis)
    entries = read_journal(sweep_dir)
    same_runs = [e for e in entries if e.get("run_ids") == run_ids]
    if same_runs and same_runs[-1].get("analysis_hash") == h:
        return same_runs[-1]
    entry = {
        "recorded_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "analysis_hash": h,
        "analysis": analysis.model_dump(mode="json"),
        "budget": budget,
        "run_ids": run_ids,
        "runs_started_before": started,
        "started_run_ids": started_ids,
        "before_first_run": started == 0,
        "exploratory": feasibility.exploratory,
        "design": feasibility.to_json(),
    }
    atomic_write_json(Path(sweep_dir) / JOURNAL, {"entries": [*entries, entry]})
    return entry


def preregistered_entry(sweep_dir: Path, run_ids: list[str]) -> dict[str, Any] | None:
    """The first journal entry that covers all of ``run_ids`` and was recorded before any of
    them started.

    A launch that adds seeds to a sweep whose first seeds are done journals its analysis with
    those done runs as started; the new seeds' report still finds that entry, because it
    names which runs had started. An entry older than that list only counts if no run of its
    launch had started.
    """
    wanted = set(run_ids)
    for e in read_journal(sweep_dir):
        if not wanted <= set(e.get("run_ids", ())):
            continue
        started = e.get("started_run_ids")
        fixed_before = (
            not wanted & set(started) if isinstance(started, list) else e.get("before_first_run")
        )
        if fixed_before:
            return e
    return None
