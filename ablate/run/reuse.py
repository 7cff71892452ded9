"""Content-addressed reuse: a run whose config hash is already done, verified, in the records dir
is not trained again, by this sweep or another.

A run's identity is its config hash (docs/record.md). Before a launch trains a run it looks
for a *donor*: another run directory under the same records dir whose record has the same
config hash, whose status is ``done`` and whose final checkpoint still has the sha256 its
trainer recorded. The run then takes the donor's training outputs as hard links (the same
bytes and the same mtimes; nothing of the donor is written) and a ``done`` status that says
``reused_from: <sweep>/<run_id>``; ``ablate status`` shows it as ``reused``. Its own
record.json (its sweep, its run id) stays as planned, and evaluation writes its own eval.json.

Run ids end in ``-<hash8>`` (parents in ``-<hash16>``), so finding donors reads only the
records whose folder name matches the hash. stdlib only.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ablate.errors import UserError
from ablate.io import RunDir, sha256_file
from ablate.run.journal import hold_run_lock
from ablate.spec.record import RunRecord, read_record
from ablate.spec.stage import stage_transfer_of

# What is the run's own and never taken from a donor: its identity, its journal, its lock,
# its evaluation (bound to its run id), and the logs of its own attempts.
OWN_FILES = frozenset(
    {
        "record.json",
        "status.json",
        "eval.json",
        "eval.mcap",
        "worker.log",
        "traceback.txt",
        ".run.lock",
    }
)


def verified_done(run: RunDir) -> str | None:
    """Why ``run`` is not a usable done run (None: it is): done, record verifies, checkpoint intact."""
    status = run.read_status_lenient()
    if status.state != "done":
        return f"is {status.state or 'missing'}, not done"
    if status.reused_from is not None and not run.final_checkpoint.is_file():
        return "is reused but lost its files"
    try:
        read_record(run.path)
    except UserError as err:
        return str(err)
    if not run.final_checkpoint.is_file():
        return "is done but has no checkpoints/final.safetensors"
    recorded = status.checkpoint_sha256 or (status.artifacts or {}).get(
        "checkpoints/final.safetensors"
    )
    if recorded is not None and sha256_file(run.final_checkpoint) != recorded:
        return "its final checkpoint no longer has the sha256 its trainer recorded"
    if not run.telemetry.is_file():
        return "is done but has no telemetry.mcap"
    return None


def _parent_bytes(record: RunRecord) -> str | None:
    t = stage_transfer_of(record.config)
    return None if t is None else t.checkpoint_sha256


def find_donor(records: Path, run: RunDir, record: RunRecord) -> RunDir | None:
    """A verified done run elsewhere under ``records`` with ``record``'s config hash (and, for a
    child, the same parent checkpoint bytes, which the hash does not cover); first by name."""
    records = Path(records)
    me = run.path.resolve()
    config_hash = record.config_hash
    for candidate in sorted(records.glob(f"*/*-{config_hash[:8]}*")):
        if candidate.resolve() == me or not (candidate / "record.json").is_file():
            continue
        donor = RunDir(candidate)
        try:
            theirs = read_record(donor.path)
        except UserError:
            continue
        if theirs.config_hash != config_hash or _parent_bytes(theirs) != _parent_bytes(record):
            continue
        if verified_done(donor) is None:
            return donor
    return None


def _link_or_copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst)
    except OSError:  # another filesystem, or links not allowed: a copy keeps bytes and mtime
        shutil.copy2(src, dst)


def reuse(records: Path, run: RunDir) -> RunDir | None:
    """Make ``run`` done from a donor, if one exists; returns the donor (None: train it).

    Under the run's lock, so no worker of this or another launch is on it meanwhile; a run
    that is done already, held elsewhere, or has no record yet is left alone.
    """
    if not run.record.is_file():
        return None
    if run.read_status_lenient().state == "done":
        return None
    donor = find_donor(records, run, read_record(run.path))
    if donor is None:
        return None
    with hold_run_lock(run) as claimed:
        if not claimed or run.read_status_lenient().state == "done":
            return None
        take_from(records, run, donor)
    return donor


def take_from(records: Path, run: RunDir, donor: RunDir) -> None:
    """Make ``run`` done with ``donor``'s training outputs; the caller holds ``run``'s lock."""
    for name in ("telemetry.mcap", "checkpoints", "traceback.txt"):
        target = run.path / name
        if target.is_dir():
            shutil.rmtree(target)
        elif target.exists():
            target.unlink()
    for src in sorted(donor.path.rglob("*")):
        rel = src.relative_to(donor.path)
        if src.is_file() and rel.parts[0] not in OWN_FILES and not rel.name.startswith("."):
            _link_or_copy(src, run.path / rel)
    donor_status = donor.read_status_lenient()
    # the donor's done status, manifest included (the linked files are the same bytes)
    carried = {
        k: getattr(donor_status, k)
        for k in (
            "iteration",
            "iterations",
            "fps",
            "level",
            "checkpoint_sha256",
            "artifacts",
            "config_hash",
        )
        if getattr(donor_status, k) is not None
    }
    rel_donor = donor.path.resolve().relative_to(Path(records).resolve())
    run.write_status(
        "done",
        reason=None,
        reused_from=str(rel_donor),
        record_sha256=sha256_file(run.record),  # its own record (its sweep and run id)
        **carried,
    )
