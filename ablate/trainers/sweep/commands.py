"""The command line of one planned foreign run, per trainer kind, and where its dump lands.

Every run trains in its own run directory (the working directory of the command); what
the trainer writes goes to ``out/`` under it:

- ``hydra``: ``COMMAND k=v ... SEED_KEY=S VARIED=V hydra.run.dir=out``; the dump is
  ``out/.hydra/``.
- ``rl_zoo3``: ``python -m rl_zoo3.train --algo A --env E --seed S -f out -tb out/A/E_1 ARGS
  --hyperparams k:v ...``; the dump is ``out/A/E_1/``.
- ``mjlab``: ``COMMAND TASK ARGS --k v ... --agent.seed S --log-root out``; the dump is
  the one folder under ``out/*/``.
- ``isaaclab``: ``COMMAND --task TASK --headless ARGS k=v ... --seed S --experiment_name
  ../../out/rsl_rl``; the dump is the one folder under ``out/rsl_rl/``. Isaac Lab's rsl_rl
  train script has no log-root option: it logs under
  ``abspath(join("logs", "rsl_rl", experiment_name))/<timestamp>[_run_name]`` of its working
  directory, with ``--experiment_name`` applied after the Hydra overrides, so this name
  places the run in ``out/rsl_rl/<timestamp>/`` of the run directory, as mjlab's layout.
- ``command``: the template with ``{seed}``, ``{run_dir}`` (``.``: the command starts in
  it), ``{out_dir}`` (``out``) filled in and ``{overrides}`` expanded to the
  ``override_format`` argument(s) of each override; the dump is the declared file under
  ``out/``, read by the plain adapter, its seed at the declared key. The run directory's
  place stays out of the command, so its planned hash does not depend on it.

Values are written in the trainer's own syntax: Hydra's override grammar (JSON for
numbers, booleans and lists; Isaac Lab's too), rl-zoo3's ``k:v`` (which it evaluates as Python literals),
tyro's flags (one argument per value); a ``command`` trainer's values as written for
strings, JSON for the others.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from ablate.trainers.base import ForeignDump
from ablate.trainers.sweep.schema import (
    ForeignSweep,
    TrainerSpec,
    override_format_of,
    placeholders,
    seed_key_of,
)

OUT_DIR = "out"

#: Isaac Lab's ``--experiment_name``: joined under ``logs/rsl_rl/`` of the run directory,
#: it leads back out of it into ``out/rsl_rl/``.
ISAACLAB_EXPERIMENT = f"../../{OUT_DIR}/rsl_rl"

#: What each kind can tell before a run, and whether a killed run can resume.
RESOLVES_BEFORE_RUN = {
    "hydra": True,
    "rl_zoo3": False,
    "mjlab": False,
    "isaaclab": False,
    "command": False,
}


def _hydra_value(value: Any) -> str:
    if isinstance(value, str):
        return value
    return json.dumps(value)


def _zoo_value(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    return repr(value)


def _flag_value(value: Any) -> str:
    if isinstance(value, bool):
        return "True" if value else "False"
    return str(value)


def run_command(sweep: ForeignSweep, overrides: dict[str, Any], value: Any, seed: int) -> list[str]:
    """The command of one run: ``overrides`` (base + budget), the varied ``value``, the seed."""
    t = sweep.base.trainer
    varied = sweep.varied
    every = {**overrides, varied: value}
    if t.kind == "hydra":
        return [
            *t.command,
            *t.args,
            *(f"{k}={_hydra_value(v)}" for k, v in every.items()),
            f"{seed_key_of(t)}={seed}",
            f"hydra.run.dir={OUT_DIR}",
        ]
    if t.kind == "rl_zoo3":
        assert t.algo and t.env
        return [
            sys.executable, "-m", "rl_zoo3.train",
            "--algo", t.algo, "--env", t.env, "--seed", str(seed),
            # TensorBoard inside the run's own folder (the first of a fresh out/), where its
            # metrics are read
            "-f", OUT_DIR, "-tb", f"{OUT_DIR}/{t.algo}/{t.env.replace('/', '-')}_1", *t.args,
            "--hyperparams", *(f"{k}:{_zoo_value(v)}" for k, v in every.items()),
        ]  # fmt: skip
    if t.kind == "command":
        return _template(t, every, seed)
    if t.kind == "isaaclab":
        assert t.task
        return [
            *t.command, "--task", t.task, "--headless", *t.args,
            *(f"{k}={_hydra_value(v)}" for k, v in every.items()),
            "--seed", str(seed), "--experiment_name", ISAACLAB_EXPERIMENT,
        ]  # fmt: skip
    assert t.kind == "mjlab" and t.task
    flags: list[str] = []
    for k, v in every.items():
        flags += [f"--{k}", _flag_value(v)]
    return [*t.command, t.task, *t.args, *flags, "--agent.seed", str(seed), "--log-root", OUT_DIR]


def fill_placeholders(arg: str, fill: dict[str, str]) -> str:
    """``arg`` with its placeholders filled; braces that are no placeholder stay as written."""
    for name in placeholders(arg):
        if name in fill:
            arg = arg.replace(f"{{{name}}}", fill[name])
    return arg


def _template(t: TrainerSpec, every: dict[str, Any], seed: int) -> list[str]:
    fill = {"seed": str(seed), "run_dir": ".", "out_dir": OUT_DIR}
    fmt = override_format_of(t)
    argv: list[str] = []
    for arg in t.command:
        if arg == "{overrides}":
            for k, v in every.items():
                argv += [fill_placeholders(f, {"key": k, "value": _hydra_value(v)}) for f in fmt]
        else:
            argv.append(fill_placeholders(arg, fill))
    return argv


def dump_dir(sweep: ForeignSweep, run_dir: Path) -> Path | None:
    """Where the trainer left its dump under ``run_dir``, or None when it left none
    (``command``: ``out/``, where its metrics are read too, once the dump file is there)."""
    t = sweep.base.trainer
    out = Path(run_dir) / OUT_DIR
    if t.kind == "command":
        assert t.dump
        return out if (out / t.dump).is_file() else None
    if t.kind == "hydra":
        return out if (out / ".hydra" / "config.yaml").is_file() else None
    if t.kind == "rl_zoo3":
        assert t.algo and t.env
        found = sorted((out / t.algo).glob(f"{t.env.replace('/', '-')}_*"))
        return found[0] if len(found) == 1 else None
    found = sorted(p for p in out.glob("*/*") if p.is_dir() and (p / "params").is_dir())
    return found[0] if len(found) == 1 else None


def read_dump(sweep: ForeignSweep, source: Path) -> tuple[ForeignDump, Path]:
    """The run's dump read by its adapter from ``source`` (``dump_dir``), and the path its
    record names as its source (``command``: the dump file, read by the plain adapter with
    the seed at the sweep's declared key)."""
    from dataclasses import replace

    from ablate.trainers import adapter

    t = sweep.base.trainer
    if t.kind != "command":
        return adapter(t.kind).read(source), source
    assert t.dump and t.seed
    path = Path(source) / t.dump
    return replace(adapter("plain").read(path), seed_path=t.seed), path


def zoo_hyperparameter_names(algo: str, env: str) -> set[str] | None:
    """The names rl-zoo3 accepts for ``algo`` (every key of its hyperparams yml for any env,
    which includes the algorithm's own arguments it tunes, and its meta keys), without
    importing rl-zoo3 or SB3; None when rl-zoo3 is not installed."""
    import importlib.util

    import yaml

    spec = importlib.util.find_spec("rl_zoo3")
    if spec is None or spec.origin is None:
        return None
    yml = Path(spec.origin).parent / "hyperparams" / f"{algo}.yml"
    if not yml.is_file():
        return None
    data = yaml.safe_load(yml.read_text()) or {}
    names = {k for entry in data.values() if isinstance(entry, dict) for k in entry}
    names |= {"n_timesteps", "policy", "n_envs", "env_wrapper", "normalize", "frame_stack",
              "policy_kwargs", "callback", "vec_env_wrapper", "normalize_kwargs"}  # fmt: skip
    return names
