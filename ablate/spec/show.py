"""``ablate show``'s reading of a run record: identity, provenance, dims, then the full config."""

from __future__ import annotations

from typing import Any

import yaml

from ablate.spec.diff import STRUCTURE_FIELDS, format_value, structure_aspects
from ablate.spec.record import RunRecord
from ablate.spec.stage import PENDING, parent_dir_of, stage_transfer_of


def _field_value(config: Any, dotted: str) -> Any:
    node = config
    for part in dotted.split("."):
        node = getattr(node, part)
    return node


def record_text(rec: RunRecord) -> str:
    """The record, readable: what ``ablate show RUN`` prints (``--json`` prints the record itself)."""
    out: list[str] = []
    c, p = rec.config, rec.provenance
    if rec.run is not None:
        varied = (
            f", {rec.run.varied.path} = {format_value(rec.run.varied.value)}"
            if rec.run.varied
            else ""
        )
        out.append(f"run {rec.run.run_id} (sweep {rec.run.sweep}{varied})")
    out.append(f"config_hash {rec.config_hash}")
    dirty = " (dirty, diff " + (p.git.diff_sha256 or "")[:12] + ")" if p.git.dirty else ""
    out.append(f"git {p.git.commit or 'unknown'}{dirty}; created {p.created_utc} on {p.host}")
    out.append("versions " + ", ".join(f"{k} {v}" for k, v in p.versions.items()))
    d = c.derived
    out.append(
        f"robot {c.robot.name} ({c.robot.mjcf}); seed {c.seed}; critic {c.critic.topology} "
        f"({d.n_critics} critic{'s' if d.n_critics > 1 else ''})"
    )
    out.append(f"{'branch':<6}  joints  obs  action (applied)  actor params  critic params")
    for name, b in (("loco", d.loco), ("arm", d.arm)):
        out.append(
            f"{name:<6}  {len(b.joints):>6}  {b.obs:>3}  {b.action:>6} ({b.action_applied:>2})     "
            f"{b.actor_params:>12,}  {b.critic_params:>13,}"
        )
    if d.unified_critic_params:
        out.append(
            f"unified critic: {d.unified_critic_obs} obs, {d.unified_critic_params:,} params"
        )
    set_by = ", ".join(
        f"{f}={format_value(_field_value(c, f))}"
        for f in STRUCTURE_FIELDS
        if f in ("critic.topology", "critic.reward_routing", "optimizer.split")
        or (rec.run is not None and rec.run.varied is not None and rec.run.varied.path == f)
    )
    out.append(f"learner structure (derived.learner, from {set_by}):")
    for what, text in structure_aspects(d.learner).items():
        out.append(f"  {what}: {text}")
    if rec.run is not None and rec.run.varied is not None:
        out.append(
            f"  (the sweep varies {rec.run.varied.path}; `ablate diff` lists what of this it changes)"
        )
    out.append(
        f"budget {c.budget.n_envs} envs x {c.budget.rollout_steps} steps x {c.budget.iterations} iterations "
        f"= {d.total_env_steps:,} env steps; policy dt {d.policy_dt} s, episode {d.episode_steps} steps"
    )
    assert c.curriculum.levels is not None
    out.append(f"curriculum {c.curriculum.schedule}: {len(c.curriculum.levels)} levels")
    stage = stage_transfer_of(c)
    if stage is not None:
        how = "frozen" if stage.frozen else "fine-tuned"
        if stage.frozen:
            how += ", acting on its mean" if stage.frozen_actions == "mean" else ", sampling"
        sha = stage.checkpoint_sha256 or (
            f"{PENDING} (bound into this record once the parent has trained)"
        )
        out.append(
            f"stage: {stage.branch} branch from parent {str(stage.parent)[:12]} "
            f"({parent_dir_of(stage) or stage.checkpoint}), {how}; checkpoint sha256 {sha}"
        )
    out.append("--- config")
    config = c.model_dump(mode="json")
    config.pop("derived")
    out.append(yaml.safe_dump(config, sort_keys=False, width=120).rstrip())
    return "\n".join(out)
