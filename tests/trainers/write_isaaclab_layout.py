"""Write an Isaac Lab run directory's params/ from a real manager-based config (run in mjlab's venv).

Isaac Lab does not install on these machines (Python >= 3.12, Isaac Sim, a GPU). Its rsl_rl
train script ends in ``dump_yaml(log_dir/params/env.yaml, env_cfg)``, which is
``yaml.dump(class_to_dict(cfg), default_flow_style=False, sort_keys=False)``, and the same
for agent.yaml, plus ``dump_pickle`` of both. This script does that to mjlab's own config
objects of one task (Isaac Lab's manager API), after the train script's own edits:
``env.seed = agent.seed``, ``env.sim.device``, ``env.log_dir``, and the agent's ``device``.
``class_to_dict`` is restated here (callables as ``module:name``, objects with a
``__dict__`` as dicts, lists and tuples kept, everything else as is).

    python write_isaaclab_layout.py TASK RUN_DIR,SEED[,REWARD=WEIGHT...] ...
"""

from __future__ import annotations

import pickle
import sys
from pathlib import Path
from typing import Any

import yaml


def callable_text(value: Any) -> str:
    """Isaac Lab's ``callable_to_string``: ``module:name``."""
    return f"{value.__module__}:{value.__name__}"


def class_to_dict(obj: Any) -> Any:
    """Isaac Lab's ``class_to_dict`` rule by rule (its source: isaaclab/utils/dict.py)."""
    if isinstance(obj, dict):
        items = obj
    elif hasattr(obj, "__dict__"):
        items = obj.__dict__
    else:
        return obj
    data: dict[str, Any] = {}
    for key, value in items.items():
        if key.startswith("__"):
            continue
        if callable(value):
            data[key] = callable_text(value)
        elif hasattr(value, "__dict__") or isinstance(value, dict):
            data[key] = class_to_dict(value)
        elif isinstance(value, list | tuple):
            data[key] = type(value)(class_to_dict(v) for v in value)
        else:
            data[key] = value
    return data


def dump_yaml(path: Path, data: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as f:
        yaml.dump(data, f, default_flow_style=False, sort_keys=False)


def set_override(obj: Any, path: str, value: Any) -> None:
    """Isaac Lab 3.x's ``_setattr`` of one ``agent.PATH=VALUE`` override (its source:
    isaaclab_tasks/utils/hydra.py): a field that does not exist is added, with its warning."""
    import warnings

    *parts, leaf = path.split(".")
    for p in parts:
        obj = obj[p] if isinstance(obj, dict) else getattr(obj, p)
    if not isinstance(obj, dict) and not hasattr(obj, leaf):
        warnings.warn(
            f"Override {path!r}: {type(obj).__name__} has no field {leaf!r}; it is added as "
            "a new attribute.",
            UserWarning,
            stacklevel=2,
        )
    if isinstance(obj, dict):
        obj[leaf] = value
    else:
        setattr(obj, leaf, value)


def write_run(
    task: str, run: Path, seed: int, weights: list[str], agent: dict[str, Any] | None = None
) -> None:
    """One run's params/: the configs as the train script leaves them, dumped as it dumps
    (``agent``: overrides of the agent config by path, set as Isaac Lab sets them)."""
    from mjlab.tasks.registry import load_env_cfg, load_rl_cfg

    env_cfg, agent_cfg = load_env_cfg(task), load_rl_cfg(task)
    for item in weights:
        term, weight = item.split("=")
        env_cfg.rewards[term].weight = float(weight)
    for path, value in (agent or {}).items():
        set_override(agent_cfg, path, value)
    agent_cfg.seed = seed
    env_cfg.seed = agent_cfg.seed  # train.py: env_cfg.seed = agent_cfg.seed
    env = class_to_dict(env_cfg)
    env["sim"]["device"] = "cuda:0"  # train.py: env_cfg.sim.device = args_cli.device
    env["log_dir"] = str(run)  # train.py: env_cfg.log_dir = log_dir
    agent = class_to_dict(agent_cfg)
    agent["device"] = "cuda:0"  # RslRlBaseRunnerCfg.device
    dump_yaml(run / "params" / "env.yaml", env)
    dump_yaml(run / "params" / "agent.yaml", agent)
    for name, data in (("env.pkl", env), ("agent.pkl", agent)):
        with (run / "params" / name).open("wb") as f:
            pickle.dump(data, f)


def main() -> None:
    task, *runs = sys.argv[1:]
    import mjlab.tasks  # noqa: F401  (registers the tasks)

    for spec in runs:
        run_dir, seed, *weights = spec.split(",")
        write_run(task, Path(run_dir), int(seed), weights)


if __name__ == "__main__":
    main()
