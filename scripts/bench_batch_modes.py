"""The env on a persistent batch (one MjData per env) against a shared one, interleaved.

    python scripts/bench_batch_modes.py [--robot unitree_g1_23dof] [--n-envs 64]
        [--threads 2] [--steps 20] [--rounds 20]

Both give the same bits (tests/sim/test_batch_env.py); they differ in cost. A persistent
batch continues each step from the position/velocity stages the last one computed (free
stages for the observations) but walks 64 MjData of 855 kB (the G1); a shared one keeps
one MjData per thread and recomputes those stages at each step's start. Each round times
``steps`` env steps and then the replay of their physics (``ablate.sim.bench``) for each
mode in turn; rates are env steps over total time, first round excluded. Choose
``PERSISTENT_MEMORY_BYTES`` (ablate/sim/batch_env.py) from this on an idle machine.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import ablate.sim.batch_env as batch_env  # noqa: E402
from ablate.sim.bench import time_env_and_physics  # noqa: E402
from ablate.spec.resolve import resolve  # noqa: E402
from ablate.spec.schema import RunSpec  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="unitree_g1_23dof")
    parser.add_argument("--n-envs", type=int, default=64)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--rounds", type=int, default=20)
    args = parser.parse_args()
    spec = RunSpec.model_validate(
        {
            "robot": {"name": args.robot},
            "seed": 0,
            "budget": {"n_envs": args.n_envs},
            "ppo": {"minibatch_size": min(4096, args.n_envs * 24)},
        }
    )
    config = resolve(spec)
    envs = {}
    for mode, limit in (("persistent", 1 << 62), ("shared", 0)):
        batch_env.PERSISTENT_MEMORY_BYTES = limit
        env = batch_env.LocoManipBatchEnv(
            config, seed=0, n_envs=args.n_envs, n_threads=args.threads
        )
        assert env.batch.persistent == (mode == "persistent")
        env.reset()
        envs[mode] = env
    rng = np.random.default_rng(0)
    total: dict[str, float] = {}
    for r in range(args.rounds + 1):
        order = list(envs.items()) if r % 2 else list(envs.items())[::-1]
        for mode, env in order:
            actions = rng.uniform(-1.0, 1.0, (args.steps, args.n_envs, env.n_actions))
            t_env, t_physics = time_env_and_physics(env, actions)
            if r:
                total[f"{mode}_env"] = total.get(f"{mode}_env", 0.0) + t_env
                total[f"{mode}_physics"] = total.get(f"{mode}_physics", 0.0) + t_physics
    steps = args.n_envs * args.steps * args.rounds
    out: dict[str, float | int | str] = {
        "robot": args.robot,
        "n_envs": args.n_envs,
        "threads": args.threads,
    }
    for key, seconds in total.items():
        out[f"{key}_steps_per_s"] = round(steps / seconds)
    for mode in envs:
        out[f"{mode}_env_over_physics"] = round(total[f"{mode}_physics"] / total[f"{mode}_env"], 3)
    out["shared_env_over_persistent_env"] = round(total["persistent_env"] / total["shared_env"], 3)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
