"""First-divergence audit: where two runs' first steps part, without training either.

``audit_pair(a, b)`` builds both learners on their envs (as ``train_run`` does), resets
them and collects one rollout each, then compares, in the order the first step consumes
them:

1. ``first reset``: the observations of the first reset (every branch, bit for bit);
2. ``targets``: the target of every env at every step of the first rollout;
3. ``actors``: the initial weights of the modules both learners have that are not
   critics (each actor: trunk, head, log-std), by sha256;
4. ``first rollout actions``: the sampled actions of the whole first rollout;
5. ``critic``: the critic modules (trunks and value heads: the same names with the same
   sha256 in both, and no module only in one) and the first rollout's values.

The first stage that disagrees is where the runs part. Two arms of a critic ablation at
one seed must part first at ``critic``; two seeds part at ``first reset``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from ablate.errors import UserError
from ablate.learn import seeding
from ablate.spec.schema import RunConfig

STAGES = ("first reset", "targets", "actors", "first rollout actions", "critic")


@dataclass(frozen=True)
class StageResult:
    stage: str
    agree: bool
    detail: str

    def to_json(self) -> dict[str, Any]:
        return {"stage": self.stage, "agree": self.agree, "detail": self.detail}


@dataclass(frozen=True)
class AuditResult:
    stages: list[StageResult]
    n_envs: int
    rollout_steps: int
    shared_modules: dict[str, bool] = field(default_factory=dict)  # name -> identical

    @property
    def first_divergence(self) -> str | None:
        return next((s.stage for s in self.stages if not s.agree), None)

    def lines(self, a: str, b: str) -> list[str]:
        """What ``ablate audit`` prints of runs labelled ``a`` and ``b``: each stage, then where they part."""
        where = self.first_divergence
        return [
            f"a = {a}",
            f"b = {b}",
            f"  ({self.n_envs} envs, first rollout of {self.rollout_steps} steps)",
            *(f"  {'agree ' if s.agree else 'DIFFER'}  {s.stage}: {s.detail}" for s in self.stages),
            f"first divergence: {where}" if where else "no divergence in the first rollout",
        ]

    def to_json(self) -> dict[str, Any]:
        return {
            "first_divergence": self.first_divergence,
            "n_envs": self.n_envs,
            "rollout_steps": self.rollout_steps,
            "stages": [s.to_json() for s in self.stages],
            "shared_modules": self.shared_modules,
        }


@dataclass
class _FirstSteps:
    reset_obs: dict[str, np.ndarray]
    targets: np.ndarray  # (T + 1, n, 3): after the reset, then after each step
    digests: dict[str, str]
    actions: np.ndarray  # (T, n, A)
    values: np.ndarray  # (T, n, n_critics)


def first_steps(config: RunConfig, *, n_envs: int | None = None) -> _FirstSteps:
    """Build the record's learner (its seed) and collect its first rollout, nothing trained."""
    from ablate.learn.runner import build_runner

    assert config.seed is not None, "an audit needs seeded records"
    th.set_num_threads(1)
    runner = build_runner(config, seed=config.seed, n_envs=n_envs)
    env = runner.task
    assert env is not None
    try:
        digests = seeding.module_digests(runner.algorithm.policy.named_modules_params())
        reset_obs = {k: np.array(v, copy=True) for k, v in runner.reset().items()}
        # each step's (n_envs, 3) targets, as the env holds them after the reset and each step
        targets = [np.array(env.target_body, copy=True)]
        runner.algorithm.apply_schedules(0)
        runner.collect_rollout(on_step=lambda: targets.append(np.array(env.target_body, copy=True)))
        buf = runner.algorithm.buffer
        return _FirstSteps(
            reset_obs=reset_obs,
            targets=np.stack(targets),
            digests=digests,
            actions=np.array(buf.actions, copy=True),
            values=np.array(buf.values, copy=True),
        )
    finally:
        env.close()


def _first_step_differing(a: np.ndarray, b: np.ndarray) -> str:
    if a.shape != b.shape:
        return f"shapes {a.shape} vs {b.shape}"
    steps = np.flatnonzero([not np.array_equal(x, y) for x, y in zip(a, b, strict=True)])
    return f"first differs at step {int(steps[0])}, max |a - b| {float(np.abs(a - b).max()):.3g}"


def _is_critic(module: str) -> bool:
    return module.startswith("critic.")


def compare(a: _FirstSteps, b: _FirstSteps) -> AuditResult:
    stages: list[StageResult] = []
    same_obs = a.reset_obs.keys() == b.reset_obs.keys() and all(
        np.array_equal(a.reset_obs[k], b.reset_obs[k]) for k in a.reset_obs
    )
    differing = [
        k
        for k in a.reset_obs
        if k in b.reset_obs and not np.array_equal(a.reset_obs[k], b.reset_obs[k])
    ]
    stages.append(
        StageResult(
            "first reset",
            same_obs,
            "observations equal, every branch"
            if same_obs
            else f"observations differ in {', '.join(differing) or 'their branches'}",
        )
    )
    same_targets = a.targets.shape == b.targets.shape and np.array_equal(a.targets, b.targets)
    stages.append(
        StageResult(
            "targets",
            same_targets,
            f"{a.targets.shape[0]} x {a.targets.shape[1]} targets equal"
            if same_targets
            else _first_step_differing(a.targets, b.targets),
        )
    )
    shared = {m: a.digests[m] == b.digests[m] for m in a.digests if m in b.digests}
    actors = {m: same for m, same in shared.items() if not _is_critic(m)}
    only = [m for m in (*a.digests, *b.digests) if not _is_critic(m) and m not in shared]
    actors_agree = all(actors.values()) and not only
    stages.append(
        StageResult(
            "actors",
            actors_agree,
            f"identical: {', '.join(m for m, s in actors.items() if s) or 'none'}"
            + (
                f"; differ: {', '.join(m for m, s in actors.items() if not s)}"
                if not all(actors.values())
                else ""
            )
            + (f"; in one only: {', '.join(only)}" if only else ""),
        )
    )
    same_actions = a.actions.shape == b.actions.shape and np.array_equal(a.actions, b.actions)
    stages.append(
        StageResult(
            "first rollout actions",
            same_actions,
            f"{a.actions.shape[0]} steps x {a.actions.shape[1]} envs equal"
            if same_actions
            else _first_step_differing(a.actions, b.actions),
        )
    )
    critic_a = [m for m in a.digests if _is_critic(m)]
    critic_b = [m for m in b.digests if _is_critic(m)]
    critic_shared = {m: shared[m] for m in critic_a if m in shared}
    only_a = [m for m in critic_a if m not in b.digests]
    only_b = [m for m in critic_b if m not in a.digests]
    same_values = a.values.shape == b.values.shape and np.array_equal(a.values, b.values)
    critics_agree = all(critic_shared.values()) and not only_a and not only_b and same_values
    parts = []
    if critic_shared:
        parts.append(
            "shared: "
            + ", ".join(f"{m} {'identical' if s else 'differs'}" for m, s in critic_shared.items())
        )
    if only_a:
        parts.append(f"only in a: {', '.join(only_a)}")
    if only_b:
        parts.append(f"only in b: {', '.join(only_b)}")
    parts.append(
        "values equal"
        if same_values
        else f"values {a.values.shape[-1]} vs {b.values.shape[-1]} heads"
        if a.values.shape != b.values.shape
        else "values differ"
    )
    stages.append(StageResult("critic", critics_agree, "; ".join(parts)))
    return AuditResult(
        stages=stages,
        n_envs=int(a.actions.shape[1]),
        rollout_steps=int(a.actions.shape[0]),
        shared_modules=shared,
    )


def audit_pair(a: RunConfig, b: RunConfig, *, n_envs: int | None = None) -> AuditResult:
    """Build both records' learners (``n_envs`` envs each; None: the records'), compare their first steps."""
    return compare(first_steps(a, n_envs=n_envs), first_steps(b, n_envs=n_envs))


def audit_pairs(
    a: str, b: str | None, *, seed: int | None, budget: str | None, sets: list[str], records: Path
) -> list[tuple[str, str, RunConfig, RunConfig]]:
    """(label a, label b, config a, config b) for each pair ``ablate audit A [B]`` compares: two
    runs (``records``: where run ids are looked up), or a sweep's first arm against each other
    arm at ``seed``. UserError (one line) for arguments that name no pair."""
    from ablate.spec.diff import load_comparable
    from ablate.spec.loading import load_yaml

    path = Path(a)
    if path.suffix in (".yaml", ".yml") and path.is_file() and "vary" in load_yaml(path):
        from ablate.spec.sweep import load_sweep, plan_sweep

        if b is not None:
            raise UserError("give a sweep alone (with --seed), or two runs", file=b)
        if seed is None:
            raise UserError("a sweep needs --seed N: the seed whose arms are audited", file=a)
        plan = plan_sweep(load_sweep(path), budget=budget, sets=sets)
        runs = {r.value: r for r in plan.runs if r.seed == seed}
        if not runs:
            seeds = sorted({r.seed for r in plan.runs})
            raise UserError(
                f"has no runs with seed {seed}; allowed: {', '.join(map(str, seeds))}", file=a
            )
        values = [v for v in plan.values if v in runs]
        base = runs[values[0]]
        return [
            (base.run_id, runs[v].run_id, base.record.config, runs[v].record.config)
            for v in values[1:]
        ]
    if b is None:
        raise UserError("needs a second run to compare with (or a sweep YAML with --seed)", file=a)
    if budget is not None or sets or seed is not None:
        raise UserError("--budget, --set and --seed apply to a sweep, not to two runs", file=a)
    rec_a = load_comparable(a, records_dir=records)
    rec_b = load_comparable(b, records_dir=records)
    return [(a, b, rec_a.config, rec_b.config)]
