"""Runs on disk for report (and eval) tests: real resolved records, eval.json and telemetry.mcap files.

The values are chosen by the tests (known answers); the records are the real thing
(resolved, hashed, verified on read), so the refusal rules are tested on real records.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ablate.io import RunDir, atomic_write_bytes, atomic_write_json, sha256_file
from ablate.rundir.binding import seal
from ablate.rundir.protocol import protocol_hash
from ablate.spec.record import RunInfo, Varied, make_record, run_id_for, write_record
from ablate.spec.resolve import resolve
from ablate.spec.schema import RunSpec

SWEEP = "critic_only"
ARMS = ("unified", "per_branch")


def write_telemetry(path: Path, rows: list[dict[str, Any]]) -> None:
    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        schema = w.register_schema("ablate.train.iteration", "jsonschema", b'{"type": "object"}')
        ch = w.register_channel("/train/iteration", "json", schema)
        for i, row in enumerate(rows):
            w.add_message(ch, log_time=i, publish_time=i, data=json.dumps(row).encode())
        w.finish()


def eval_payload(
    config: Any, standing: dict[str, float], walking: dict[str, float] | None = None
) -> dict[str, Any]:
    def mode(values: dict[str, float]) -> dict[str, Any]:
        base = {
            "validated_reach_rate": 0.5,
            "position_only_rate": 0.6,
            "mean_time_to_reach_steps": 20.0,
            "validated_per_1k_steps": 7.0,
            "timeout_rate": 0.4,
            "mean_displacement_m": 0.2,
            "arm_action_magnitude": 1.0,
            "falls": 0,
            "steps": 3000,
        }
        base.update(values)
        return base

    out = {
        "protocol_hash": protocol_hash(config.evaluation),
        "target_sequence_sha256": "ab" * 32,
        "standing": mode(standing),
    }
    out["walking"] = mode(walking or {}) | {"velocity_tracking_error_xy_mps": 0.1}
    return out


def make_run(
    root: Path,
    arm: str,
    seed: int,
    *,
    spec_changes: dict[str, Any] | None = None,
    state: str = "done",
    standing: dict[str, float] | None = None,
    evaluated: bool = True,
    telemetry: bool = True,
    run_id: str | None = None,
    trained_on: str | None = None,
    evaluated_on: str | None = None,
    final_level: int = 2,
) -> RunDir:
    """``trained_on`` / ``evaluated_on``: the numerics platform status.json / eval.json name
    (None: not recorded, as in files written before ablate recorded it); ``final_level``: the
    last curriculum level of the fabricated telemetry (levels 0, 0, 1, 1, 2, 2 up to it)."""
    data: dict[str, Any] = {
        "seed": seed,
        "critic": {"topology": arm},
        "budget": {"n_envs": 8, "iterations": 4},
        "ppo": {"minibatch_size": 64},
    }
    for k, v in (spec_changes or {}).items():
        data.setdefault(k, {}).update(v) if isinstance(v, dict) else data.__setitem__(k, v)
    config = resolve(RunSpec.model_validate(data))
    rec = make_record(config)
    rid = run_id or run_id_for(SWEEP, arm, seed, rec.config_hash)
    rec = rec.model_copy(
        update={
            "run": RunInfo(
                run_id=rid, sweep=SWEEP, varied=Varied(path="critic.topology", value=arm)
            )
        }
    )
    run = RunDir(root / SWEEP / rid)
    write_record(run.path, rec)
    if telemetry or state == "done":
        shift = 1.0 if arm == "per_branch" else 0.0
        write_telemetry(
            run.telemetry,
            [
                {
                    "iteration": i,
                    "reward/loco": 0.1 * i + seed * 0.05,
                    "reward/arm": 0.2 * i + shift + seed * 0.03,
                    "validated_reach_rate": min(1.0, 0.1 * i + 0.05 * seed),
                    "curriculum_level": min(i // 2, final_level),
                    "validated_reaches": 3 + i + seed,
                    "falls": 1,
                }
                for i in range(6)
            ],
        )
    if state == "done":  # a done run proves its files: a (fabricated) checkpoint, hashed
        atomic_write_bytes(run.final_checkpoint, f"weights of {rid}".encode())
        run.write_done(rec.config_hash, iteration=4, iterations=4, numerics=trained_on)
    else:
        run.write_status(state, iteration=4, iterations=4)
    if evaluated:
        payload = eval_payload(config, standing or {})
        # a fabricated per-step log, bound like the one `ablate eval` writes
        atomic_write_bytes(run.eval_mcap, f"per-step log of {rid}".encode())
        payload |= {
            "eval_mcap_sha256": sha256_file(run.eval_mcap),
            "run_id": rid,
            "config_hash": rec.config_hash,
            "checkpoint_sha256": sha256_file(run.final_checkpoint)
            if run.final_checkpoint.exists()
            else None,
        }
        if evaluated_on is not None:
            payload["numerics"] = evaluated_on
        atomic_write_json(run.eval_json, seal(payload))
    return run


def run_path(root: Path, arm: str, seed: int) -> Path:
    """The run directory :func:`make_run` made for ``arm`` and ``seed`` (ids end in a hash)."""
    (path,) = (root / SWEEP).glob(f"{SWEEP}-{arm}-s{seed}-*")
    return path
