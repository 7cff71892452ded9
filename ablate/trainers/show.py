"""``ablate show``'s reading of a foreign record: identity, provenance, seed, ignored, config, derived."""

from __future__ import annotations

import yaml

from ablate.trainers.record import ForeignRecord


def foreign_record_text(rec: ForeignRecord) -> str:
    """The record, readable; ``--json`` prints the record itself."""
    out: list[str] = []
    p = rec.provenance
    if rec.run is not None:
        varied = f", {rec.run.varied.path} = {rec.run.varied.value!r}" if rec.run.varied else ""
        out.append(f"run {rec.run.run_id} (imported sweep {rec.run.sweep}{varied})")
    out.append(f"{rec.kind} run (a foreign run ablate did not train), read from {p.source}")
    out.append(f"config_hash {rec.config_hash}")
    if p.git:
        out.append("git " + ", ".join(f"{k} {v}" for k, v in sorted(p.git.items())))
    else:
        out.append("git: not dumped by the trainer")
    if p.versions:
        out.append("versions " + ", ".join(f"{k} {v}" for k, v in sorted(p.versions.items())))
    for key, value in sorted(p.extra.items()):
        out.append(f"{key}: {value}")
    out.append(f"dump files ({len(p.dump_sha256)}):")
    for name, digest in sorted(p.dump_sha256.items()):
        out.append(f"  {name}  sha256 {digest[:16]}")
    if rec.seed_path is None:
        out.append("seed: not located (no field named seed)")
    elif rec.seed is None:
        out.append(f"seed: {rec.seed_path} is unset (null): the trainer drew its own")
    else:
        out.append(f"seed: {rec.seed_path} = {rec.seed!r}")
    for ig in rec.ignored:
        out.append(f"ignored (not hashed, not compared): {ig.path}: {ig.reason}")
    out.append("--- config")
    out.append(yaml.safe_dump(rec.config, sort_keys=False, width=120).rstrip())
    if rec.derived:
        out.append("--- derived (not in the config dump; completed from elsewhere, hashed)")
        text = yaml.safe_dump(rec.derived, sort_keys=False, width=120).rstrip()
        out.extend(f"{line}  # derived" for line in text.splitlines())
    return "\n".join(out)
