"""eval.json bound to its run: whose record, which checkpoint, which protocol, which content.

``ablate eval`` writes, besides the metrics, the run's ``run_id`` and ``config_hash``, the
``checkpoint_sha256`` of the final checkpoint it evaluated, the ``protocol_hash`` of
``config.evaluation`` and ``content_sha256``, a hash over everything else in the file.
:func:`check_eval` refuses an eval.json whose binding does not match its run directory:
hand-edited metrics, one copied from another run, another checkpoint, config or protocol.

No heavy imports: the report checks bindings without mujoco or torch.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from ablate.io import BrokenFile, RunDir, read_small_json, sha256_file
from ablate.rundir.protocol import protocol_hash
from ablate.rundir.verify import Verdict
from ablate.spec.record import canonical_json, read_record

EVAL_MAX_BYTES = 16 << 20
#: eval.json keys that hold no metric (hashes, names, the protocol itself)
NOT_METRICS = ("target_sequence_sha256", "env_counters")


def eval_content_sha256(data: dict[str, Any]) -> str:
    """sha256 over eval.json's canonical JSON without its own ``content_sha256`` key."""
    body = {k: v for k, v in data.items() if k != "content_sha256"}
    return hashlib.sha256(canonical_json(body).encode("utf-8")).hexdigest()


def seal(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with its ``content_sha256`` set (what ``ablate eval`` writes)."""
    return {**data, "content_sha256": eval_content_sha256(data)}


def read_eval(path: Path) -> dict[str, Any]:
    """eval.json as an object; BrokenFile (one line naming it) when truncated, not an object, NaN."""
    data = read_small_json(path, limit=EVAL_MAX_BYTES, what="eval.json")
    if not isinstance(data, dict):
        raise BrokenFile(f"is not a JSON object (got {type(data).__name__})", file=str(path))
    return data


def _numbers_where_numbers_go(data: dict[str, Any], file: str) -> None:
    modes = data.get("modes")
    for mode in modes if isinstance(modes, list) else ("standing", "walking"):
        section = data.get(mode)
        if section is None:
            continue
        if not isinstance(section, dict):
            raise BrokenFile("is not an object", file=file, field=str(mode))
        for key, value in section.items():
            if key in NOT_METRICS:
                continue
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int | float)
            ):
                raise BrokenFile(
                    f"is {value!r}; allowed: a number or null", file=file, field=f"{mode}.{key}"
                )


def check_eval(run: RunDir, data: dict[str, Any], verdict: Verdict) -> None:
    """Refuse (BrokenFile naming eval.json and the field) an eval.json that is not this run's.

    ``verdict`` is the run's own (:func:`ablate.rundir.verify.verify_done`); it must be done.
    Checked in order: every metric a number, the content hash (a hand edit), run id and
    config hash (copied from another run), the checkpoint sha256 (another policy), the
    protocol hash (another protocol), and eval.mcap's sha256 (the per-step log the metrics
    were computed from: truncated, replaced or lost after `ablate eval` wrote it).
    """
    file = str(run.eval_json)
    if not verdict.ok:
        raise BrokenFile(
            f"belongs to a run that is not verified done ({verdict.problem or verdict.state})",
            file=file,
        )
    _numbers_where_numbers_go(data, file)
    recorded = data.get("content_sha256")
    if recorded is None:
        raise BrokenFile(
            "is missing: this eval.json was not sealed by `ablate eval`; rerun it",
            file=file,
            field="content_sha256",
        )
    if recorded != eval_content_sha256(data):
        raise BrokenFile(
            "does not match eval.json's content: it was edited after `ablate eval` wrote it; "
            "rerun `ablate eval`",
            file=file,
            field="content_sha256",
        )
    record = read_record(run.record)
    expected = {
        "run_id": record.run_id,
        "config_hash": record.config_hash,
        "checkpoint_sha256": verdict.final_checkpoint_sha256,
        "protocol_hash": protocol_hash(record.config.evaluation),
    }
    for key, want in expected.items():
        got = data.get(key)
        if got != want:
            raise BrokenFile(
                f"is {str(got)[:16]!r}, this run's is {str(want)[:16]!r}: it is not the evaluation "
                "of this run's checkpoint under its protocol; rerun `ablate eval`",
                file=file,
                field=key,
            )
    _check_eval_mcap(run, data, file)


def _check_eval_mcap(run: RunDir, data: dict[str, Any], file: str) -> None:
    recorded = data.get("eval_mcap_sha256")
    if not isinstance(recorded, str):
        raise BrokenFile(
            "is missing: this eval.json does not bind its eval.mcap; rerun `ablate eval`",
            file=file,
            field="eval_mcap_sha256",
        )
    mcap = run.eval_mcap
    if mcap.is_symlink() or not mcap.is_file():
        raise BrokenFile(
            "is missing: eval.json's per-step log is gone (eval_mcap_sha256 names it); "
            "rerun `ablate eval`",
            file=str(mcap),
        )
    got = sha256_file(mcap)
    if got != recorded:
        raise BrokenFile(
            f"has sha256 {got[:12]}, eval.json's eval_mcap_sha256 is {recorded[:12]}: it is not "
            "the log this evaluation wrote; rerun `ablate eval`",
            file=str(mcap),
        )


def verified_eval(run: RunDir, verdict: Verdict) -> dict[str, Any] | None:
    """The run's eval.json after :func:`check_eval`; None when there is none."""
    if not run.eval_json.exists() and not run.eval_json.is_symlink():
        return None
    data = read_eval(run.eval_json)
    check_eval(run, data, verdict)
    return data
