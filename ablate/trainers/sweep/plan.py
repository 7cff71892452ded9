"""Plan a foreign sweep: the paired-seed matrix as planned foreign runs, before any compute.

Layout (``ablate plan SWEEP --records DIR`` or ``ablate launch SWEEP``)::

    <records>/<NAME>/plan.json                the plan (below), hashed
    <records>/<NAME>/<run_id>/planned.json    one planned run: command, overrides, and
                                              (Hydra) its composed config
    <records>/<NAME>/<run_id>/foreign_status.json   planned | running | done | failed | drifted

``plan.json`` = ``{plan_version, kind, sweep, varied, values, baseline, seeds, budget,
analysis, analysis_hash, registered: "before the runs", runs: [{run_id, value, seed,
planned_hash}], planned_utc, plan_hash}``; ``plan_hash`` is sha256 of the canonical JSON
of everything but itself and ``planned_utc``, verified on every read.

Hydra resolves before compute: each run's composed config is asked of the app itself
(``COMMAND OVERRIDES --cfg job`` and ``--cfg job --resolve``, without running it), so the
planned hash is over the complete configuration (resolved; what interpolates Hydra's
runtime, such as ``${hydra:runtime.output_dir}``, is a location and kept as written) and
a misspelled override is refused by Hydra before launch. rl-zoo3, mjlab and a ``command``
trainer cannot resolve without starting: their planned hash is over the command's
arguments as the sweep file writes them (trainer, overrides, seed), the record is completed from the run's dump, and rl-zoo3's override names are
checked against its hyperparameter files before launch.

A run id is ``<sweep>-<value>-s<seed>-<planned hash 8>`` (ablate's run ids, over the
planned hash). Nothing is written unless the whole plan is accepted; a plan already on
disk is kept when its hash is the same and refused otherwise.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import yaml

from ablate.errors import UserError
from ablate.io import atomic_write_text
from ablate.spec.loading import read_json_file
from ablate.spec.record import canonical_json
from ablate.trainers.sweep.commands import (
    RESOLVES_BEFORE_RUN,
    run_command,
    zoo_hyperparameter_names,
)
from ablate.trainers.sweep.schema import (
    ForeignSweep,
    budget_of,
    load_foreign_sweep,
    seed_key_of,
    seeds_of,
)

__all__ = ["PLAN_FILE", "PLANNED_FILE", "PlannedRun", "ForeignPlan", "plan_foreign", "read_plan"]

PLAN_VERSION = 1
PLAN_FILE = "plan.json"
PLANNED_FILE = "planned.json"
STATUS_FILE = "foreign_status.json"
REGISTERED = "before the runs"
RESOLVE_TIMEOUT_S = 120
RUNTIME_PLACEHOLDER = "hydra-runtime"


@dataclass(frozen=True)
class PlannedRun:
    """One planned run; ``config``: Hydra's composed config (None where the trainer cannot
    resolve before it runs), ``config_unresolved`` as Hydra dumps it."""

    run_id: str
    value: Any
    seed: int
    command: tuple[str, ...]
    overrides: dict[str, Any]
    planned_hash: str
    config: dict[str, Any] | None
    config_unresolved: dict[str, Any] | None

    def to_json(self) -> dict[str, Any]:
        return {
            "run_id": self.run_id,
            "value": self.value,
            "seed": self.seed,
            "command": list(self.command),
            "overrides": self.overrides,
            "planned_hash": self.planned_hash,
            "config": self.config,
            "config_unresolved": self.config_unresolved,
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> PlannedRun:
        return cls(
            run_id=d["run_id"],
            value=d["value"],
            seed=d["seed"],
            command=tuple(d["command"]),
            overrides=d["overrides"],
            planned_hash=d["planned_hash"],
            config=d["config"],
            config_unresolved=d["config_unresolved"],
        )


@dataclass(frozen=True)
class ForeignPlan:
    sweep: ForeignSweep
    content: dict[str, Any]  # plan.json
    runs: tuple[PlannedRun, ...]

    @property
    def name(self) -> str:
        return self.sweep.name


def _sha(data: Any) -> str:
    return hashlib.sha256(canonical_json(data).encode("utf-8")).hexdigest()


def plan_hash(content: dict[str, Any]) -> str:
    return _sha({k: v for k, v in content.items() if k not in ("plan_hash", "planned_utc")})


def _argv(command: tuple[str, ...], sweep_file: Path) -> list[str]:
    """``command`` with ``python`` as this interpreter and files named relative to the sweep
    file made absolute (runs start in their own run directory)."""
    here = Path(sweep_file).resolve().parent
    argv = []
    for i, a in enumerate(command):
        if i == 0 and a in ("python", "python3"):
            argv.append(sys.executable)
        elif "{" not in a and not Path(a).is_absolute() and (here / a).is_file():
            argv.append(str(here / a))
        else:
            argv.append(a)
    return argv


def _program(sweep: ForeignSweep, sweep_file: Path) -> ForeignSweep:
    """The trainer's command with ``python`` as this interpreter and files named relative to
    the sweep file made absolute (runs start in their own run directory)."""
    t = sweep.base.trainer
    if not t.command:
        return sweep
    argv = _argv(t.command, sweep_file)
    program = argv[0]
    if not (Path(program).is_file() or shutil.which(program)):
        raise UserError(
            f"names {t.command[0]!r}, which is no file (relative to the sweep file) nor a "
            "program on PATH",
            file=str(sweep_file),
            field="base.trainer.command",
        )
    trainer = t.model_copy(update={"command": tuple(argv)})
    return sweep.model_copy(update={"base": sweep.base.model_copy(update={"trainer": trainer})})


def _hydra_cfg(command: list[str], *, resolve: bool, file: str) -> dict[str, Any]:
    argv = [*command, "--cfg", "job", *(["--resolve"] if resolve else [])]
    with tempfile.TemporaryDirectory(prefix="ablate-hydra-cfg-") as cwd:
        try:
            done = subprocess.run(
                argv, cwd=cwd, capture_output=True, text=True, timeout=RESOLVE_TIMEOUT_S
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise UserError(
                f"cannot be asked for its config ({type(exc).__name__}: {exc})",
                file=file,
                field="base.trainer.command",
            ) from None
    if done.returncode != 0:
        lines = [ln.strip() for ln in (done.stderr or done.stdout).splitlines() if ln.strip()]
        why = next((ln for ln in lines if "Could not override" in ln or "Key '" in ln), None)
        why = why or (lines[-1] if lines else f"exit {done.returncode}")
        raise UserError(
            f"the Hydra app refused the run before launch (--cfg job): {why[:300]}",
            file=file,
            field="overrides",
        )
    data = yaml.safe_load(done.stdout)
    if not isinstance(data, dict):
        raise UserError("printed no config for --cfg job", file=file, field="base.trainer.command")
    return data


def _has_path(config: dict[str, Any], dotted: str) -> bool:
    node: Any = config
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return False
        node = node[part]
    return True


def _runtime_paths(config: Any, prefix: str = "") -> list[str]:
    """Dotted paths of the values that interpolate Hydra's runtime (``${hydra:...}``)."""
    if isinstance(config, dict):
        return [p for k, v in config.items() for p in _runtime_paths(v, f"{prefix}{k}.")]
    if isinstance(config, str) and "${hydra:" in config:
        return [prefix[:-1]]
    return []


def _keep_runtime(resolved: Any, unresolved: Any) -> Any:
    """``resolved`` with each value that interpolates Hydra's runtime kept as written."""
    if isinstance(unresolved, str) and "${hydra:" in unresolved:
        return unresolved
    if isinstance(resolved, dict) and isinstance(unresolved, dict):
        return {k: _keep_runtime(v, unresolved.get(k)) for k, v in resolved.items()}
    return resolved


def _check_zoo_names(sweep: ForeignSweep, paths: list[str], file: str) -> None:
    t = sweep.base.trainer
    assert t.algo and t.env
    names = zoo_hyperparameter_names(t.algo, t.env)
    if names is None:
        return
    for p in paths:
        if p not in names:
            raise UserError(
                f"is no hyperparameter rl-zoo3 knows for {t.algo} (its hyperparams/{t.algo}.yml "
                "names none such); rl-zoo3 would pass it on unchecked",
                file=file,
                field=p,
            )


def plan_foreign(sweep_file: Path, *, seeds: int | None, budget: str | None) -> ForeignPlan:
    """The plan of a foreign sweep (nothing written); UserError for bad input."""
    from ablate.spec.sweep.plan import run_id_for

    file = str(sweep_file)
    written = load_foreign_sweep(Path(sweep_file))
    sweep = _program(written, Path(sweep_file))
    t = sweep.base.trainer
    fixed = {**sweep.base.overrides, **budget_of(sweep, budget, file=file)}
    seed_list = seeds_of(sweep, seeds)
    if t.kind == "rl_zoo3":
        _check_zoo_names(sweep, [*fixed, sweep.varied], file)
    runs = []
    for value in sweep.values:
        for seed in seed_list:
            cmd = run_command(sweep, fixed, value, seed)
            config = unresolved = None
            if t.kind == "hydra":
                unresolved = _hydra_cfg(cmd, resolve=False, file=file)
                # Hydra's runtime is unset under --cfg, so what interpolates it cannot be
                # resolved there: it is a location, held at a placeholder and kept as written
                held = [f"{p}={RUNTIME_PLACEHOLDER}" for p in _runtime_paths(unresolved)]
                resolved = _hydra_cfg([*cmd, *held], resolve=True, file=file)
                config = _keep_runtime(resolved, unresolved)
                for p in [*fixed, sweep.varied, seed_key_of(t)]:
                    if not _has_path(config, p):
                        raise UserError(
                            "is no field of the app's composed config (--cfg job)",
                            file=file,
                            field=p,
                        )
                hashed: dict[str, Any] = {"kind": t.kind, "config": config}
            else:
                # the arguments as the sweep file writes them: where the checkout lies (the
                # files it names, made absolute to run) is a location, not the run's config
                arguments = run_command(written, fixed, value, seed)[1:]
                hashed = {"kind": t.kind, "arguments": arguments, "overrides": fixed}
            digest = _sha(hashed)
            runs.append(
                PlannedRun(
                    run_id=run_id_for(sweep.name, value, seed, digest),
                    value=value,
                    seed=seed,
                    command=tuple(cmd),
                    overrides={**fixed, sweep.varied: value},
                    planned_hash=digest,
                    config=config,
                    config_unresolved=unresolved,
                )
            )
    a = sweep.analysis
    baseline = sweep.values[0] if a.baseline is None else a.baseline
    analysis = {
        "metrics": [*a.metrics, *a.json_metrics],
        "json_metrics": list(a.json_metrics),
        "baseline": baseline,
        "alpha": a.alpha,
        "alternative": a.alternative,
        "registered": REGISTERED,
    }
    content: dict[str, Any] = {
        "plan_version": PLAN_VERSION,
        "kind": t.kind,
        "sweep": sweep.name,
        "varied": sweep.varied,
        "values": list(sweep.values),
        "baseline": baseline,
        "seeds": list(seed_list),
        "budget": budget,
        "resolved_before_run": RESOLVES_BEFORE_RUN[t.kind],
        "audit_ignore": list(sweep.audit.ignore),
        "evaluation": _argv(sweep.evaluation.command, Path(sweep_file))
        if sweep.evaluation
        else None,
        "analysis": analysis,
        "analysis_hash": _sha(analysis),
        "runs": [
            {"run_id": r.run_id, "value": r.value, "seed": r.seed, "planned_hash": r.planned_hash}
            for r in runs
        ],
        "planned_utc": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    content["plan_hash"] = plan_hash(content)
    return ForeignPlan(sweep=sweep, content=content, runs=tuple(runs))


def design_lines(content: dict[str, Any]) -> list[str]:
    """What the design can show, said before anything trains (``ablate.report.design``, as
    for ablate's own sweeps; no smallest effect is registered, so no power figure)."""
    from ablate.report import design
    from ablate.spec.analysis import arm_label

    a = content["analysis"]
    base = arm_label(content["baseline"])
    others = tuple(arm_label(v) for v in content["values"] if arm_label(v) != base)
    feas = design.feasibility(
        seeds_per_arm=len(content["seeds"]),
        baseline=base,
        others=others,
        family=tuple(a["metrics"]),
        alpha=a["alpha"],
        alternative=a["alternative"],
        effects={},
        noise={},
        noise_source="none",
    )
    return [line for line in feas.lines() if not line.startswith("power (")]


def read_plan(study_dir: Path) -> dict[str, Any]:
    """plan.json of ``<records>/<NAME>``, verified."""
    file = Path(study_dir) / PLAN_FILE
    data = read_json_file(file, what="foreign sweep plan")
    if not isinstance(data, dict) or "plan_hash" not in data:
        raise UserError("is not a foreign sweep's plan (no plan_hash)", file=str(file))
    if plan_hash(data) != data["plan_hash"]:
        raise UserError(
            "does not match its content: the plan was changed after it was written; refusing it",
            file=str(file),
            field="plan_hash",
        )
    return data


def load_plan(sweep_file: Path, records: Path) -> ForeignPlan:
    """The plan of ``sweep_file`` as written under ``records`` (nothing asked of the trainer)."""
    sweep = _program(load_foreign_sweep(Path(sweep_file)), Path(sweep_file))
    out = Path(records) / sweep.name
    if not (out / PLAN_FILE).is_file():
        raise UserError(f"holds no plan of sweep {sweep.name!r}: plan it first", file=str(out))
    content = read_plan(out)
    runs = tuple(read_planned(out / r["run_id"]) for r in content["runs"])
    return ForeignPlan(sweep=sweep, content=content, runs=runs)


def read_planned(run_dir: Path) -> PlannedRun:
    data = read_json_file(Path(run_dir) / PLANNED_FILE, what="planned foreign run")
    return PlannedRun.from_json(data)


def write_plan(plan: ForeignPlan, records: Path) -> Path:
    """Write the plan under ``records`` (all or nothing); an identical plan on disk is kept,
    a different one refused (one line, exit 2)."""
    out = Path(records) / plan.name
    if (out / PLAN_FILE).exists():
        old = read_plan(out)
        if old["plan_hash"] != plan.content["plan_hash"]:
            raise UserError(
                f"holds another plan of sweep {plan.name!r} (seeds, budget, values, overrides "
                "or the trainer's config differ); give another --records or remove it",
                file=str(out / PLAN_FILE),
            )
        return out
    Path(records).mkdir(parents=True, exist_ok=True)
    if out.exists() and any(out.iterdir()):
        raise UserError(
            "exists and holds no foreign plan; refusing to write into it", file=str(out)
        )
    tmp = Path(tempfile.mkdtemp(prefix=f".{plan.name}.planning-", dir=records))
    try:
        for r in plan.runs:
            (tmp / r.run_id).mkdir()
            atomic_write_text(tmp / r.run_id / PLANNED_FILE, _json(r.to_json()))
            atomic_write_text(tmp / r.run_id / STATUS_FILE, _json({"state": "planned"}))
        atomic_write_text(tmp / PLAN_FILE, _json(plan.content))
        if out.exists():
            out.rmdir()
        os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _json(data: Any) -> str:
    return json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"
