"""A few seconds of real training to measure throughput: ``python -m ablate.learn.calibrate``.

``ablate plan`` and ``ablate launch`` estimate a sweep's wall time before it starts
(:mod:`ablate.run.estimate`). Where no earlier run of the same shape is on disk, this
module measures one: it builds the record's env and learner (one torch thread, one
physics thread, as a launch worker does) and times whole PPO iterations, rollout and
update, for about ``--seconds``. It runs in its own process so that ``plan`` itself never
imports torch or MuJoCo.

Input: a JSON file holding a list of resolved configs (``RunConfig`` JSON). Output, on
stdout, one JSON list, per config: ``{import_s, setup_s, s_per_env_step, n_envs,
calibrated_n_envs}``. Configs with more than ``MAX_ENVS`` envs are measured at
``MAX_ENVS`` envs with the same number of minibatches (batched physics and inference get
cheaper per env as n grows, so the scaled figure errs long).
"""

from __future__ import annotations

import time

_STARTED = time.perf_counter()

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import TYPE_CHECKING  # noqa: E402

if TYPE_CHECKING:
    from ablate.spec.schema import RunConfig

MAX_ENVS = 64


def _scaled(config: RunConfig) -> RunConfig:
    """The config at most ``MAX_ENVS`` envs wide, minibatches per epoch unchanged."""
    n = config.budget.n_envs
    if n <= MAX_ENVS:
        return config
    minibatch = max(1, config.ppo.minibatch_size * MAX_ENVS // n)
    return config.model_copy(
        update={
            "budget": config.budget.model_copy(update={"n_envs": MAX_ENVS}),
            "ppo": config.ppo.model_copy(update={"minibatch_size": minibatch}),
        }
    )


def measure(config: RunConfig, *, seconds: float, import_s: float) -> dict[str, float | int]:
    """Time PPO iterations of ``config`` (one untimed warm-up first) for about ``seconds``."""
    from ablate.learn.runner import build_runner

    scaled = _scaled(config)
    t0 = time.perf_counter()
    runner = build_runner(scaled, seed=1, sim_threads=1)
    runner.reset()
    setup_s = time.perf_counter() - t0
    runner.iteration(0)  # warm-up: first-touch allocations, lazy imports
    most = max(2, config.budget.iterations)
    wall, steps, i = 0.0, 0, 1
    while steps == 0 or (wall < seconds and i < most):
        result = runner.iteration(i)
        wall += result.seconds
        steps += result.rollout.steps * result.n_envs
        i += 1
    runner.env.close()
    return {
        "import_s": import_s,
        "setup_s": setup_s,
        "s_per_env_step": wall / steps,
        "n_envs": config.budget.n_envs,
        "calibrated_n_envs": scaled.budget.n_envs,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ablate.learn.calibrate", description=__doc__)
    parser.add_argument("configs", type=Path, help="JSON file: a list of RunConfig objects")
    parser.add_argument("--seconds", type=float, default=2.0, help="timed seconds per config")
    args = parser.parse_args(argv)

    import torch as th

    from ablate.learn import train  # noqa: F401  the trainer's imports, as a worker pays them
    from ablate.spec.schema import RunConfig

    th.set_num_threads(1)
    th.use_deterministic_algorithms(True)
    import_s = time.perf_counter() - _STARTED
    configs = [RunConfig.model_validate(c) for c in json.loads(args.configs.read_text())]
    out = [measure(c, seconds=args.seconds, import_s=import_s) for c in configs]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
