"""The drift gate of an imported study: ``ablate lock <records>/<NAME>`` and ``ablate check``.

``<records>/<NAME>/study.lock.json`` = ``{lock_version, kind, sweep, varied, seed_path,
held, held_hash, runs: [{run_id, config_hash}], analysis, analysis_hash}``. ``held`` is
what nobody varied: the first run's hashed view without the varied field and the seed
(``ablate.trainers.study.held_view``), plus ``provenance.git`` / ``versions``.

``ablate check <records>/<NAME> [--run DIR ...]`` verifies the study record, the lock and
every run's record, then compares with the lock's ``held``: each imported run re-read from
its source directory when it is still there (a source whose config changed after import
drifts, named by its config hash), and each ``--run DIR`` (a new run, not imported): a
field nobody varied that moved is drift; so is an analysis edited after the lock.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from ablate.errors import UserError
from ablate.io import atomic_write_text
from ablate.spec.diff import Difference, compare_data
from ablate.spec.loading import read_json_file
from ablate.spec.lock import ANALYSIS_ENTRY, RecordCheck, RunDrift
from ablate.spec.record import canonical_json
from ablate.trainers.study import held_view, read_study, study_records

LOCK_VERSION = 1
LOCK_FILE = "study.lock.json"


def _sha(data: Any) -> str:
    return hashlib.sha256(canonical_json(data).encode("utf-8")).hexdigest()


def lock_study(study_dir: Path) -> Path:
    """Write ``study.lock.json`` in the study's folder; returns its path."""
    study_dir = Path(study_dir)
    study = read_study(study_dir)
    records = study_records(study_dir, study)
    held = held_view(records[0], study.varied)
    doc = {
        "lock_version": LOCK_VERSION,
        "kind": study.kind,
        "sweep": study.sweep,
        "varied": study.varied,
        "seed_path": study.seed_path,
        "held": held,
        "held_hash": _sha(held),
        "runs": [{"run_id": r.run_id, "config_hash": r.config_hash} for r in study.runs],
        "analysis": study.analysis.model_dump(mode="json"),
        "analysis_hash": study.analysis_hash,
    }
    out = study_dir / LOCK_FILE
    atomic_write_text(out, json.dumps(doc, indent=1, sort_keys=True, allow_nan=False) + "\n")
    return out


def read_study_lock(study_dir: Path) -> dict[str, Any]:
    path = Path(study_dir) / LOCK_FILE
    if not path.is_file():
        raise UserError(
            f"has no lock ({path}); write one with `ablate lock {study_dir}`", file=str(study_dir)
        )
    doc = read_json_file(path, what="study lock", hint="relock it")
    if not isinstance(doc, dict) or doc.get("lock_version") != LOCK_VERSION or "held" not in doc:
        raise UserError(f"is not a study lock (version {LOCK_VERSION}); relock it", file=str(path))
    if _sha(doc["held"]) != doc.get("held_hash"):
        raise UserError(
            "held does not match its held_hash: the lock was edited by hand; relock it",
            file=str(path),
            field="held",
        )
    return doc


def check_study(
    study_dir: Path,
    new_runs: list[Path] = (),  # type: ignore[assignment]
) -> tuple[list[RunDrift], RunDrift, list[RecordCheck]]:
    """(run drifts, the analysis entry, failed record checks) of one imported study.

    A record that does not verify ends the check of its study: one failed RecordCheck."""
    from ablate.trainers.lookup import read_foreign_dir

    study_dir = Path(study_dir)
    doc = read_study_lock(study_dir)
    checks: list[RecordCheck] = []
    try:
        study = read_study(study_dir)
        records = study_records(study_dir, study)
    except UserError as err:
        checks.append(RecordCheck(str(study_dir), False, str(err)))
        return [], RunDrift(ANALYSIS_ENTRY, doc["sweep"], None, []), checks
    name = study.sweep
    drifts: list[RunDrift] = []
    for run, rec in zip(study.runs, records, strict=True):
        source = Path(rec.provenance.source)
        diffs: list[Difference] = []
        if source.exists():
            # a plain dump's seed is where its sweep declared it (a command trainer's)
            declared = rec.seed_path if rec.kind == "plain" else None
            current = read_foreign_dir(source, kind=rec.kind, seed_path=declared)
            if current.config_hash != rec.config_hash:
                diffs.append(Difference("config_hash", rec.config_hash, current.config_hash))
            diffs += compare_data(doc["held"], held_view(current, doc["varied"]))
        else:
            diffs += compare_data(doc["held"], held_view(rec, doc["varied"]))
        drifts.append(RunDrift(run.run_id, name, None, diffs))
    for path in new_runs:
        current = read_foreign_dir(Path(path))
        if current.kind != doc["kind"]:
            diffs = [Difference("kind", doc["kind"], current.kind)]
        else:
            diffs = compare_data(doc["held"], held_view(current, doc["varied"]))
        drifts.append(RunDrift(str(path), name, None, diffs))
    analysis = compare_data(doc["analysis"], study.analysis.model_dump(mode="json"))
    entry = RunDrift(
        ANALYSIS_ENTRY,
        name,
        None,
        [Difference(f"analysis.{d.path}", d.a, d.b) for d in analysis],
    )
    return drifts, entry, checks
